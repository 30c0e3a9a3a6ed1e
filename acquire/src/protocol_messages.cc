#include "rigcal/acquire/protocol_messages.h"

#include <cmath>

#include "rigcal/acquire/protocol_fields.h"

namespace rigcal::protocol {

using nlohmann::json;

namespace {

json optional_text(const std::optional<std::string>& s) { return s ? json(*s) : json(nullptr); }

std::optional<std::string> read_optional_text(const json& j, const char* key, const std::string& where) {
  std::string s = text(j, key, where);
  if (s.empty()) return std::nullopt;
  return s;
}

// "global" (also when missing) or "intrinsic".
std::string read_kind(const json& j, const std::string& where) {
  const std::string kind = text(j, "kind", where);
  if (kind.empty() || kind == "global") return "global";
  if (kind == "intrinsic") return kind;
  fail(member(where, "kind"), "expected \"global\" or \"intrinsic\", got \"" + kind + "\"");
}

std::optional<std::array<double, 2>> read_point(const json& j, const char* key, const std::string& where) {
  const json* v = find(j, key);
  if (!v || v->is_null()) return std::nullopt;
  if (!v->is_array() || v->size() != 2 || !(*v)[0].is_number() || !(*v)[1].is_number()) {
    fail(member(where, key), "expected [x, y], got " + v->dump());
  }
  return std::array<double, 2>{(*v)[0].get<double>(), (*v)[1].get<double>()};
}

const json& required(const json& j, const char* key, const std::string& where) {
  const json* v = find(j, key);
  if (!v) fail(member(where, key), "missing");
  return *v;
}

json optional_number_json(const std::optional<double>& x) { return x ? json(*x) : json(nullptr); }

// j[key] when present and not null.
const json* present(const json& j, const char* key) {
  const json* v = find(j, key);
  return v && !v->is_null() ? v : nullptr;
}

// n finite numbers: [a, b, ...].
template <std::size_t N>
std::array<double, N> read_numbers(const json& v, const std::string& where) {
  if (!v.is_array() || v.size() != N)
    fail(where, "expected " + std::to_string(N) + " numbers, got " + v.dump());
  std::array<double, N> out{};
  for (std::size_t k = 0; k < N; ++k) {
    if (!v[k].is_number()) fail(indexed(where, k), std::string("expected a number, got ") + v[k].type_name());
    out[k] = v[k].get<double>();
    if (!std::isfinite(out[k])) fail(indexed(where, k), "not finite");
  }
  return out;
}

void write_figures(json& j, const SigmaFigures& m) {
  j["position_mm"] = optional_number_json(m.position_mm);
  j["orientation_deg"] = optional_number_json(m.orientation_deg);
  j["index"] = optional_number_json(m.index);
  j["focal_px"] = optional_number_json(m.focal_px);
  j["principal_px"] = optional_number_json(m.principal_px);
}

SigmaFigures read_figures(const json& j, const std::string& where) {
  require_object(j, where);
  return {optional_sigma(j, "position_mm", where), optional_sigma(j, "orientation_deg", where),
          optional_sigma(j, "index", where), optional_sigma(j, "focal_px", where),
          optional_sigma(j, "principal_px", where)};
}

std::optional<GuidanceParameter> read_parameter(const json& g, const char* key, const std::string& where) {
  const json* v = present(g, key);
  if (!v) return std::nullopt;
  const std::string w = member(where, key);
  require_object(*v, w);
  GuidanceParameter p;
  required(*v, "value", w);
  p.value = number(*v, "value", w);
  p.sigma = sigma(*v, "sigma", w, true);
  p.target = optional_sigma(*v, "target", w);
  p.met = boolean(*v, "met", w, !p.target || p.sigma <= *p.target);
  return p;
}

GuidanceCamera read_guidance_camera(const json& c, const std::string& where) {
  require_object(c, where);
  GuidanceCamera m;
  m.name = text(c, "name", where);
  if (m.name.empty()) fail(member(where, "name"), "missing");
  m.master = boolean(c, "master", where);
  m.position_mm = sigma(c, "position_mm", where, true);
  m.orientation_deg = sigma(c, "orientation_deg", where, true);
  m.focal_px = sigma(c, "focal_px", where, true);
  m.principal_px = sigma(c, "principal_px", where, true);
  m.met = boolean(c, "met", where, true);
  return m;
}

GuidancePoint read_guidance_point(const json& p, const std::string& where) {
  GuidancePoint m;
  m.sigma = read_figures(p, where);
  m.global_sets = count(p, "global_sets", where);
  m.intrinsic_sets = count(p, "intrinsic_sets", where);
  return m;
}

std::map<std::string, std::vector<std::array<double, 2>>> read_outline(const json& o,
                                                                       const std::string& where) {
  require_object(o, where);
  std::map<std::string, std::vector<std::array<double, 2>>> out;
  for (const auto& [camera, points] : o.items()) {
    const std::string w = where + "." + camera;
    if (!points.is_array() || points.size() != 4) fail(w, "expected 4 [x, y] points, got " + points.dump());
    std::vector<std::array<double, 2>>& corners = out[camera];
    for (std::size_t k = 0; k < points.size(); ++k) {
      const json& p = points[k];
      if (!p.is_array() || p.size() != 2 || !p[0].is_number() || !p[1].is_number()) {
        fail(indexed(w, k), "expected [x, y], got " + p.dump());
      }
      const std::array<double, 2> x{p[0].get<double>(), p[1].get<double>()};
      if (!std::isfinite(x[0]) || !std::isfinite(x[1])) fail(indexed(w, k), "not finite");
      corners.push_back(x);
    }
  }
  return out;
}

BoardPose read_board_pose(const json& p, const std::string& where) {
  require_object(p, where);
  BoardPose m;
  const std::string r = member(where, "R");
  const json& rows = required(p, "R", where);
  if (!rows.is_array() || rows.size() != 3) fail(r, "expected 3 rows, got " + rows.dump());
  for (std::size_t i = 0; i < 3; ++i) m.R[i] = read_numbers<3>(rows[i], indexed(r, i));
  m.t_mm = read_numbers<3>(required(p, "t_mm", where), member(where, "t_mm"));
  return m;
}

std::string read_guidance_state(const json& g, const std::string& where) {
  required(g, "state", where);
  const std::string state = text(g, "state", where);
  if (state != "waiting" && state != "solving" && state != "solved" && state != "failed" &&
      state != "rejected") {
    fail(member(where, "state"),
         "expected waiting, solving, solved, failed or rejected, got \"" + state + "\"");
  }
  return state;
}

}  // namespace

// ---- the live guidance G -------------------------------------------------------------------

void to_json(json& j, const GuidanceParameter& m) {
  j = json{
      {"value", m.value}, {"sigma", m.sigma}, {"target", optional_number_json(m.target)}, {"met", m.met}};
}

void to_json(json& j, const SigmaFigures& m) {
  j = json::object();
  write_figures(j, m);
}

void to_json(json& j, const GuidanceCamera& m) {
  j = json{{"name", m.name},
           {"master", m.master},
           {"position_mm", m.position_mm},
           {"orientation_deg", m.orientation_deg},
           {"focal_px", m.focal_px},
           {"principal_px", m.principal_px},
           {"met", m.met}};
}

void to_json(json& j, const GuidancePoint& m) {
  j = json{{"global_sets", m.global_sets}, {"intrinsic_sets", m.intrinsic_sets}};
  write_figures(j, m.sigma);
}

void to_json(json& j, const PredictedFigures& m) {
  j = json{{"enough", m.enough}};
  write_figures(j, m.sigma);
}

void to_json(json& j, const BoardPose& m) { j = json{{"R", m.R}, {"t_mm", m.t_mm}}; }

void to_json(json& j, const Suggestion& m) {
  j = json{{"kind", m.kind},
           {"camera", optional_text(m.camera)},
           {"predicted", m.predicted},
           {"outline", m.outline},
           {"pose", m.pose ? json(*m.pose) : json(nullptr)}};
}

Suggestion read_suggestion(const json& s, const std::string& where) {
  require_object(s, where);
  Suggestion m;
  m.kind = read_kind(s, where);
  m.camera = read_optional_text(s, "camera", where);
  if (m.kind == "intrinsic" && !m.camera)
    fail(member(where, "camera"), "an intrinsic suggestion names its camera");
  if (const json* p = present(s, "predicted")) {
    const std::string w = member(where, "predicted");
    m.predicted.sigma = read_figures(*p, w);
    m.predicted.enough = boolean(*p, "enough", w);
  }
  if (const json* o = present(s, "outline")) m.outline = read_outline(*o, member(where, "outline"));
  if (const json* p = present(s, "pose")) m.pose = read_board_pose(*p, member(where, "pose"));
  return m;
}

void to_json(json& j, const Guidance& m) {
  j = json{{"state", m.state},
           {"message", m.message},
           {"suspect_sets", m.suspect_sets},
           {"suspect_cameras", m.suspect_cameras},
           {"update", m.update},
           {"global_sets", m.global_sets},
           {"intrinsic_sets", m.intrinsic_sets},
           {"rms_px", m.rms_px},
           {"solve_ms", m.solve_ms},
           {"index", m.index ? json(*m.index) : json(nullptr)},
           {"thickness_mm", m.thickness_mm ? json(*m.thickness_mm) : json(nullptr)},
           {"targets", m.targets},
           {"cameras", m.cameras},
           {"has_targets", m.has_targets},
           {"enough", m.enough},
           {"limiting", m.limiting},
           {"history", m.history},
           {"suggestion", m.suggestion ? json(*m.suggestion) : json(nullptr)},
           {"intrinsic_suggestions", m.intrinsic_suggestions}};
}

Guidance read_guidance(const json& g, const std::string& where) {
  require_object(g, where);
  Guidance m;
  m.state = read_guidance_state(g, where);
  m.message = text(g, "message", where);
  for_each_element(g, "suspect_sets", where, [&](const json& s, const std::string& w) {
    if (!s.is_number_integer() || s.get<long long>() <= 0 || s.get<long long>() > 999999)
      fail(w, "expected a set id (a positive integer), got " + s.dump());
    m.suspect_sets.push_back(s.get<int>());
  });
  for_each_element(g, "suspect_cameras", where, [&](const json& c, const std::string& w) {
    if (!c.is_string() || c.get<std::string>().empty()) fail(w, "expected a camera name, got " + c.dump());
    m.suspect_cameras.push_back(c.get<std::string>());
  });
  m.update = counter(g, "update", where);
  m.global_sets = count(g, "global_sets", where);
  m.intrinsic_sets = count(g, "intrinsic_sets", where);
  m.rms_px = sigma(g, "rms_px", where);
  m.solve_ms = sigma(g, "solve_ms", where);
  m.index = read_parameter(g, "index", where);
  m.thickness_mm = read_parameter(g, "thickness_mm", where);
  if (const json* t = present(g, "targets")) m.targets = read_figures(*t, member(where, "targets"));
  for_each_element(g, "cameras", where, [&](const json& c, const std::string& w) {
    m.cameras.push_back(read_guidance_camera(c, w));
  });
  m.has_targets = boolean(g, "has_targets", where);
  m.enough = boolean(g, "enough", where);
  m.limiting = text(g, "limiting", where);
  for_each_element(g, "history", where, [&](const json& p, const std::string& w) {
    m.history.push_back(read_guidance_point(p, w));
  });
  if (const json* s = present(g, "suggestion"))
    m.suggestion = read_suggestion(*s, member(where, "suggestion"));
  for_each_element(g, "intrinsic_suggestions", where, [&](const json& s, const std::string& w) {
    m.intrinsic_suggestions.push_back(read_suggestion(s, w));
  });
  return m;
}

std::string rejection_text(const Guidance& g) {
  if (g.state != "rejected") return "";
  std::string out = "rejected: " +
                    (g.message.empty() ? std::string("the live solution fails the quality gate") : g.message);
  const auto list = [](const auto& items, auto name) {
    std::string s;
    for (std::size_t k = 0; k < items.size(); ++k) s += (k == 0 ? "" : ", ") + name(items[k]);
    return s;
  };
  if (!g.suspect_sets.empty()) {
    out += std::string("; look at set") + (g.suspect_sets.size() > 1 ? "s " : " ") +
           list(g.suspect_sets, [](int id) { return std::to_string(id); });
  }
  if (!g.suspect_cameras.empty()) {
    out += std::string(g.suspect_sets.empty() ? "; look at " : " of ") +
           list(g.suspect_cameras, [](const std::string& c) { return c; });
  }
  return out;
}

// ---- status ---------------------------------------------------------------------------------

void to_json(json& j, const Counters& m) {
  j = json{{"completed", m.completed},
           {"failed", m.failed},
           {"underruns", m.underruns},
           {"missing", m.missing},
           {"missing_packets", m.missing_packets},
           {"received_packets", m.received_packets},
           {"overflows", m.overflows},
           {"disconnects", m.disconnects},
           {"resyncs", m.resyncs}};
}

Counters read_counters(const json& j, const std::string& where) {
  require_object(j, where);
  Counters m;
  m.completed = counter(j, "completed", where);
  m.failed = counter(j, "failed", where);
  m.underruns = counter(j, "underruns", where);
  m.missing = counter(j, "missing", where);
  m.missing_packets = counter(j, "missing_packets", where);
  m.received_packets = counter(j, "received_packets", where);
  m.overflows = counter(j, "overflows", where);
  m.disconnects = counter(j, "disconnects", where);
  m.resyncs = counter(j, "resyncs", where);
  return m;
}

void to_json(json& j, const CameraStatus& m) {
  j = json{{"name", m.name},
           {"side", m.side},
           {"connected", m.connected},
           {"fps", m.fps},
           {"exposure_us", m.exposure_us},
           {"gain_db", m.gain_db},
           {"counters", m.counters},
           {"last_error", m.last_error}};
}

CameraStatus read_camera_status(const json& j, const std::string& where) {
  require_object(j, where);
  CameraStatus m;
  m.name = text(j, "name", where);
  if (m.name.empty()) fail(member(where, "name"), "missing");
  m.side = text(j, "side", where);
  m.connected = boolean(j, "connected", where);
  m.fps = number(j, "fps", where);
  m.exposure_us = number(j, "exposure_us", where);
  m.gain_db = number(j, "gain_db", where);
  if (const json* c = find(j, "counters"); c && !c->is_null())
    m.counters = read_counters(*c, member(where, "counters"));
  m.last_error = text(j, "last_error", where);
  return m;
}

void to_json(json& j, const Board& m) {
  j = json{{"cols", m.cols}, {"rows", m.rows}, {"square_mm", m.square_mm}};
}

Board read_board(const json& j, const std::string& where) {
  require_object(j, where);
  return {count(j, "cols", where), count(j, "rows", where), number(j, "square_mm", where)};
}

void to_json(json& j, const AutoCaptureState& m) {
  j = json{{"enabled", m.enabled},
           {"kind", m.kind},
           {"camera", optional_text(m.camera)},
           {"still_s", m.still_s},
           {"still_px", m.still_px},
           {"min_distance_mm", m.min_distance_mm},
           {"min_distance_deg", m.min_distance_deg},
           {"state", m.state},
           {"message", m.message}};
}

AutoCaptureState read_auto_capture_state(const json& j, const std::string& where) {
  require_object(j, where);
  AutoCaptureState m;
  m.enabled = boolean(j, "enabled", where);
  m.kind = read_kind(j, where);
  m.camera = read_optional_text(j, "camera", where);
  m.still_s = sigma(j, "still_s", where);
  m.still_px = sigma(j, "still_px", where);
  m.min_distance_mm = sigma(j, "min_distance_mm", where);
  m.min_distance_deg = sigma(j, "min_distance_deg", where);
  m.state = text(j, "state", where);
  m.message = text(j, "message", where);
  return m;
}

void to_json(json& j, const Status& m) {
  j = json{{"protocol", m.protocol},
           {"rig", m.rig},
           {"trigger_mode", m.trigger_mode},
           {"session", m.session},
           {"next_set_id", m.next_set_id},
           {"sets", m.sets},
           {"capturing", m.capturing},
           {"rig_complete", m.rig_complete},
           {"board", m.board},
           {"cameras", m.cameras},
           {"guidance", m.guidance},
           {"auto_capture", m.auto_capture}};
}

Status read_status(const json& j, const std::string& where) {
  require_object(j, where);
  Status m;
  m.protocol = count(j, "protocol", where);
  m.rig = text(j, "rig", where);
  m.trigger_mode = text(j, "trigger_mode", where);
  m.session = text(j, "session", where);
  m.next_set_id = count(j, "next_set_id", where);
  m.sets = counter(j, "sets", where);
  m.capturing = boolean(j, "capturing", where);
  m.rig_complete = boolean(j, "rig_complete", where);
  if (const json* b = find(j, "board"); b && !b->is_null()) m.board = read_board(*b, member(where, "board"));
  required(j, "cameras", where);
  for_each_element(j, "cameras", where, [&](const json& c, const std::string& w) {
    m.cameras.push_back(read_camera_status(c, w));
  });
  if (const json* g = present(j, "guidance")) m.guidance = read_guidance(*g, member(where, "guidance"));
  if (const json* a = find(j, "auto_capture"); a && !a->is_null()) {
    m.auto_capture = read_auto_capture_state(*a, member(where, "auto_capture"));
  }
  return m;
}

// ---- other replies --------------------------------------------------------------------------

void to_json(json& j, const CameraInfo& m) {
  j = json{{"name", m.name},           {"side", m.side},
           {"backend", m.backend},     {"device", m.device},
           {"serial", m.serial},       {"width", m.width},
           {"height", m.height},       {"pixel_format", m.pixel_format},
           {"connected", m.connected}, {"master", m.master}};
}

CameraInfo read_camera_info(const json& j, const std::string& where) {
  require_object(j, where);
  CameraInfo m;
  m.name = text(j, "name", where);
  if (m.name.empty()) fail(member(where, "name"), "missing");
  m.side = text(j, "side", where);
  m.backend = text(j, "backend", where);
  m.device = text(j, "device", where);
  m.serial = text(j, "serial", where);
  m.width = count(j, "width", where);
  m.height = count(j, "height", where);
  m.pixel_format = text(j, "pixel_format", where);
  m.connected = boolean(j, "connected", where);
  m.master = boolean(j, "master", where);
  return m;
}

void to_json(json& j, const Cameras& m) { j = json{{"cameras", m.cameras}}; }

Cameras read_cameras(const json& j, const std::string& where) {
  require_object(j, where);
  Cameras m;
  required(j, "cameras", where);
  for_each_element(j, "cameras", where,
                   [&](const json& c, const std::string& w) { m.cameras.push_back(read_camera_info(c, w)); });
  return m;
}

void to_json(json& j, const FrameQuality& m) {
  j = json{{"found", m.found},
           {"reason", m.reason},
           {"corners", m.corners},
           {"expected", m.expected},
           {"sharpness_px", m.sharpness_px},
           {"tilt_deg", m.tilt_deg}};
}

FrameQuality read_frame_quality(const json& j, const std::string& where) {
  require_object(j, where);
  FrameQuality m;
  m.found = boolean(j, "found", where);
  m.reason = text(j, "reason", where);
  m.corners = counter(j, "corners", where);
  m.expected = count(j, "expected", where);
  // null: the detector measured none (NaN, which JSON writes as null).
  m.sharpness_px = optional_number(j, "sharpness_px", where, 0.0).value_or(std::nan(""));
  m.tilt_deg = optional_number(j, "tilt_deg", where, 0.0).value_or(std::nan(""));
  return m;
}

void to_json(json& j, const SetFrame& m) {
  j = json{{"camera", m.camera},
           {"file", m.file},
           {"status", m.status},
           {"quality", m.quality ? json(*m.quality) : json(nullptr)},
           {"motion_px", optional_number_json(m.motion_px)}};
}

void to_json(json& j, const SetInfo& m) {
  j = json{{"id", m.id},           {"kind", m.kind},           {"camera", m.camera},
           {"created", m.created}, {"spread_ms", m.spread_ms}, {"frames", m.frames}};
}

SetInfo read_set_info(const json& j, const std::string& where) {
  require_object(j, where);
  SetInfo m;
  required(j, "id", where);
  m.id = count(j, "id", where);
  m.kind = read_kind(j, where);
  m.camera = text(j, "camera", where);
  m.created = text(j, "created", where);
  m.spread_ms = number(j, "spread_ms", where);
  for_each_element(j, "frames", where, [&](const json& f, const std::string& w) {
    require_object(f, w);
    SetFrame frame;
    frame.camera = text(f, "camera", w);
    frame.file = text(f, "file", w);
    frame.status = text(f, "status", w);
    if (const json* q = present(f, "quality")) frame.quality = read_frame_quality(*q, member(w, "quality"));
    frame.motion_px = optional_sigma(f, "motion_px", w);
    m.frames.push_back(std::move(frame));
  });
  return m;
}

void to_json(json& j, const ListSetsPage& m) {
  j = json{{"next_set_id", m.next_set_id}, {"total", m.total}, {"offset", m.offset}, {"sets", m.sets}};
}

ListSetsPage read_list_sets_page(const json& j, const std::string& where) {
  require_object(j, where);
  ListSetsPage m;
  m.next_set_id = count(j, "next_set_id", where);
  m.total = counter(j, "total", where);
  m.offset = count(j, "offset", where);
  required(j, "sets", where);
  for_each_element(j, "sets", where,
                   [&](const json& s, const std::string& w) { m.sets.push_back(read_set_info(s, w)); });
  return m;
}

void to_json(json& j, const CaptureResult& m) {
  j = json{{"set", m.set}, {"durable", m.durable}};
  if (m.warning) j["warning"] = *m.warning;
}

CaptureResult read_capture_result(const json& j, const std::string& where) {
  require_object(j, where);
  CaptureResult m;
  m.set = read_set_info(required(j, "set", where), member(where, "set"));
  m.durable = boolean(j, "durable", where, true);
  const std::string warning = text(j, "warning", where);
  if (!warning.empty()) m.warning = warning;
  return m;
}

void to_json(json& j, const ReloadedCamera& m) {
  j = json{{"camera", m.camera}, {"exposure_us", m.exposure_us}, {"gain_db", m.gain_db}};
}

void to_json(json& j, const ReloadResult& m) {
  j = json{{"applied", m.applied}, {"not_applied", m.not_applied}, {"errors", m.errors}};
}

ReloadResult read_reload_result(const json& j, const std::string& where) {
  require_object(j, where);
  ReloadResult m;
  for_each_element(j, "applied", where, [&](const json& c, const std::string& w) {
    require_object(c, w);
    m.applied.push_back({text(c, "camera", w), number(c, "exposure_us", w), number(c, "gain_db", w)});
  });
  const auto strings = [&](const char* key, std::vector<std::string>& out) {
    for_each_element(j, key, where, [&](const json& s, const std::string& w) {
      if (!s.is_string()) fail(w, std::string("expected a string, got ") + s.type_name());
      out.push_back(s.get<std::string>());
    });
  };
  strings("not_applied", m.not_applied);
  strings("errors", m.errors);
  return m;
}

void to_json(json& j, const SetFeatureResult& m) {
  j = json{{"camera", m.camera}, {"feature", m.feature}, {"value", m.value}};
}

SetFeatureResult read_set_feature_result(const json& j, const std::string& where) {
  require_object(j, where);
  return {text(j, "camera", where), text(j, "feature", where), number(j, "value", where)};
}

void to_json(json& j, const DeleteSetResult& m) { j = json{{"set", m.set}, {"moved_to", m.moved_to}}; }

DeleteSetResult read_delete_set_result(const json& j, const std::string& where) {
  require_object(j, where);
  return {count(j, "set", where), text(j, "moved_to", where)};
}

void to_json(json& j, const PreviewSubscription& m) {
  j = json{{"cameras", m.cameras}, {"max_fps", m.max_fps}, {"max_width", m.max_width}};
}

PreviewSubscription read_preview_subscription(const json& j, const std::string& where) {
  require_object(j, where);
  PreviewSubscription m;
  for_each_element(j, "cameras", where, [&](const json& c, const std::string& w) {
    if (!c.is_string()) fail(w, std::string("expected a string, got ") + c.type_name());
    m.cameras.push_back(c.get<std::string>());
  });
  m.max_fps = number(j, "max_fps", where);
  m.max_width = count(j, "max_width", where);
  return m;
}

DoctorReply read_doctor_reply(const json& j, const std::string& where) {
  require_object(j, where);
  DoctorReply m;
  required(j, "checks", where);
  for_each_element(j, "checks", where, [&](const json& c, const std::string& w) {
    require_object(c, w);
    DoctorCheck check;
    check.level = text(c, "level", w);
    if (check.level.empty()) fail(member(w, "level"), "missing");
    check.area = text(c, "area", w);
    check.subject = text(c, "subject", w);
    check.check = text(c, "check", w);
    check.message = text(c, "message", w);
    check.fix = text(c, "fix", w);
    check.line = text(c, "line", w);
    m.checks.push_back(std::move(check));
  });
  m.errors = count(j, "errors", where);
  m.warnings = count(j, "warnings", where);
  m.exit_code = count(j, "exit_code", where);
  return m;
}

// ---- events ---------------------------------------------------------------------------------

void to_json(json& j, const SetsEvent& m) {
  j = json{{"event", "sets"},    {"action", m.action},           {"set", m.set},  {"kind", m.kind},
           {"camera", m.camera}, {"next_set_id", m.next_set_id}, {"sets", m.sets}};
}

SetsEvent read_sets_event(const json& j, const std::string& where) {
  require_object(j, where);
  SetsEvent m;
  m.action = text(j, "action", where);
  m.set = count(j, "set", where);
  m.kind = read_kind(j, where);
  m.camera = text(j, "camera", where);
  m.next_set_id = count(j, "next_set_id", where);
  m.sets = counter(j, "sets", where);
  return m;
}

void to_json(json& j, const CameraEvent& m) {
  j = json{{"event", "camera"}, {"camera", m.camera}, {"connected", m.connected}, {"reason", m.reason}};
}

CameraEvent read_camera_event(const json& j, const std::string& where) {
  require_object(j, where);
  return {text(j, "camera", where), boolean(j, "connected", where), text(j, "reason", where)};
}

void to_json(json& j, const AutoCaptureEvent& m) {
  j = json{{"event", "auto_capture"},
           {"set", m.set},
           {"kind", m.kind},
           {"camera", optional_text(m.camera)},
           {"message", m.message}};
}

AutoCaptureEvent read_auto_capture_event(const json& j, const std::string& where) {
  require_object(j, where);
  AutoCaptureEvent m;
  required(j, "set", where);
  m.set = count(j, "set", where);
  m.kind = read_kind(j, where);
  m.camera = read_optional_text(j, "camera", where);
  m.message = text(j, "message", where);
  return m;
}

void to_json(json& j, const GuidanceEvent& m) { j = json{{"event", "guidance"}, {"guidance", m.guidance}}; }

GuidanceEvent read_guidance_event(const json& j, const std::string& where) {
  require_object(j, where);
  return {read_guidance(required(j, "guidance", where), member(where, "guidance"))};
}

void to_json(json& j, const PreviewDetection& m) {
  auto point = [](const std::optional<std::array<double, 2>>& p) { return p ? json(*p) : json(nullptr); };
  j = json{{"found", m.found},      {"reason", m.reason},        {"seq", m.seq},
           {"corners", m.corners},  {"origin", point(m.origin)}, {"x_end", point(m.x_end)},
           {"expected", m.expected}};
}

PreviewDetection read_preview_detection(const json& j, const std::string& where) {
  require_object(j, where);
  PreviewDetection m;
  m.found = boolean(j, "found", where);
  m.reason = text(j, "reason", where);
  m.seq = counter(j, "seq", where);
  for_each_element(j, "corners", where, [&](const json& c, const std::string& w) {
    if (!c.is_array() || c.size() != 2 || !c[0].is_number() || !c[1].is_number()) {
      fail(w, "expected [x, y], got " + c.dump());
    }
    m.corners.push_back({c[0].get<double>(), c[1].get<double>()});
  });
  m.origin = read_point(j, "origin", where);
  m.x_end = read_point(j, "x_end", where);
  m.expected = count(j, "expected", where);
  return m;
}

void to_json(json& j, const PreviewEvent& m) {
  j = json{{"event", "preview"}, {"camera", m.camera},
           {"seq", m.seq},       {"width", m.width},
           {"height", m.height}, {"scale", m.scale},
           {"format", m.format}, {"timestamp_ns", m.timestamp_ns},
           {"data", m.data},     {"detection", m.detection ? json(*m.detection) : json(nullptr)}};
}

PreviewEvent read_preview_event(const json& j, const std::string& where) {
  require_object(j, where);
  PreviewEvent m;
  m.camera = text(j, "camera", where);
  if (m.camera.empty()) fail(member(where, "camera"), "missing");
  required(j, "seq", where);
  m.seq = counter(j, "seq", where);
  required(j, "width", where);
  m.width = count(j, "width", where);
  required(j, "height", where);
  m.height = count(j, "height", where);
  m.scale = number(j, "scale", where, 1.0);
  const std::string format = text(j, "format", where);
  if (!format.empty()) m.format = format;
  m.timestamp_ns = integer(j, "timestamp_ns", where);
  required(j, "data", where);
  m.data = text(j, "data", where);
  if (const json* d = find(j, "detection"); d && !d->is_null()) {
    m.detection = read_preview_detection(*d, member(where, "detection"));
  }
  return m;
}

// ---- from_json: the reader with the message's own name as its place ---------------------------

void from_json(const json& j, Counters& m) { m = read_counters(j, "counters"); }
void from_json(const json& j, CameraStatus& m) { m = read_camera_status(j, "camera"); }
void from_json(const json& j, Board& m) { m = read_board(j, "board"); }
void from_json(const json& j, AutoCaptureState& m) { m = read_auto_capture_state(j, "auto_capture"); }
void from_json(const json& j, Status& m) { m = read_status(j, "status"); }
void from_json(const json& j, CameraInfo& m) { m = read_camera_info(j, "camera"); }
void from_json(const json& j, Cameras& m) { m = read_cameras(j, "cameras"); }
void from_json(const json& j, FrameQuality& m) { m = read_frame_quality(j, "quality"); }
void from_json(const json& j, SetFeatureResult& m) { m = read_set_feature_result(j, "set_feature reply"); }
void from_json(const json& j, DeleteSetResult& m) { m = read_delete_set_result(j, "delete_set reply"); }
void from_json(const json& j, PreviewSubscription& m) { m = read_preview_subscription(j, "preview reply"); }
void from_json(const json& j, SetsEvent& m) { m = read_sets_event(j, "sets event"); }
void from_json(const json& j, CameraEvent& m) { m = read_camera_event(j, "camera event"); }
void from_json(const json& j, AutoCaptureEvent& m) { m = read_auto_capture_event(j, "auto_capture event"); }
void from_json(const json& j, GuidanceEvent& m) { m = read_guidance_event(j, "guidance event"); }
void from_json(const json& j, Guidance& m) { m = read_guidance(j, "guidance"); }
void from_json(const json& j, DoctorReply& m) { m = read_doctor_reply(j, "doctor reply"); }
void from_json(const json& j, SetInfo& m) { m = read_set_info(j, "set"); }
void from_json(const json& j, ListSetsPage& m) { m = read_list_sets_page(j, "list_sets reply"); }
void from_json(const json& j, CaptureResult& m) { m = read_capture_result(j, "capture reply"); }
void from_json(const json& j, ReloadResult& m) { m = read_reload_result(j, "reload reply"); }
void from_json(const json& j, PreviewDetection& m) { m = read_preview_detection(j, "detection"); }
void from_json(const json& j, PreviewEvent& m) { m = read_preview_event(j, "preview event"); }

}  // namespace rigcal::protocol
