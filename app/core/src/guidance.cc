#include "rigcal/app/guidance.h"

#include <cmath>
#include <stdexcept>

#include "rigcal/acquire/protocol_fields.h"
#include "rigcal/acquire/protocol_messages.h"

namespace rigcal::app {
namespace {

using nlohmann::json;

using protocol::boolean;
using protocol::count;
using protocol::fail;
using protocol::find;
using protocol::for_each_element;
using protocol::indexed;
using protocol::member;
using protocol::number;
using protocol::optional_sigma;
using protocol::require_object;
using protocol::sigma;
using protocol::text;

SigmaFigures parse_figures(const json& j, const std::string& where) {
  require_object(j, where);
  return {optional_sigma(j, "position_mm", where), optional_sigma(j, "orientation_deg", where),
          optional_sigma(j, "index", where), optional_sigma(j, "focal_px", where),
          optional_sigma(j, "principal_px", where)};
}

std::optional<EstimatedParameter> parse_parameter(const json& g, const char* key, const std::string& where) {
  const json* v = find(g, key);
  if (!v || v->is_null()) return std::nullopt;
  const std::string w = member(where, key);
  require_object(*v, w);
  EstimatedParameter p;
  if (!find(*v, "value")) fail(member(w, "value"), "missing");
  p.value = number(*v, "value", w);
  p.sigma = sigma(*v, "sigma", w, true);
  p.target = optional_sigma(*v, "target", w);
  p.met = boolean(*v, "met", w, within(p.sigma, p.target));
  return p;
}

AutoCaptureKind kind_of(const std::string& kind) {
  return kind == "intrinsic" ? AutoCaptureKind::kIntrinsic : AutoCaptureKind::kGlobal;
}

// A suggestion's kind: "global" (also when missing) or "intrinsic".
AutoCaptureKind parse_kind(const json& j, const std::string& where) {
  const std::string kind = text(j, "kind", where);
  if (kind.empty() || kind == "global") return AutoCaptureKind::kGlobal;
  if (kind == "intrinsic") return AutoCaptureKind::kIntrinsic;
  fail(member(where, "kind"), "expected \"global\" or \"intrinsic\", got \"" + kind + "\"");
}

PoseSuggestionView parse_suggestion(const json& s, const std::string& where) {
  require_object(s, where);
  PoseSuggestionView v;
  v.intrinsic = parse_kind(s, where) == AutoCaptureKind::kIntrinsic;
  v.camera = text(s, "camera", where);
  if (v.intrinsic && v.camera.empty())
    fail(member(where, "camera"), "an intrinsic suggestion names its camera");
  if (const json* p = find(s, "predicted"); p && !p->is_null()) {
    const std::string w = member(where, "predicted");
    v.predicted = parse_figures(*p, w);
    v.predicted_enough = boolean(*p, "enough", w);
  }
  if (const json* o = find(s, "outline"); o && !o->is_null()) {
    const std::string w = member(where, "outline");
    require_object(*o, w);
    for (const auto& [camera, points] : o->items()) {
      const std::string wc = w + "." + camera;
      if (!points.is_array() || points.size() != 4)
        fail(wc, "expected 4 [x, y] points, got " + points.dump());
      std::vector<cv::Point2d>& out = v.outline[camera];
      for (std::size_t k = 0; k < points.size(); ++k) {
        const json& p = points[k];
        if (!p.is_array() || p.size() != 2 || !p[0].is_number() || !p[1].is_number()) {
          fail(indexed(wc, k), "expected [x, y], got " + p.dump());
        }
        const cv::Point2d q(p[0].get<double>(), p[1].get<double>());
        if (!std::isfinite(q.x) || !std::isfinite(q.y)) fail(indexed(wc, k), "not finite");
        out.push_back(q);
      }
    }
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
  }
  return "?";
}

Guidance parse_guidance(const json& g) {
  const std::string where = "guidance";
  require_object(g, where);
  Guidance out;
  if (!find(g, "state")) fail(member(where, "state"), "missing");
  const std::string state = text(g, "state", where);
  if (state == "waiting") {
    out.state = GuidanceState::kWaiting;
  } else if (state == "solving") {
    out.state = GuidanceState::kSolving;
  } else if (state == "solved") {
    out.state = GuidanceState::kSolved;
  } else if (state == "failed") {
    out.state = GuidanceState::kFailed;
  } else {
    fail(member(where, "state"), "expected waiting, solving, solved or failed, got \"" + state + "\"");
  }
  out.message = text(g, "message", where);
  out.update = count(g, "update", where);
  out.global_sets = count(g, "global_sets", where);
  out.intrinsic_sets = count(g, "intrinsic_sets", where);
  out.rms_px = sigma(g, "rms_px", where);
  out.solve_ms = sigma(g, "solve_ms", where);
  out.index = parse_parameter(g, "index", where);
  out.thickness_mm = parse_parameter(g, "thickness_mm", where);
  if (const json* t = find(g, "targets"); t && !t->is_null())
    out.targets = parse_figures(*t, member(where, "targets"));
  for_each_element(g, "cameras", where, [&](const json& c, const std::string& w) {
    require_object(c, w);
    GuidanceCamera cam;
    cam.name = text(c, "name", w);
    if (cam.name.empty()) fail(member(w, "name"), "missing");
    cam.master = boolean(c, "master", w);
    cam.position_mm = sigma(c, "position_mm", w, true);
    cam.orientation_deg = sigma(c, "orientation_deg", w, true);
    cam.focal_px = sigma(c, "focal_px", w, true);
    cam.principal_px = sigma(c, "principal_px", w, true);
    cam.met = boolean(c, "met", w, true);
    out.cameras.push_back(std::move(cam));
  });
  out.has_targets = boolean(g, "has_targets", where);
  out.enough = boolean(g, "enough", where);
  out.limiting = text(g, "limiting", where);
  for_each_element(g, "history", where, [&](const json& p, const std::string& w) {
    GuidancePoint point;
    point.sigma = parse_figures(p, w);
    point.global_sets = count(p, "global_sets", w);
    point.intrinsic_sets = count(p, "intrinsic_sets", w);
    out.history.push_back(point);
  });
  if (const json* s = find(g, "suggestion"); s && !s->is_null()) {
    out.suggestion = parse_suggestion(*s, member(where, "suggestion"));
  }
  for_each_element(g, "intrinsic_suggestions", where, [&](const json& s, const std::string& w) {
    out.intrinsic_suggestions.push_back(parse_suggestion(s, w));
  });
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

const PoseSuggestionView* shown_suggestion(const Guidance& g, bool intrinsic_mode,
                                           const std::string& intrinsic_camera) {
  if (!intrinsic_mode) return g.suggestion ? &*g.suggestion : nullptr;
  for (const PoseSuggestionView& s : g.intrinsic_suggestions) {
    if (s.camera == intrinsic_camera) return &s;
  }
  return nullptr;
}

}  // namespace rigcal::app
