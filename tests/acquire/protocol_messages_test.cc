// The control protocol's messages as structs (protocol_messages.h): a message built from its
// struct is the line docs/protocol.md shows (members sorted, doubles written as doubles), every
// struct reads back what it wrote, and a member of the wrong shape is refused with its place.

#include "rigcal/acquire/protocol_messages.h"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "rigcal/acquire/control_protocol.h"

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
  s.guidance = json{{"state", "solved"}, {"update", 3}};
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
  const GuidanceEvent g{json{{"state", "waiting"}}};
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

}  // namespace
}  // namespace rigcal::protocol
