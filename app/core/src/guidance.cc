#include "rigcal/app/guidance.h"

#include <cmath>
#include <stdexcept>

namespace rigcal::app {
namespace {

using nlohmann::json;

[[noreturn]] void fail(const std::string& where, const std::string& what) {
  throw std::invalid_argument(where + ": " + what);
}

std::string member(const std::string& where, const char* key) { return where + "." + key; }

const json* find(const json& j, const char* key) {
  const auto it = j.find(key);
  return it == j.end() ? nullptr : &*it;
}

void require_object(const json& j, const std::string& where) {
  if (!j.is_object()) fail(where, std::string("expected an object, got ") + j.type_name());
}

// A number member: missing -> `fallback`, null -> nullopt.
std::optional<double> optional_number(const json& j, const char* key, const std::string& where,
                                      std::optional<double> fallback = std::nullopt) {
  const json* v = find(j, key);
  if (!v) return fallback;
  if (v->is_null()) return std::nullopt;
  if (!v->is_number()) fail(member(where, key), std::string("expected a number, got ") + v->type_name());
  const double x = v->get<double>();
  if (!std::isfinite(x)) fail(member(where, key), "not a finite number");
  return x;
}

double number(const json& j, const char* key, const std::string& where, double fallback = 0) {
  const std::optional<double> x = optional_number(j, key, where, fallback);
  if (!x) fail(member(where, key), "expected a number, got null");
  return *x;
}

// A 1 sigma, a target or a distance: never negative.
std::optional<double> optional_sigma(const json& j, const char* key, const std::string& where) {
  const std::optional<double> x = optional_number(j, key, where);
  if (x && *x < 0) fail(member(where, key), "negative (" + std::to_string(*x) + ")");
  return x;
}

// `required`: a missing member is an error rather than 0 (a 0 sigma would read as a met target).
double sigma(const json& j, const char* key, const std::string& where, bool required = false) {
  if (required && !find(j, key)) fail(member(where, key), "missing");
  const double x = number(j, key, where);
  if (x < 0) fail(member(where, key), "negative (" + std::to_string(x) + ")");
  return x;
}

int count(const json& j, const char* key, const std::string& where) {
  const json* v = find(j, key);
  if (!v) return 0;
  if (!v->is_number_integer() || v->get<long long>() < 0 || v->get<long long>() > 1000000000) {
    fail(member(where, key), "expected a count, got " + v->dump());
  }
  return v->get<int>();
}

bool boolean(const json& j, const char* key, const std::string& where, bool fallback = false) {
  const json* v = find(j, key);
  if (!v || v->is_null()) return fallback;
  if (!v->is_boolean()) fail(member(where, key), std::string("expected true or false, got ") + v->type_name());
  return v->get<bool>();
}

std::string text(const json& j, const char* key, const std::string& where) {
  const json* v = find(j, key);
  if (!v || v->is_null()) return {};
  if (!v->is_string()) fail(member(where, key), std::string("expected a string, got ") + v->type_name());
  return v->get<std::string>();
}

const json* array(const json& j, const char* key, const std::string& where) {
  const json* v = find(j, key);
  if (!v || v->is_null()) return nullptr;
  if (!v->is_array()) fail(member(where, key), std::string("expected an array, got ") + v->type_name());
  return v;
}

std::string indexed(const std::string& where, std::size_t k) { return where + "[" + std::to_string(k) + "]"; }

// fn(element, its place "where.key[k]") for every element of the array j[key]; none when absent or null.
template <typename Fn>
void for_each_element(const json& j, const char* key, const std::string& where, Fn fn) {
  const json* a = array(j, key, where);
  if (!a) return;
  for (std::size_t k = 0; k < a->size(); ++k) fn((*a)[k], indexed(member(where, key), k));
}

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
  if (v.intrinsic && v.camera.empty()) fail(member(where, "camera"), "an intrinsic suggestion names its camera");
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
      if (!points.is_array() || points.size() != 4) fail(wc, "expected 4 [x, y] points, got " + points.dump());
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
    case GuidanceState::kWaiting: return "waiting";
    case GuidanceState::kSolving: return "solving";
    case GuidanceState::kSolved: return "solved";
    case GuidanceState::kFailed: return "failed";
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
  if (const json* t = find(g, "targets"); t && !t->is_null()) out.targets = parse_figures(*t, member(where, "targets"));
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
  const std::string where = "auto_capture";
  require_object(a, where);
  AutoCaptureStatus s;
  s.enabled = boolean(a, "enabled", where);
  s.kind = parse_kind(a, where);
  s.camera = text(a, "camera", where);
  s.still_s = sigma(a, "still_s", where);
  s.still_px = sigma(a, "still_px", where);
  s.min_distance_mm = sigma(a, "min_distance_mm", where);
  s.min_distance_deg = sigma(a, "min_distance_deg", where);
  s.state = text(a, "state", where);
  if (s.state.empty()) s.state = s.enabled ? "" : "off";
  s.message = text(a, "message", where);
  return s;
}

AutoCaptureEvent parse_auto_capture_event(const json& e) {
  const std::string where = "auto_capture event";
  require_object(e, where);
  AutoCaptureEvent out;
  const json* set = find(e, "set");
  if (!set) fail(member(where, "set"), "missing");
  out.set = count(e, "set", where);
  out.kind = parse_kind(e, where);
  out.camera = text(e, "camera", where);
  out.message = text(e, "message", where);
  if (out.message.empty()) {
    out.message = "auto-captured " + std::string(out.kind == AutoCaptureKind::kGlobal ? "global" : "intrinsic") +
                  " set " + std::to_string(out.set) + (out.camera.empty() ? "" : " of " + out.camera);
  }
  return out;
}

Guidance newer_guidance(const Guidance& current, Guidance incoming) {
  if (incoming.update < current.update) return current;
  if (incoming.update == current.update && incoming.update > 0) {
    if (!incoming.suggestion) incoming.suggestion = current.suggestion;
    if (incoming.intrinsic_suggestions.empty()) incoming.intrinsic_suggestions = current.intrinsic_suggestions;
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
