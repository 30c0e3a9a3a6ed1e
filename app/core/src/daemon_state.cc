#include "rigcal/app/daemon_state.h"

#include <stdexcept>

#include "rigcal/acquire/protocol_messages.h"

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
  const protocol::Status m = protocol::read_status(r, "status");
  DaemonStatus s;
  s.protocol = m.protocol;
  s.rig = m.rig;
  s.trigger_mode = m.trigger_mode;
  s.session = m.session;
  s.next_set_id = m.next_set_id;
  s.sets = static_cast<int>(m.sets);
  s.capturing = m.capturing;
  s.rig_complete = m.rig_complete;
  s.board_cols = m.board.cols;
  s.board_rows = m.board.rows;
  s.square_mm = m.board.square_mm;
  for (const protocol::CameraStatus& c : m.cameras) {
    CameraState cam;
    cam.name = c.name;
    cam.side = c.side;
    cam.connected = c.connected;
    cam.fps = c.fps;
    cam.exposure_us = c.exposure_us;
    cam.gain_db = c.gain_db;
    cam.completed = c.counters.completed;
    cam.failed = c.counters.failed;
    cam.underruns = c.counters.underruns;
    cam.missing = c.counters.missing;
    cam.last_error = c.last_error;
    s.cameras.push_back(std::move(cam));
  }
  s.valid = true;
  return s;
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
