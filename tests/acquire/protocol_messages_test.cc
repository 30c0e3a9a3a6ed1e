// The control protocol's messages as structs (protocol_messages.h): a message built from its
// struct is the line docs/protocol.md shows (members sorted, doubles written as doubles), every
// struct reads back what it wrote, and a member of the wrong shape is refused with its place.

#include "rigcal/acquire/protocol_messages.h"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "rigcal/acquire/control_protocol.h"
#include "rigcal/acquire/doctor.h"
#include "rigcal/acquire/live_guidance.h"
#include "rigcal/acquire/set_index.h"

namespace rigcal::protocol {
namespace {

using nlohmann::json;

template <typename T>
std::string error_of(const json& j) {
  try {
    (void)j.get<T>();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(accepted)";
}

TEST(ProtocolMessages, MessagesAreTheDocumentedLines) {
  SetFeatureResult feature{"cam1", "exposure_us", 8000};
  EXPECT_EQ(to_line(ok_reply(3, feature)),
            "{\"camera\":\"cam1\",\"feature\":\"exposure_us\",\"id\":3,\"ok\":true,\"value\":8000.0}\n");
  EXPECT_EQ(to_line(SetsEvent{"added", 7, "global", "", 8, 7}),
            "{\"action\":\"added\",\"camera\":\"\",\"event\":\"sets\",\"kind\":\"global\",\"next_set_id\":8,"
            "\"set\":7,\"sets\":7}\n");
  EXPECT_EQ(to_line(CameraEvent{"cam3", true, "reconnected after 12.4 s"}),
            "{\"camera\":\"cam3\",\"connected\":true,\"event\":\"camera\",\"reason\":\"reconnected after "
            "12.4 s\"}\n");
  EXPECT_EQ(to_line(AutoCaptureEvent{17, "global", std::nullopt, "auto-captured global set 17"}),
            "{\"camera\":null,\"event\":\"auto_capture\",\"kind\":\"global\",\"message\":\"auto-captured "
            "global set "
            "17\",\"set\":17}\n");
  EXPECT_EQ(to_line(ok_reply(7, DeleteSetResult{5, "trash/000005"})),
            "{\"id\":7,\"moved_to\":\"trash/000005\",\"ok\":true,\"set\":5}\n");
  EXPECT_EQ(to_line(ok_reply(9, PreviewSubscription{{"cam1", "cam3"}, 5, 648})),
            "{\"cameras\":[\"cam1\",\"cam3\"],\"id\":9,\"max_fps\":5.0,\"max_width\":648,\"ok\":true}\n");
  EXPECT_EQ(to_line(FrameQuality{true, "", 182, 182, 3.25, 12.5}),
            "{\"corners\":182,\"expected\":182,\"found\":true,\"reason\":\"\",\"sharpness_px\":3.25,\"tilt_"
            "deg\":12.5}\n");
  PreviewEvent preview;
  preview.camera = "cam1";
  preview.seq = 1042;
  preview.width = 2;
  preview.height = 1;
  preview.scale = 4;
  preview.timestamp_ns = 1765683730123456789;
  preview.data = "AAE=";
  EXPECT_EQ(
      to_line(preview),
      "{\"camera\":\"cam1\",\"data\":\"AAE=\",\"detection\":null,\"event\":\"preview\",\"format\":\"mono8\","
      "\"height\":1,\"scale\":4.0,\"seq\":1042,\"timestamp_ns\":1765683730123456789,\"width\":2}\n");
  preview.detection =
      PreviewDetection{false, "no 14x13 board found", 1040, {}, std::nullopt, std::nullopt, 182};
  EXPECT_NE(
      to_line(preview).find("\"detection\":{\"corners\":[],\"expected\":182,\"found\":false,\"origin\":null,"
                            "\"reason\":\"no 14x13 board found\",\"seq\":1040,\"x_end\":null}"),
      std::string::npos)
      << to_line(preview);
}

TEST(ProtocolMessages, EveryStructReadsBackWhatItWrote) {
  Status s;
  s.protocol = 1;
  s.rig = "bench4";
  s.trigger_mode = "action";
  s.session = "/s";
  s.next_set_id = 9;
  s.sets = 8;
  s.capturing = true;
  s.rig_complete = true;
  s.board = {14, 13, 10.5};
  s.cameras.push_back({"cam1", "front", true, 4.9, 8000, 1.5, {1, 2, 3, 4, 5, 6, 7, 8}, ""});
  s.guidance.state = "solved";
  s.guidance.update = 3;
  s.auto_capture = {
      true, "intrinsic", std::string("cam1"), 1, 1.5, 20, 5, "still", "board still for 0.4 s of 1.0 s"};
  const json written = s;
  EXPECT_EQ(json(written.get<Status>()), written);

  Cameras c;
  c.cameras.push_back({"cam1", "back", "aravis", "22334455", "22334455", 2592, 2048, "Mono8", true, true});
  EXPECT_EQ(json(json(c).get<Cameras>()), json(c));

  PreviewEvent p;
  p.camera = "cam2";
  p.seq = 5;
  p.width = 3;
  p.height = 2;
  p.scale = 2;
  p.data = "AAECAwQF";
  p.detection = PreviewDetection{
      true, "", 4, {{1.5, 2.5}, {3, 4}}, std::array<double, 2>{1.5, 2.5}, std::array<double, 2>{3, 4}, 2};
  EXPECT_EQ(json(json(p).get<PreviewEvent>()), json(p));

  const AutoCaptureEvent a{18, "intrinsic", std::string("cam2"), "auto-captured intrinsic set 18 of cam2"};
  EXPECT_EQ(json(json(a).get<AutoCaptureEvent>()), json(a));
  const SetsEvent e{"deleted", 5, "intrinsic", "cam2", 9, 6};
  EXPECT_EQ(json(json(e).get<SetsEvent>()), json(e));
  const GuidanceEvent g{Guidance{}};
  EXPECT_EQ(json(json(g).get<GuidanceEvent>()), json(g));
}

TEST(ProtocolMessages, MembersOfTheWrongShapeAreRefusedWithTheirPlace) {
  json status = Status{};
  status["cameras"] = json::array({CameraStatus{}, CameraStatus{}, CameraStatus{}});
  for (auto& c : status["cameras"]) c["name"] = "cam";
  status["cameras"][2]["fps"] = "fast";
  EXPECT_EQ(error_of<Status>(status), "status.cameras[2].fps: expected a number, got string");
  status["cameras"][2]["fps"] = 1.0;
  status["cameras"][1]["counters"]["resyncs"] = "many";
  EXPECT_EQ(error_of<Status>(status), "status.cameras[1].counters.resyncs: expected a count, got \"many\"");

  json preview = PreviewEvent{"cam1", 1, 2, 1, 1.0, "mono8", 0, "AAE=", std::nullopt};
  preview.erase("seq");
  EXPECT_EQ(error_of<PreviewEvent>(preview), "preview event.seq: missing");
  preview["seq"] = 1;
  preview["detection"] = {{"corners", {{1, 2}, {3}}}};
  EXPECT_EQ(error_of<PreviewEvent>(preview), "preview event.detection.corners[1]: expected [x, y], got [3]");
  preview["detection"] = {{"origin", "top left"}};
  EXPECT_EQ(error_of<PreviewEvent>(preview),
            "preview event.detection.origin: expected [x, y], got \"top left\"");

  EXPECT_EQ(error_of<AutoCaptureEvent>(json{{"event", "auto_capture"}}), "auto_capture event.set: missing");
  EXPECT_EQ(error_of<AutoCaptureState>(json{{"still_s", -1}}), "auto_capture.still_s: negative (-1.000000)");
  EXPECT_EQ(error_of<Cameras>(json{{"cameras", {{{"name", "cam1"}, {"width", "wide"}}}}}),
            "cameras.cameras[0].width: expected a count, got \"wide\"");
  EXPECT_EQ(error_of<SetsEvent>(json{{"kind", "both"}}),
            "sets event.kind: expected \"global\" or \"intrinsic\", got \"both\"");
  EXPECT_EQ(error_of<GuidanceEvent>(json{{"event", "guidance"}}), "guidance event.guidance: missing");
}

// The daemon's G before any set: what status carries at start (docs/protocol.md, "The live
// guidance G"), members and number types as published.
TEST(ProtocolMessages, TheStartingGuidanceIsTheDocumentedShape) {
  RigConfig rig;
  rig.name = "bench2";
  rig.master = "cam1";
  for (const char* name : {"cam1", "cam2"}) {
    CameraConfig c;
    c.name = name;
    c.device = std::string("/recordings/") + name;
    c.backend = Backend::kFake;
    rig.cameras.push_back(c);
  }
  rig.quality.target_sigma_mm = 0.02;
  rig.quality.target_sigma_index = 1e-4;
  const LiveGuidance live(rig, [](const Guidance&) {});
  EXPECT_EQ(to_line(live.guidance()),
            R"({"cameras":[{"focal_px":0.0,"master":true,"met":false,"name":"cam1",)"
            R"("orientation_deg":0.0,"position_mm":0.0,"principal_px":0.0},{"focal_px":0.0,)"
            R"("master":false,"met":false,"name":"cam2","orientation_deg":0.0,"position_mm":0.0,)"
            R"("principal_px":0.0}],"enough":false,"global_sets":0,"has_targets":true,"history":[],)"
            R"("index":null,"intrinsic_sets":0,"intrinsic_suggestions":[],"limiting":"",)"
            R"("message":"no set yet","rms_px":0.0,"solve_ms":0.0,"state":"waiting","suggestion":null,)"
            R"("suspect_cameras":[],"suspect_sets":[],)"
            R"("targets":{"focal_px":null,"index":0.0001,"orientation_deg":null,"position_mm":0.02,)"
            R"("principal_px":null},"thickness_mm":null,"update":0})"
            "\n");
}

// rigcal-doctor --json and the doctor reply: one object per check with the printed line.
TEST(ProtocolMessages, TheDoctorReportIsTheDocumentedShape) {
  DoctorReport report;
  report.checks.push_back({CheckLevel::kOk, "gige", "eth1", "mtu", "MTU 9000: jumbo frames", ""});
  report.checks.push_back({CheckLevel::kWarning, "camera", "cam2", "timing",
                           "exposure 9.0 ms + 4.1 ms transfer", "give the cameras similar exposures"});
  EXPECT_EQ(to_line(ok_reply(11, report_to_json(report))),
            R"({"checks":[{"area":"gige","check":"mtu","fix":"","level":"ok",)"
            R"("line":"ok      gige   eth1  mtu: MTU 9000: jumbo frames",)"
            R"("message":"MTU 9000: jumbo frames","subject":"eth1"},{"area":"camera","check":"timing",)"
            R"("fix":"give the cameras similar exposures","level":"warning",)"
            R"("line":"warning camera cam2  timing: exposure 9.0 ms + 4.1 ms transfer  -> )"
            R"(give the cameras similar exposures",)"
            R"("message":"exposure 9.0 ms + 4.1 ms transfer","subject":"cam2"}],"errors":0,)"
            R"("exit_code":1,"id":11,"ok":true,"warnings":1})"
            "\n");
}

// A list_sets page and the capture reply's set: the index's entries as published.
TEST(ProtocolMessages, TheSetEntriesAreTheDocumentedShape) {
  SetIndex index;
  SetRecord global;
  global.id = 1;
  global.kind = SetKind::kGlobal;
  global.spread_ms = 0.3;
  global.created = "2026-12-14T03:35:00Z";
  global.frames.push_back({});
  global.frames.back().camera = "cam1";
  global.frames.back().file = "cam1.png";
  global.frames.back().motion_px = 0.125;
  global.frames.back().status = "success";
  index.put(global, json::parse(R"({"cam1":{"found":true,"reason":"","corners":182,"expected":182,
                                    "sharpness_px":3.2,"tilt_deg":12.5}})"));
  SetRecord intrinsic;
  intrinsic.id = 2;
  intrinsic.kind = SetKind::kIntrinsic;
  intrinsic.camera = "cam2";
  intrinsic.created = "2026-12-14T03:36:00Z";
  intrinsic.frames.push_back({});
  intrinsic.frames.back().camera = "cam2";
  intrinsic.frames.back().file = "cam2.png";
  intrinsic.frames.back().status = "success";
  index.put(intrinsic);
  EXPECT_EQ(
      to_line(index.page(0, 1000)),
      R"([{"camera":"","created":"2026-12-14T03:35:00Z","frames":[{"camera":"cam1","file":"cam1.png",)"
      R"("motion_px":0.125,"quality":{"corners":182,"expected":182,"found":true,"reason":"","sharpness_px":3.2,)"
      R"("tilt_deg":12.5},"status":"success"}],"id":1,"kind":"global","spread_ms":0.3},)"
      R"({"camera":"cam2","created":"2026-12-14T03:36:00Z","frames":[{"camera":"cam2",)"
      R"("file":"cam2.png","motion_px":null,"quality":null,"status":"success"}],"id":2,"kind":"intrinsic",)"
      R"("spread_ms":0.0}])"
      "\n");
}

