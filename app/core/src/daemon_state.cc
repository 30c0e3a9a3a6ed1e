#include "rigcal/app/daemon_state.h"

#include "rigcal/acquire/protocol_messages.h"

namespace rigcal::app {
using nlohmann::json;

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

namespace {

SetSummary summary_of(const protocol::SetInfo& m) {
  SetSummary s;
  s.id = m.id;
  s.kind = m.kind;
  s.camera = m.camera;
  s.created = m.created;
  s.spread_ms = m.spread_ms;
  for (const protocol::SetFrame& f : m.frames) {
    FrameQuality q;
    q.camera = f.camera;
    q.file = f.file;
    q.status = f.status;
    q.motion_px = f.motion_px;
    if (f.quality) {
      q.has_quality = true;
      q.found = f.quality->found;
      q.reason = f.quality->reason;
      q.corners = static_cast<int>(f.quality->corners);
      q.expected = f.quality->expected;
    }
    s.frames.push_back(std::move(q));
  }
  return s;
}

}  // namespace

SetSummary parse_set(const json& j) { return summary_of(protocol::read_set_info(j, "set")); }

std::vector<SetSummary> parse_list_sets(const json& reply) {
  std::vector<SetSummary> sets;
  for (const protocol::SetInfo& s : protocol::read_list_sets_page(reply, "list_sets reply").sets) {
    sets.push_back(summary_of(s));
  }
  return sets;
}

DoctorResult parse_doctor(const json& r) { return protocol::read_doctor_reply(r, "doctor reply"); }

}  // namespace rigcal::app
