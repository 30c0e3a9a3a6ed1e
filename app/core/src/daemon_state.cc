#include "rigcal/app/daemon_state.h"

#include <stdexcept>

namespace rigcal::app {
namespace {

using nlohmann::json;

template <typename F>
auto guarded(const char* what, F&& f) {
  try {
    return f();
  } catch (const json::exception& e) {
    throw std::invalid_argument(std::string(what) + ": " + e.what());
  }
}

}  // namespace

DaemonStatus parse_status(const json& r) {
  return guarded("status reply", [&] {
    DaemonStatus s;
    s.protocol = r.value("protocol", 0);
    s.rig = r.value("rig", std::string());
    s.trigger_mode = r.value("trigger_mode", std::string());
    s.session = r.value("session", std::string());
    s.next_set_id = r.value("next_set_id", 0);
    s.sets = r.value("sets", 0);
    s.capturing = r.value("capturing", false);
    s.rig_complete = r.value("rig_complete", false);
    if (r.contains("board") && r["board"].is_object()) {
      const json& b = r["board"];
      s.board_cols = b.value("cols", 0);
      s.board_rows = b.value("rows", 0);
      s.square_mm = b.value("square_mm", 0.0);
    }
    for (const json& c : r.at("cameras")) {
      CameraState cam;
      cam.name = c.at("name").get<std::string>();
      cam.side = c.value("side", std::string());
      cam.connected = c.value("connected", false);
      cam.fps = c.value("fps", 0.0);
      cam.exposure_us = c.value("exposure_us", 0.0);
      cam.gain_db = c.value("gain_db", 0.0);
      if (c.contains("counters") && c["counters"].is_object()) {
        const json& k = c["counters"];
        cam.completed = k.value("completed", std::uint64_t{0});
        cam.failed = k.value("failed", std::uint64_t{0});
        cam.underruns = k.value("underruns", std::uint64_t{0});
        cam.missing = k.value("missing", std::uint64_t{0});
      }
      cam.last_error = c.value("last_error", std::string());
      s.cameras.push_back(std::move(cam));
    }
    s.valid = true;
    return s;
  });
}

SetSummary parse_set(const json& j) {
  return guarded("set", [&] {
    SetSummary s;
    s.id = j.at("id").get<int>();
    s.kind = j.value("kind", std::string("global"));
    s.camera = j.value("camera", std::string());
    s.created = j.value("created", std::string());
    s.spread_ms = j.value("spread_ms", 0.0);
    if (j.contains("frames") && j["frames"].is_array()) {
      for (const json& f : j["frames"]) {
        FrameQuality q;
        q.camera = f.value("camera", std::string());
        q.file = f.value("file", std::string());
        q.status = f.value("status", std::string());
        const auto qi = f.find("quality");
        if (qi != f.end() && qi->is_object()) {
          q.has_quality = true;
          q.found = qi->value("found", false);
          q.reason = qi->value("reason", std::string());
          q.corners = qi->value("corners", 0);
          q.expected = qi->value("expected", 0);
        }
        s.frames.push_back(std::move(q));
      }
    }
    return s;
  });
}

std::vector<SetSummary> parse_list_sets(const json& reply) {
  std::vector<SetSummary> sets;
  guarded("list_sets reply", [&] {
    for (const json& j : reply.at("sets")) sets.push_back(parse_set(j));
    return 0;
  });
  return sets;
}

DoctorResult parse_doctor(const json& r) {
  return guarded("doctor reply", [&] {
    DoctorResult d;
    for (const json& c : r.at("checks")) {
      d.checks.push_back({c.at("level").get<std::string>(), c.value("area", std::string()),
                          c.value("subject", std::string()), c.value("check", std::string()),
                          c.value("message", std::string()), c.value("fix", std::string())});
    }
    d.errors = r.value("errors", 0);
    d.warnings = r.value("warnings", 0);
    return d;
  });
}

}  // namespace rigcal::app