// G with every part the daemon fills after a solve (docs/protocol.md's example, its placeholders
// given values): the struct writes the documented members with the daemon's number types.
TEST(ProtocolMessages, TheSolvedGuidanceIsTheDocumentedLine) {
  Guidance g;
  g.state = "solved";
  g.update = 8;
  g.global_sets = 12;
  g.intrinsic_sets = 30;
  g.rms_px = 0.11;
  g.solve_ms = 420.5;
  g.index = GuidanceParameter{1.5163, 2.1e-5, 1e-4, true};
  g.targets = {0.02, 0.005, 1e-4, std::nullopt, std::nullopt};
  g.cameras.push_back({"cam1", true, 0, 0, 0.21, 0.3, true});
  g.has_targets = true;
  g.limiting = "cam3 position 0.031 mm (target 0.020 mm)";
  g.history.push_back({3, 0, {0.41, 0.05, 3e-4, 2.1, 3.0}});
  Suggestion s;
  s.predicted = {{0.025, 0.004, 1.9e-5, 0.2, 0.3}, false};
  s.outline["cam1"] = {{{100, 200}}, {{900, 210}}, {{880, 700}}, {{110, 690}}};
  s.pose = BoardPose{{{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}}, {{0, 0, 350}}};
  g.suggestion = s;
  Suggestion i;
  i.kind = "intrinsic";
  i.camera = "cam2";
  i.predicted = {{0.5, 0.1, std::nullopt, 0.15, 0.2}, false};
  i.pose = BoardPose{};
  g.intrinsic_suggestions.push_back(i);
  const std::string line = to_line(GuidanceEvent{g});
  EXPECT_EQ(
      line,
      R"({"event":"guidance","guidance":{"cameras":[{"focal_px":0.21,"master":true,"met":true,)"
      R"("name":"cam1","orientation_deg":0.0,"position_mm":0.0,"principal_px":0.3}],"enough":false,)"
      R"("global_sets":12,"has_targets":true,"history":[{"focal_px":2.1,"global_sets":3,"index":0.0003,)"
      R"("intrinsic_sets":0,"orientation_deg":0.05,"position_mm":0.41,"principal_px":3.0}],)"
      R"("index":{"met":true,"sigma":2.1e-05,"target":0.0001,"value":1.5163},"intrinsic_sets":30,)"
      R"("intrinsic_suggestions":[{"camera":"cam2","kind":"intrinsic","outline":{},)"
      R"("pose":{"R":[[0.0,0.0,0.0],[0.0,0.0,0.0],[0.0,0.0,0.0]],"t_mm":[0.0,0.0,0.0]},)"
      R"("predicted":{"enough":false,"focal_px":0.15,"index":null,"orientation_deg":0.1,)"
      R"J("position_mm":0.5,"principal_px":0.2}}],"limiting":"cam3 position 0.031 mm (target 0.020 mm)",)J"
      R"("message":"","rms_px":0.11,"solve_ms":420.5,"state":"solved","suggestion":{"camera":null,)"
      R"("kind":"global","outline":{"cam1":[[100.0,200.0],[900.0,210.0],[880.0,700.0],[110.0,690.0]]},)"
      R"("pose":{"R":[[1.0,0.0,0.0],[0.0,1.0,0.0],[0.0,0.0,1.0]],"t_mm":[0.0,0.0,350.0]},)"
      R"("predicted":{"enough":false,"focal_px":0.2,"index":1.9e-05,"orientation_deg":0.004,)"
      R"("position_mm":0.025,"principal_px":0.3}},"suspect_cameras":[],"suspect_sets":[],)"
      R"("targets":{"focal_px":null,"index":0.0001,)"
      R"("orientation_deg":0.005,"position_mm":0.02,"principal_px":null},"thickness_mm":null,)"
      R"("update":8}})"
      "\n");
  const json written = json::parse(line);
  EXPECT_EQ(json(written.get<GuidanceEvent>()), written) << "reads back what it wrote";
}

