// What rigcal-ctl prints for status and cameras: problems first, one aligned row per camera with
// the disconnected and failing ones on top, the guidance table after; never the flattened
// member.member: value form.

#include "rigcal/acquire/status_text.h"

#include <gtest/gtest.h>

#include <sstream>
#include <string>
#include <vector>

#include "rigcal/acquire/protocol_messages.h"

namespace rigcal {
namespace {

using nlohmann::json;

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

// The index of the line that starts with `prefix`, or -1.
int line_starting(const std::vector<std::string>& lines, const std::string& prefix) {
  for (std::size_t k = 0; k < lines.size(); ++k) {
    if (lines[k].rfind(prefix, 0) == 0) return static_cast<int>(k);
  }
  return -1;
}

protocol::CameraStatus camera(const std::string& name, bool connected, double fps, std::uint64_t completed) {
  protocol::CameraStatus c;
  c.name = name;
  c.side = name == "cam3" ? "back" : "front";
  c.connected = connected;
  c.fps = fps;
  c.exposure_us = 8000;
  c.gain_db = 2;
  c.counters.completed = completed;
  return c;
}

// bench4 with cam3 lost and cam2 losing frames.
protocol::Status rig_with_problems() {
  protocol::Status s;
  s.rig = "bench4";
  s.trigger_mode = "software";
  s.session = "/srv/rigcal/sessions/20261214T033000Z";
  s.next_set_id = 7;
  s.sets = 6;
  s.board = {14, 13, 10};
  s.cameras.push_back(camera("cam1", true, 4.9, 1203));
  s.cameras.push_back(camera("cam2", true, 4.8, 1180));
  s.cameras[1].counters.missing = 1;
  s.cameras[1].counters.failed = 3;
  s.cameras[1].counters.missing_packets = 12;
  s.cameras.push_back(camera("cam3", false, 0, 655));
  s.cameras[2].counters.disconnects = 1;
  s.cameras[2].last_error =
      "lost at 2026-12-14T03:41:07Z: control of the camera lost (heartbeat failed); reconnecting every 2.0 s";
  return s;
}

TEST(StatusText, ProblemsFirstThenOneAlignedRowPerCameraFailingOnTop) {
  const std::string text = status_to_text(rig_with_problems());
  const std::vector<std::string> lines = lines_of(text);
  ASSERT_GE(lines.size(), 10u) << text;
  EXPECT_EQ(lines[0],
            "rigcal-acquire: rig bench4, software trigger, 2 of 3 cameras connected, idle; session "
            "/srv/rigcal/sessions/20261214T033000Z");
  EXPECT_EQ(lines[1], "problems:");
  EXPECT_EQ(
      lines[2],
      "  cam3 disconnected: lost at 2026-12-14T03:41:07Z: control of the camera lost (heartbeat failed); "
      "reconnecting every 2.0 s (capture_global is refused until it is back)");
  EXPECT_EQ(lines[3],
            "  cam2 since the daemon started: 1 frame missing, 3 frames incomplete, 12 GigE packets missing");
  EXPECT_EQ(lines[4], "cameras:");
  EXPECT_EQ(lines[5],
            "  camera  side   connected  fps  exposure us  gain dB  frames  missing  incomplete  last error");
  EXPECT_EQ(
      lines[6].rfind(
          "  cam3    back   no         0.0         8000      2.0     655        0           0  lost at ", 0),
      0u)
      << lines[6];
  EXPECT_EQ(lines[7],
            "  cam2    front  yes        4.8         8000      2.0    1180        1           3  -");
  EXPECT_EQ(lines[8],
            "  cam1    front  yes        4.9         8000      2.0    1203        0           0  -");
  EXPECT_EQ(lines[9], "sets: 6 in the session, the next is set 7; board 14x13 inner corners, 10 mm squares");
  EXPECT_EQ(lines[10], "guidance: waiting, 0 global and 0 intrinsic sets");
  EXPECT_EQ(lines.back(), "auto-capture: off");
  EXPECT_EQ(text.find("counters"), std::string::npos) << "not flattened: " << text;
  EXPECT_EQ(text.find("cameras["), std::string::npos) << "not flattened: " << text;
}

TEST(StatusText, AHealthyRigHasNoProblemsAndTheRigsOrder) {
  protocol::Status s = rig_with_problems();
  s.cameras[1].counters = {};
  s.cameras[1].counters.resyncs = 4;  // recovered frames are no problem
  s.cameras[2] = camera("cam3", true, 5, 700);
  s.cameras[2].counters.disconnects = 2;  // lost twice, back now
  s.capturing = true;
  const std::vector<std::string> lines = lines_of(status_to_text(s));
  EXPECT_NE(lines[0].find("3 of 3 cameras connected, capturing;"), std::string::npos) << lines[0];
  EXPECT_EQ(lines[1], "problems:");
  EXPECT_EQ(lines[2], "  cam3 since the daemon started: 2 earlier disconnects");
  const int header = line_starting(lines, "  camera ");
  ASSERT_GT(header, 0);
  EXPECT_EQ(lines[static_cast<std::size_t>(header) + 1].rfind("  cam3 ", 0), 0u) << "cam3 has a problem";
  EXPECT_EQ(lines[static_cast<std::size_t>(header) + 2].rfind("  cam1 ", 0), 0u);
  EXPECT_EQ(lines[static_cast<std::size_t>(header) + 3].rfind("  cam2 ", 0), 0u);

  s.cameras[2].counters.disconnects = 0;
  const std::vector<std::string> healthy = lines_of(status_to_text(s));
  EXPECT_EQ(healthy[1], "problems: none");
  EXPECT_EQ(healthy[4].rfind("  cam1 ", 0), 0u) << "the rig's order";
  EXPECT_EQ(healthy[5].rfind("  cam2 ", 0), 0u);
  EXPECT_EQ(healthy[6].rfind("  cam3 ", 0), 0u);
}

// A rejected G is a problem, named before the cameras, and the guidance block says why and which
// sets to look at, with none of the rejected solution's sigma (4400 mm would read as a figure).
TEST(StatusText, ARejectedGuidanceIsAProblemWithItsReasonAndSets) {
  protocol::Status s = rig_with_problems();
  s.cameras.resize(2);
  s.cameras[1].counters = {};
  protocol::Guidance& g = s.guidance;
  g.state = "rejected";
  g.message = "overall RMS 71.2 px exceeds quality.max_rms_px 1";
  g.global_sets = 11;
  g.rms_px = 71.2;
  g.suspect_sets = {5, 11};
  g.index = protocol::GuidanceParameter{1.7, 0.3, 1e-4, false};
  g.cameras.push_back({"cam1", true, 0, 0, 0.5, 0.5, false});
  g.cameras.push_back({"cam3", false, 4400, 3.2, 0.5, 0.5, false});
  g.has_targets = true;
  const std::string text = status_to_text(s);
  const std::vector<std::string> lines = lines_of(text);
  EXPECT_EQ(lines[1], "problems:");
  EXPECT_EQ(lines[2],
            "  guidance rejected: overall RMS 71.2 px exceeds quality.max_rms_px 1; look at sets 5, 11");
  EXPECT_NE(text.find("guidance: rejected, 11 global and 0 intrinsic sets, rms 71.2 px"), std::string::npos)
      << text;
  EXPECT_NE(text.find("\n  rejected: overall RMS 71.2 px exceeds quality.max_rms_px 1; look at sets 5, 11\n"),
            std::string::npos)
      << text;
  EXPECT_EQ(text.find("4.4e+03"), std::string::npos) << "no sigma of the rejected solution: " << text;
  EXPECT_EQ(text.find(" met"), std::string::npos) << text;
  EXPECT_EQ(text.find("cam3"), std::string::npos) << text;

  g.state = "solved";
  g.message.clear();
  g.suspect_sets = {7};
  g.cameras[1].position_mm = 0.03;
  const std::string solved = status_to_text(s);
  EXPECT_NE(solved.find("problems: none\n"), std::string::npos) << solved;
  EXPECT_NE(solved.find("  taken out as inconsistent: set 7\n"), std::string::npos) << solved;
  EXPECT_NE(solved.find("cam3"), std::string::npos) << solved;

  g.state = "failed";
  g.message = "the solve did not converge";
  EXPECT_EQ(lines_of(status_to_text(s))[2], "  guidance failed: the solve did not converge");
}

TEST(StatusText, TheGuidanceIsATable) {
  protocol::Status s = rig_with_problems();
  s.guidance = protocol::read_guidance(
      json::parse(R"J({"state":"solved","message":"","global_sets":12,"intrinsic_sets":30,"rms_px":0.11,
    "solve_ms":420.5,"index":{"value":1.5163,"sigma":2.1e-5,"target":1e-4,"met":true},"thickness_mm":null,
    "targets":{"position_mm":0.02,"orientation_deg":0.005,"index":1e-4,"focal_px":null,"principal_px":null},
    "cameras":[{"name":"cam1","master":true,"position_mm":0,"orientation_deg":0,"focal_px":0.21,"principal_px":0.30,"met":true},
               {"name":"cam3","master":false,"position_mm":0.031,"orientation_deg":0.004,"focal_px":0.25,"principal_px":0.31,"met":false}],
    "has_targets":true,"enough":false,"limiting":"cam3 position 0.031 mm (target 0.020 mm)","history":[],
    "suggestion":{"kind":"global","camera":null,"predicted":{"position_mm":0.025,"orientation_deg":0.0041,"index":1.9e-5,
      "focal_px":0.2,"principal_px":0.3,"enough":false},"outline":{}},"intrinsic_suggestions":[]})J"),
      "guidance");
  s.auto_capture.enabled = true;
  s.auto_capture.state = "moving";
  s.auto_capture.message = "board moving (cam2)";
  const std::string text = status_to_text(s);
  EXPECT_NE(text.find("guidance: solved, 12 global and 30 intrinsic sets"), std::string::npos) << text;
  EXPECT_NE(text.find("cam1 (master)"), std::string::npos) << text;
  EXPECT_NE(text.find("0.031 / 0.02"), std::string::npos) << text;
  EXPECT_NE(text.find("NOT MET"), std::string::npos) << text;
  EXPECT_NE(text.find("n 1.52, 1 sigma 2.1e-05 / 0.0001 met"), std::string::npos) << text;
  EXPECT_NE(text.find("limiting: cam3 position 0.031 mm (target 0.020 mm)"), std::string::npos) << text;
  EXPECT_NE(text.find("next global set, predicted: position 0.025 mm, orientation 0.0041 deg, n 1.9e-05"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("auto-capture: on for global sets, moving: board moving (cam2)"), std::string::npos)
      << text;
  EXPECT_EQ(text.find("guidance.cameras"), std::string::npos) << "not flattened";
  // The same block for a reply that carries G and A alone (auto_capture's reply).
  EXPECT_NE(text.find(guidance_to_text(json(s.guidance), json(s.auto_capture))), std::string::npos) << text;
}

TEST(StatusText, CamerasListsTheDisconnectedFirstAndMarksTheMaster) {
  protocol::Cameras m;
  m.cameras.push_back({"cam1", "front", "aravis", "22334455", "22334455", 2592, 2048, "Mono8", true, true});
  m.cameras.push_back({"cam2", "back", "aravis", "22334457", "", 2592, 2048, "Mono12", false, false});
  const std::vector<std::string> lines = lines_of(cameras_to_text(m));
  ASSERT_EQ(lines.size(), 7u) << cameras_to_text(m);
  EXPECT_EQ(lines[0], "1 of 2 cameras connected");
  EXPECT_EQ(lines[1], "problems:");
  EXPECT_EQ(lines[2], "  cam2 disconnected (rigcal-ctl status says why)");
  EXPECT_EQ(lines[3], "cameras:");
  EXPECT_EQ(lines[4],
            "  camera         side   connected  backend  serial    image      pixel format  device");
  EXPECT_EQ(lines[5],
            "  cam2           back   no         aravis   -         2592x2048  Mono12        22334457");
  EXPECT_EQ(lines[6],
            "  cam1 (master)  front  yes        aravis   22334455  2592x2048  Mono8         22334455");
}

}  // namespace
}  // namespace rigcal
