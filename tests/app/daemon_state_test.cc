// The GUI's view of the daemon's replies (daemon_state.h): protocol lines as the daemon writes
// them (built from the protocol's structs, protocol_messages.h) become the state the panels
// show, and a reply of the wrong shape is refused with the member named.

#include "rigcal/app/daemon_state.h"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "rigcal/acquire/control_protocol.h"
#include "rigcal/acquire/protocol_messages.h"

namespace {

using nlohmann::json;
namespace protocol = rigcal::protocol;

protocol::Status two_camera_status() {
  protocol::Status s;
  s.protocol = 1;
  s.rig = "bench2";
  s.trigger_mode = "software";
  s.session = "/srv/rigcal/sessions/20261214T033000Z";
  s.next_set_id = 7;
  s.sets = 6;
  s.capturing = true;
  s.rig_complete = false;
  s.board = {14, 13, 10.0};
  protocol::CameraStatus& a = s.cameras.emplace_back();
  a.name = "cam1";
  a.side = "front";
  a.connected = true;
  a.fps = 4.9;
  a.exposure_us = 8000;
  a.counters.completed = 1203;
  a.counters.missing = 1;
  protocol::CameraStatus& b = s.cameras.emplace_back();
  b.name = "cam3";
  b.side = "back";
  b.exposure_us = 9000;
  b.gain_db = 2;
  b.counters = {655, 3, 2, 4, 12, 2554781, 0, 1, 1};
  b.last_error =
      "lost at 2026-12-14T03:41:07Z: connection lost waiting for the frame; reconnecting every 2.0 s";
  s.guidance.state = "waiting";
  return s;
}

// A reply line as the daemon sends it, parsed back as the control client does.
json reply_line(const json& results) { return json::parse(rigcal::to_line(rigcal::ok_reply(3, results))); }

std::string parse_error(const json& reply) {
  try {
    rigcal::app::parse_status(reply);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(accepted)";
}

TEST(DaemonState, StatusReplyBecomesThePanelsState) {
  const rigcal::app::DaemonStatus s = rigcal::app::parse_status(reply_line(two_camera_status()));
  EXPECT_TRUE(s.valid);
  EXPECT_EQ(s.protocol, 1);
  EXPECT_EQ(s.rig, "bench2");
  EXPECT_EQ(s.trigger_mode, "software");
  EXPECT_EQ(s.session, "/srv/rigcal/sessions/20261214T033000Z");
  EXPECT_EQ(s.next_set_id, 7);
  EXPECT_EQ(s.sets, 6);
  EXPECT_TRUE(s.capturing);
  EXPECT_FALSE(s.rig_complete);
  EXPECT_EQ(s.board_cols, 14);
  EXPECT_EQ(s.board_rows, 13);
  EXPECT_DOUBLE_EQ(s.square_mm, 10.0);
  ASSERT_EQ(s.cameras.size(), 2u);
  EXPECT_EQ(s.cameras[0].name, "cam1");
  EXPECT_TRUE(s.cameras[0].connected);
  EXPECT_DOUBLE_EQ(s.cameras[0].fps, 4.9);
  EXPECT_DOUBLE_EQ(s.cameras[0].exposure_us, 8000);
  EXPECT_EQ(s.cameras[0].completed, 1203u);
  EXPECT_EQ(s.cameras[0].missing, 1u);
  EXPECT_EQ(s.cameras[0].last_error, "");
  EXPECT_EQ(s.cameras[1].side, "back");
  EXPECT_FALSE(s.cameras[1].connected);
  EXPECT_DOUBLE_EQ(s.cameras[1].gain_db, 2);
  EXPECT_EQ(s.cameras[1].completed, 655u);
  EXPECT_EQ(s.cameras[1].failed, 3u);
  EXPECT_EQ(s.cameras[1].underruns, 2u);
  EXPECT_EQ(s.cameras[1].missing, 4u);
  EXPECT_EQ(s.cameras[1].last_error, two_camera_status().cameras[1].last_error);
}

TEST(DaemonState, MembersAnOlderDaemonLacksTakeTheirDefaults) {
  const rigcal::app::DaemonStatus s =
      rigcal::app::parse_status(json{{"id", 1}, {"ok", true}, {"cameras", {{{"name", "cam1"}}}}});
  EXPECT_TRUE(s.valid);
  EXPECT_EQ(s.protocol, 0);
  EXPECT_EQ(s.board_cols, 0);
  ASSERT_EQ(s.cameras.size(), 1u);
  EXPECT_FALSE(s.cameras[0].connected);
  EXPECT_EQ(s.cameras[0].completed, 0u);
}

TEST(DaemonState, HostileStatusRepliesAreRefusedNamingTheMember) {
  auto with = [](const char* pointer, json value) {
    json r = reply_line(two_camera_status());
    r[json::json_pointer(pointer)] = std::move(value);
    return r;
  };
  EXPECT_EQ(parse_error(with("/cameras/1/fps", "fast")),
            "status.cameras[1].fps: expected a number, got string");
  EXPECT_EQ(parse_error(with("/cameras/0/counters/completed", -3)),
            "status.cameras[0].counters.completed: expected a count, got -3");
  EXPECT_EQ(parse_error(with("/cameras/1/name", nullptr)), "status.cameras[1].name: missing");
  EXPECT_EQ(parse_error(with("/cameras/0/connected", "yes")),
            "status.cameras[0].connected: expected true or false, got string");
  EXPECT_EQ(parse_error(with("/cameras", json::object())), "status.cameras: expected an array, got object");
  EXPECT_EQ(parse_error(with("/cameras/0", 5)), "status.cameras[0]: expected an object, got number");
  EXPECT_EQ(parse_error(with("/board", json::array())), "status.board: expected an object, got array");
  EXPECT_EQ(parse_error(with("/next_set_id", 1.5)), "status.next_set_id: expected a count, got 1.5");
  EXPECT_EQ(parse_error(with("/auto_capture/kind", "both")),
            "status.auto_capture.kind: expected \"global\" or \"intrinsic\", got \"both\"");
  json no_cameras = reply_line(two_camera_status());
  no_cameras.erase("cameras");
  EXPECT_EQ(parse_error(no_cameras), "status.cameras: missing");
  EXPECT_EQ(parse_error(json::array()), "status: expected an object, got array");
}

TEST(DaemonState, ListSetsAndDoctorRepliesBecomeTheirStructs) {
  const json page = reply_line(
      {{"next_set_id", 3},
       {"total", 2},
       {"offset", 0},
       {"sets",
        {{{"id", 1},
          {"kind", "global"},
          {"camera", ""},
          {"created", "2026-12-14T03:35:00Z"},
          {"spread_ms", 0.3},
          {"frames",
           {{{"camera", "cam1"},
             {"file", "cam1.png"},
             {"status", "success"},
             {"motion_px", 0.75},
             {"quality", protocol::FrameQuality{true, "", 182, 182, 3.2, 12.5}}},
            {{"camera", "cam2"}, {"file", "cam2.png"}, {"status", "success"}, {"quality", nullptr}}}}},
         {{"id", 2}, {"kind", "intrinsic"}, {"camera", "cam2"}, {"frames", json::array()}}}}});
  const auto sets = rigcal::app::parse_list_sets(page);
  ASSERT_EQ(sets.size(), 2u);
  EXPECT_EQ(sets[0].id, 1);
  EXPECT_DOUBLE_EQ(sets[0].spread_ms, 0.3);
  ASSERT_EQ(sets[0].frames.size(), 2u);
  EXPECT_TRUE(sets[0].frames[0].has_quality);
  EXPECT_TRUE(sets[0].frames[0].found);
  EXPECT_EQ(sets[0].frames[0].corners, 182);
  EXPECT_FALSE(sets[0].frames[1].has_quality);
  EXPECT_EQ(sets[0].frames[0].motion_px, 0.75);
  EXPECT_FALSE(sets[0].frames[1].motion_px) << "absent: not known";
  EXPECT_EQ(sets[1].kind, "intrinsic");
  EXPECT_EQ(sets[1].camera, "cam2");

  const auto doctor = rigcal::app::parse_doctor(reply_line({{"errors", 0},
                                                            {"warnings", 1},
                                                            {"checks",
                                                             {{{"level", "warning"},
                                                               {"area", "camera"},
                                                               {"subject", "cam2"},
                                                               {"check", "timing"},
                                                               {"message", "m"},
                                                               {"fix", "f"}}}}}));
  ASSERT_EQ(doctor.checks.size(), 1u);
  EXPECT_EQ(doctor.checks[0].subject, "cam2");
  EXPECT_EQ(doctor.checks[0].fix, "f");
  EXPECT_EQ(doctor.warnings, 1);

  EXPECT_THROW(rigcal::app::parse_list_sets(json{{"sets", {{{"kind", "global"}}}}}), std::invalid_argument);
  EXPECT_THROW(rigcal::app::parse_list_sets(
                   json{{"sets", {{{"id", 1}, {"frames", {{{"camera", "cam1"}, {"motion_px", "fast"}}}}}}}}),
               std::invalid_argument);
  EXPECT_THROW(rigcal::app::parse_doctor(json{{"checks", {{{"area", "usb"}}}}}), std::invalid_argument);
}

}  // namespace