// A rejected G (the live quality gate failed): its reason and the sets and cameras to look at
// cross the wire and come back; what the operator reads is one line naming them.
TEST(ProtocolMessages, TheRejectedGuidanceCarriesItsReasonAndSuspects) {
  Guidance g;
  g.state = "rejected";
  g.message = "cam3 moved between sets 10 and 11: 0.30 mm, 0.04 deg";
  g.update = 12;
  g.global_sets = 11;
  g.rms_px = 71.2;
  g.suspect_sets = {10, 11};
  g.suspect_cameras = {"cam3"};
  g.cameras.push_back({"cam3", false, 4400, 3.1, 900, 800, false});
  const std::string line = to_line(GuidanceEvent{g});
  const json written = json::parse(line);
  EXPECT_EQ(written["guidance"]["state"], "rejected");
  EXPECT_EQ(written["guidance"]["suspect_sets"], json({10, 11}));
  EXPECT_EQ(written["guidance"]["suspect_cameras"], json({"cam3"}));
  const Guidance back = read_guidance_event(written, "guidance event").guidance;
  EXPECT_EQ(back.state, "rejected");
  EXPECT_EQ(back.message, g.message);
  EXPECT_EQ(back.suspect_sets, g.suspect_sets);
  EXPECT_EQ(back.suspect_cameras, g.suspect_cameras);
  EXPECT_EQ(json(back), written["guidance"]) << "reads back what it wrote";
  EXPECT_EQ(rejection_text(back),
            "rejected: cam3 moved between sets 10 and 11: 0.30 mm, 0.04 deg; look at sets 10, 11 of cam3");

  g.suspect_cameras.clear();
  g.suspect_sets = {5};
  EXPECT_EQ(rejection_text(g),
            "rejected: cam3 moved between sets 10 and 11: 0.30 mm, 0.04 deg; look at set 5");
  g.state = "solved";
  EXPECT_EQ(rejection_text(g), "") << "only a rejected G is one";

  json bad = written["guidance"];
  bad["suspect_sets"] = {10, "11"};
  EXPECT_EQ(error_of<Guidance>(bad),
            "guidance.suspect_sets[1]: expected a set id (a positive integer), got \"11\"");
  bad["suspect_sets"] = {0};
  EXPECT_EQ(error_of<Guidance>(bad),
            "guidance.suspect_sets[0]: expected a set id (a positive integer), got 0");
  bad["suspect_sets"] = json::array();
  bad["suspect_cameras"] = {""};
  EXPECT_EQ(error_of<Guidance>(bad), "guidance.suspect_cameras[0]: expected a camera name, got \"\"");
  bad.erase("suspect_cameras");
  bad.erase("suspect_sets");
  EXPECT_TRUE(read_guidance(bad, "guidance").suspect_sets.empty()) << "an older daemon's G still reads";
}

