#include "rigcal/app/guidance.h"

#include <algorithm>

#include "rigcal/acquire/protocol_messages.h"

namespace rigcal::app {
namespace {

using nlohmann::json;

AutoCaptureKind kind_of(const std::string& kind) {
  return kind == "intrinsic" ? AutoCaptureKind::kIntrinsic : AutoCaptureKind::kGlobal;
}

GuidanceState state_of(const std::string& state) {
  if (state == "solving") return GuidanceState::kSolving;
  if (state == "solved") return GuidanceState::kSolved;
  if (state == "failed") return GuidanceState::kFailed;
  if (state == "rejected") return GuidanceState::kRejected;
  return GuidanceState::kWaiting;  // the reader refuses any other
}

PoseSuggestionView view_of(const protocol::Suggestion& m) {
  PoseSuggestionView v;
  v.intrinsic = kind_of(m.kind) == AutoCaptureKind::kIntrinsic;
  v.camera = m.camera.value_or("");
  v.predicted = m.predicted.sigma;
  v.predicted_enough = m.predicted.enough;
  for (const auto& [camera, corners] : m.outline) {
    std::vector<cv::Point2d>& out = v.outline[camera];
    for (const std::array<double, 2>& x : corners) out.emplace_back(x[0], x[1]);
  }
  return v;
}

}  // namespace

const char* to_string(GuidanceState state) {
  switch (state) {
    case GuidanceState::kWaiting:
      return "waiting";
    case GuidanceState::kSolving:
      return "solving";
    case GuidanceState::kSolved:
      return "solved";
    case GuidanceState::kFailed:
      return "failed";
    case GuidanceState::kRejected:
      return "rejected";
  }
  return "?";
}

Guidance parse_guidance(const json& g) {
  const protocol::Guidance m = protocol::read_guidance(g, "guidance");
  Guidance out;
  out.state = state_of(m.state);
  out.message = m.message;
  out.suspect_sets = m.suspect_sets;
  out.suspect_cameras = m.suspect_cameras;
  out.rejection = protocol::rejection_text(m);
  out.update = static_cast<int>(m.update);
  out.global_sets = m.global_sets;
  out.intrinsic_sets = m.intrinsic_sets;
  out.rms_px = m.rms_px;
  out.solve_ms = m.solve_ms;
  out.index = m.index;
  out.thickness_mm = m.thickness_mm;
  out.targets = m.targets;
  out.cameras = m.cameras;
  out.has_targets = m.has_targets;
  out.enough = m.enough;
  out.limiting = m.limiting;
  out.history = m.history;
  if (m.suggestion) out.suggestion = view_of(*m.suggestion);
  for (const protocol::Suggestion& s : m.intrinsic_suggestions)
    out.intrinsic_suggestions.push_back(view_of(s));
  return out;
}

AutoCaptureStatus parse_auto_capture(const json& a) {
  const protocol::AutoCaptureState m = protocol::read_auto_capture_state(a, "auto_capture");
  AutoCaptureStatus s;
  s.enabled = m.enabled;
  s.kind = kind_of(m.kind);
  s.camera = m.camera.value_or("");
  s.still_s = m.still_s;
  s.still_px = m.still_px;
  s.min_distance_mm = m.min_distance_mm;
  s.min_distance_deg = m.min_distance_deg;
  s.state = m.state;
  if (s.state.empty()) s.state = s.enabled ? "" : "off";
  s.message = m.message;
  return s;
}

AutoCaptureEvent parse_auto_capture_event(const json& e) {
  const protocol::AutoCaptureEvent m = protocol::read_auto_capture_event(e, "auto_capture event");
  AutoCaptureEvent out;
  out.set = m.set;
  out.kind = kind_of(m.kind);
  out.camera = m.camera.value_or("");
  out.message = m.message;
  if (out.message.empty()) {
    out.message = "auto-captured " +
                  std::string(out.kind == AutoCaptureKind::kGlobal ? "global" : "intrinsic") + " set " +
                  std::to_string(out.set) + (out.camera.empty() ? "" : " of " + out.camera);
  }
  return out;
}

Guidance newer_guidance(const Guidance& current, Guidance incoming) {
  if (incoming.update < current.update) return current;
  if (incoming.update == current.update && incoming.update > 0) {
    if (!incoming.suggestion) incoming.suggestion = current.suggestion;
    if (incoming.intrinsic_suggestions.empty())
      incoming.intrinsic_suggestions = current.intrinsic_suggestions;
  }
  return incoming;
}

bool is_suspect(const Guidance& g, int set_id) {
  return std::find(g.suspect_sets.begin(), g.suspect_sets.end(), set_id) != g.suspect_sets.end();
}

const PoseSuggestionView* shown_suggestion(const Guidance& g, bool intrinsic_mode,
                                           const std::string& intrinsic_camera) {
  if (!intrinsic_mode) return g.suggestion ? &*g.suggestion : nullptr;
  for (const PoseSuggestionView& s : g.intrinsic_suggestions) {
    if (s.camera == intrinsic_camera) return &s;
  }
  return nullptr;
}

}  // namespace rigcal::app