// The typed set entries, reload and doctor replies write what the daemon's writers write.
TEST(ProtocolMessages, TheSetReloadAndDoctorRepliesAreTheDocumentedLines) {
  SetInfo global{1, "global", "", "2026-12-14T03:35:00Z", 0.3, {}};
  global.frames.push_back({"cam1", "cam1.png", "success", FrameQuality{true, "", 182, 182, 3.2, 12.5}, 0.25});
  SetInfo intrinsic{2, "intrinsic", "cam2", "2026-12-14T03:36:00Z", 0, {}};
  intrinsic.frames.push_back({"cam2", "cam2.png", "success", std::nullopt, std::nullopt});
  const ListSetsPage page{9, 2, 0, {global, intrinsic}};
  EXPECT_EQ(
      to_line(ok_reply(6, page)),
      R"({"id":6,"next_set_id":9,"offset":0,"ok":true,"sets":[{"camera":"","created":"2026-12-14T03:35:00Z",)"
      R"("frames":[{"camera":"cam1","file":"cam1.png","motion_px":0.25,"quality":{"corners":182,"expected":182,"found":true,)"
      R"("reason":"","sharpness_px":3.2,"tilt_deg":12.5},"status":"success"}],"id":1,"kind":"global",)"
      R"("spread_ms":0.3},{"camera":"cam2","created":"2026-12-14T03:36:00Z","frames":[{"camera":"cam2",)"
      R"("file":"cam2.png","motion_px":null,"quality":null,"status":"success"}],"id":2,"kind":"intrinsic",)"
      R"("spread_ms":0.0}],"total":2})"
      "\n");
  EXPECT_EQ(json(json(page).get<ListSetsPage>()), json(page));

  CaptureResult capture{global, false, std::string("cannot fsync sets/: EIO")};
  EXPECT_EQ(json(capture)["warning"], "cannot fsync sets/: EIO");
  EXPECT_EQ(json(json(capture).get<CaptureResult>()), json(capture));
  capture.durable = true;
  capture.warning.reset();
  EXPECT_FALSE(json(capture).contains("warning")) << "absent, not null, when durable";

  const ReloadResult reload{{{"cam1", 8000, 0}}, {"cameras added, removed or changed need a restart"}, {}};
  EXPECT_EQ(to_line(ok_reply(8, reload)),
            R"({"applied":[{"camera":"cam1","exposure_us":8000.0,"gain_db":0.0}],"errors":[],"id":8,)"
            R"("not_applied":["cameras added, removed or changed need a restart"],"ok":true})"
            "\n");
  EXPECT_EQ(json(json(reload).get<ReloadResult>()), json(reload));

  DoctorReport report;
  report.checks.push_back(
      {CheckLevel::kError, "camera", "cam3", "found", "the daemon has lost it: EIO", "-"});
  const json doctor = report_to_json(report);
  EXPECT_EQ(json(doctor_reply(report)), doctor);
  EXPECT_EQ(json(doctor.get<DoctorReply>()), doctor);
}

TEST(ProtocolMessages, RepliesOfTheWrongShapeAreRefusedWithTheirPlace) {
  json g = Guidance{};
  g["state"] = "thinking";
  EXPECT_EQ(error_of<Guidance>(g),
            "guidance.state: expected waiting, solving, solved, failed or rejected, got \"thinking\"");
  g["state"] = "solved";
  Suggestion s;
  s.pose = BoardPose{};
  g["suggestion"] = s;
  g["suggestion"]["pose"]["R"][1] = {1, 2};
  EXPECT_EQ(error_of<Guidance>(g), "guidance.suggestion.pose.R[1]: expected 3 numbers, got [1,2]");
  g["suggestion"]["kind"] = "intrinsic";
  EXPECT_EQ(error_of<Guidance>(g), "guidance.suggestion.camera: an intrinsic suggestion names its camera");
  json status = Status{};
  status["guidance"] = {{"state", "solved"}, {"history", {{{"position_mm", -1}}}}};
  EXPECT_EQ(error_of<Status>(status), "status.guidance.history[0].position_mm: negative (-1.000000)");

  EXPECT_EQ(error_of<ListSetsPage>(json{{"sets", {{{"kind", "global"}}}}}),
            "list_sets reply.sets[0].id: missing");
  EXPECT_EQ(
      error_of<ListSetsPage>(json{{"sets", {{{"id", 1}, {"frames", {{{"quality", {{"found", 1}}}}}}}}}}),
      "list_sets reply.sets[0].frames[0].quality.found: expected true or false, got number");
  EXPECT_EQ(error_of<CaptureResult>(json{{"durable", true}}), "capture reply.set: missing");
  EXPECT_EQ(error_of<ReloadResult>(json{{"errors", {3}}}),
            "reload reply.errors[0]: expected a string, got number");
  EXPECT_EQ(error_of<DoctorReply>(json{{"checks", {{{"area", "usb"}}}}}),
            "doctor reply.checks[0].level: missing");
  EXPECT_EQ(error_of<DoctorReply>(json{{"errors", 0}}), "doctor reply.checks: missing");
}

}  // namespace
}  // namespace rigcal::protocol
