// The guidance and auto-capture members of docs/protocol.md as the GUI reads them: the example
// shapes parse member for member, nulls mean "not estimated" / "no target", and every malformed
// value is refused with the member named instead of crashing or being half-read.

#include "rigcal/app/guidance.h"

#include <gtest/gtest.h>

namespace {

using nlohmann::json;
using rigcal::app::AutoCaptureKind;
using rigcal::app::GuidanceState;

// The protocol's example G (two cameras of four kept short), members in its order.
json example_guidance() {
  return json::parse(R"json({
    "state":"solved","message":"","update":8,
    "global_sets":12,"intrinsic_sets":30,"rms_px":0.11,"solve_ms":420.5,
    "index":{"value":1.5163,"sigma":2.1e-5,"target":1e-4,"met":true},
    "thickness_mm":null,
    "targets":{"position_mm":0.02,"orientation_deg":0.005,"index":1e-4,"focal_px":null,"principal_px":null},
    "cameras":[{"name":"cam1","master":true,"position_mm":0,"orientation_deg":0,
                "focal_px":0.21,"principal_px":0.30,"met":true},
               {"name":"cam3","master":false,"position_mm":0.031,"orientation_deg":0.004,
                "focal_px":0.25,"principal_px":0.33,"met":false}],
    "has_targets":true,"enough":false,"limiting":"cam3 position 0.031 mm (target 0.020 mm)",
    "history":[{"global_sets":3,"intrinsic_sets":0,"position_mm":0.41,"orientation_deg":0.05,
                "index":3e-4,"focal_px":2.1,"principal_px":3.0},
               {"global_sets":4,"intrinsic_sets":0,"position_mm":0.2,"orientation_deg":0.02,
                "index":null,"focal_px":1.5,"principal_px":2.0}],
    "suggestion":{"kind":"global","camera":null,
                  "predicted":{"position_mm":0.018,"orientation_deg":0.003,"index":8e-5,
                               "focal_px":0.2,"principal_px":0.3,"enough":true},
                  "outline":{"cam1":[[100,200],[900,210],[880,700],[110,690]],
                             "cam3":[[1500.5,300],[2000,320],[1990,800],[1490,780]]}},
    "intrinsic_suggestions":[{"kind":"intrinsic","camera":"cam3",
                              "predicted":{"position_mm":null,"orientation_deg":null,"index":null,
                                           "focal_px":0.15,"principal_px":0.2,"enough":false},
                              "outline":{"cam3":[[10,20],[300,20],[300,250],[10,250]]}}]})json");
}

TEST(Guidance, ParsesTheProtocolsExample) {
  const rigcal::app::Guidance g = rigcal::app::parse_guidance(example_guidance());
  EXPECT_EQ(g.state, GuidanceState::kSolved);
  EXPECT_EQ(g.update, 8);
  EXPECT_TRUE(rigcal::app::has_figures(g));
  EXPECT_EQ(g.global_sets, 12);
  EXPECT_EQ(g.intrinsic_sets, 30);
  EXPECT_DOUBLE_EQ(g.rms_px, 0.11);
  EXPECT_DOUBLE_EQ(g.solve_ms, 420.5);
  ASSERT_TRUE(g.index);
  EXPECT_DOUBLE_EQ(g.index->value, 1.5163);
  EXPECT_DOUBLE_EQ(g.index->sigma, 2.1e-5);
  ASSERT_TRUE(g.index->target);
  EXPECT_DOUBLE_EQ(*g.index->target, 1e-4);
  EXPECT_TRUE(g.index->met);
  EXPECT_FALSE(g.thickness_mm) << "null: d is not estimated";
  ASSERT_TRUE(g.targets.position_mm);
  EXPECT_DOUBLE_EQ(*g.targets.position_mm, 0.02);
  EXPECT_DOUBLE_EQ(*g.targets.orientation_deg, 0.005);
  EXPECT_DOUBLE_EQ(*g.targets.index, 1e-4);
  EXPECT_FALSE(g.targets.focal_px) << "null: no target";
  EXPECT_FALSE(g.targets.principal_px);
  ASSERT_EQ(g.cameras.size(), 2u);
  EXPECT_EQ(g.cameras[0].name, "cam1");
  EXPECT_TRUE(g.cameras[0].master);
  EXPECT_DOUBLE_EQ(g.cameras[0].focal_px, 0.21);
  EXPECT_EQ(g.cameras[1].name, "cam3");
  EXPECT_FALSE(g.cameras[1].master);
  EXPECT_DOUBLE_EQ(g.cameras[1].position_mm, 0.031);
  EXPECT_DOUBLE_EQ(g.cameras[1].orientation_deg, 0.004);
  EXPECT_DOUBLE_EQ(g.cameras[1].principal_px, 0.33);
  EXPECT_FALSE(g.cameras[1].met);
  EXPECT_TRUE(g.has_targets);
  EXPECT_FALSE(g.enough);
  EXPECT_EQ(g.limiting, "cam3 position 0.031 mm (target 0.020 mm)");
  ASSERT_EQ(g.history.size(), 2u);
  EXPECT_EQ(g.history[0].global_sets, 3);
  EXPECT_DOUBLE_EQ(*g.history[0].sigma.position_mm, 0.41);
  EXPECT_DOUBLE_EQ(*g.history[0].sigma.index, 3e-4);
  EXPECT_DOUBLE_EQ(*g.history[1].sigma.principal_px, 2.0);
  EXPECT_FALSE(g.history[1].sigma.index);

  ASSERT_TRUE(g.suggestion);
  EXPECT_FALSE(g.suggestion->intrinsic);
  EXPECT_TRUE(g.suggestion->camera.empty());
  EXPECT_DOUBLE_EQ(*g.suggestion->predicted.position_mm, 0.018);
  EXPECT_TRUE(g.suggestion->predicted_enough);
  ASSERT_EQ(g.suggestion->outline.size(), 2u);
  ASSERT_EQ(g.suggestion->outline.at("cam3").size(), 4u);
  EXPECT_EQ(g.suggestion->outline.at("cam3")[0], cv::Point2d(1500.5, 300));
  EXPECT_EQ(g.suggestion->outline.at("cam1")[2], cv::Point2d(880, 700));
  EXPECT_FALSE(g.suggestion->outline.count("cam2")) << "cam2 would not see the board";
  ASSERT_EQ(g.intrinsic_suggestions.size(), 1u);
  EXPECT_TRUE(g.intrinsic_suggestions[0].intrinsic);
  EXPECT_EQ(g.intrinsic_suggestions[0].camera, "cam3");
  EXPECT_FALSE(g.intrinsic_suggestions[0].predicted.position_mm);
  EXPECT_DOUBLE_EQ(*g.intrinsic_suggestions[0].predicted.focal_px, 0.15);
}

TEST(Guidance, WaitingAndFailedStatesCarryTheirMessageAndNoSuggestion) {
  const json waiting = {{"state", "waiting"},
                        {"message", "cam3 has 2 usable views; it needs 3"},
                        {"global_sets", 2},
                        {"intrinsic_sets", 0},
                        {"rms_px", 0},
                        {"solve_ms", 0},
                        {"index", nullptr},
                        {"thickness_mm", nullptr},
                        {"targets",
                         {{"position_mm", nullptr},
                          {"orientation_deg", nullptr},
                          {"index", nullptr},
                          {"focal_px", nullptr},
                          {"principal_px", nullptr}}},
                        {"cameras", json::array()},
                        {"has_targets", false},
                        {"enough", false},
                        {"limiting", ""},
                        {"history", json::array()},
                        {"suggestion", nullptr},
                        {"intrinsic_suggestions", json::array()}};
  const rigcal::app::Guidance w = rigcal::app::parse_guidance(waiting);
  EXPECT_EQ(w.state, GuidanceState::kWaiting);
  EXPECT_EQ(w.message, "cam3 has 2 usable views; it needs 3");
  EXPECT_FALSE(w.suggestion);
  EXPECT_FALSE(w.index);
  EXPECT_FALSE(w.targets.position_mm);
  EXPECT_EQ(w.update, 0) << "missing: before the first update";
  EXPECT_FALSE(rigcal::app::has_figures(w)) << "no solved update: the zeros are no figures";
  EXPECT_EQ(rigcal::app::shown_suggestion(w, false, ""), nullptr);

  json failed = example_guidance();
  failed["state"] = "failed";
  failed["message"] = "the solve did not converge";
  failed.erase("suggestion");  // missing is the same as null
  failed.erase("intrinsic_suggestions");
  const rigcal::app::Guidance f = rigcal::app::parse_guidance(failed);
  EXPECT_EQ(f.state, GuidanceState::kFailed);
  EXPECT_EQ(f.message, "the solve did not converge");
  EXPECT_FALSE(f.suggestion);
  EXPECT_TRUE(f.intrinsic_suggestions.empty());
  EXPECT_EQ(f.cameras.size(), 2u) << "the figures of the last solution stay";

  json solving = example_guidance();
  solving["state"] = "solving";
  EXPECT_EQ(rigcal::app::parse_guidance(solving).state, GuidanceState::kSolving);
}

TEST(Guidance, TheTilesShowTheSuggestionOfTheCaptureMode) {
  const rigcal::app::Guidance g = rigcal::app::parse_guidance(example_guidance());
  const auto* global = rigcal::app::shown_suggestion(g, false, "cam3");
  ASSERT_NE(global, nullptr);
  EXPECT_FALSE(global->intrinsic);
  const auto* cam3 = rigcal::app::shown_suggestion(g, true, "cam3");
  ASSERT_NE(cam3, nullptr);
  EXPECT_TRUE(cam3->intrinsic);
  EXPECT_EQ(cam3->outline.size(), 1u);
  EXPECT_EQ(rigcal::app::shown_suggestion(g, true, "cam2"), nullptr) << "no intrinsic suggestion for cam2";
}

// Status replies and events cross: what the GUI shows is the newest update, with the suggestions
// of that update kept when a copy without them (its first publication) arrives late.
TEST(Guidance, KeepsTheNewestUpdateAndItsSuggestions) {
  const rigcal::app::Guidance shown =
      rigcal::app::parse_guidance(example_guidance());  // update 8, suggestions
  json figures_only = example_guidance();
  figures_only["suggestion"] = nullptr;
  figures_only["intrinsic_suggestions"] = json::array();
  figures_only["rms_px"] = 0.12;

  const auto same = rigcal::app::newer_guidance(shown, rigcal::app::parse_guidance(figures_only));
  EXPECT_DOUBLE_EQ(same.rms_px, 0.12) << "the incoming figures";
  ASSERT_TRUE(same.suggestion) << "update 8's suggestion stays";
  EXPECT_EQ(same.suggestion->outline.size(), 2u);
  EXPECT_EQ(same.intrinsic_suggestions.size(), 1u);

  figures_only["update"] = 9;
  const auto next = rigcal::app::newer_guidance(shown, rigcal::app::parse_guidance(figures_only));
  EXPECT_EQ(next.update, 9);
  EXPECT_FALSE(next.suggestion) << "update 9 has no suggestion yet: update 8's is stale";
  EXPECT_TRUE(next.intrinsic_suggestions.empty());

  figures_only["update"] = 7;
  const auto old = rigcal::app::newer_guidance(shown, rigcal::app::parse_guidance(figures_only));
  EXPECT_EQ(old.update, 8) << "a late update 7 is dropped";
  EXPECT_DOUBLE_EQ(old.rms_px, 0.11);
  EXPECT_TRUE(old.suggestion);
}

// A bad value anywhere is an std::invalid_argument whose message names the member.
void expect_refused(const json& g, const std::string& member) {
  try {
    rigcal::app::parse_guidance(g);
    ADD_FAILURE() << "accepted: " << g.dump();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(member), std::string::npos) << e.what();
  }
}

TEST(Guidance, RefusesBadValuesNamingTheMember) {
  expect_refused(json::array(), "guidance");
  expect_refused(json("solved"), "guidance");
  expect_refused(json::object(), "guidance.state");
  json g = example_guidance();
  g["state"] = "thinking";
  expect_refused(g, "guidance.state");
  g = example_guidance();
  g["cameras"][1]["focal_px"] = "0.2";
  expect_refused(g, "guidance.cameras[1].focal_px");
  g = example_guidance();
  g["cameras"][0]["position_mm"] = -0.1;
  expect_refused(g, "guidance.cameras[0].position_mm");
  g = example_guidance();
  g["cameras"][0]["position_mm"] = nullptr;
  expect_refused(g, "guidance.cameras[0].position_mm");
  g = example_guidance();
  g["cameras"][1].erase("name");
  expect_refused(g, "guidance.cameras[1].name");
  g = example_guidance();
  g["cameras"][1].erase("focal_px");
  expect_refused(g, "guidance.cameras[1].focal_px");
  g = example_guidance();
  g["cameras"] = {{"name", "cam1"}};
  expect_refused(g, "guidance.cameras");
  g = example_guidance();
  g["index"] = 1.5;
  expect_refused(g, "guidance.index");
  g = example_guidance();
  g["index"].erase("sigma");
  expect_refused(g, "guidance.index.sigma");
  g = example_guidance();
  g["targets"]["orientation_deg"] = true;
  expect_refused(g, "guidance.targets.orientation_deg");
  g = example_guidance();
  g["update"] = "8";
  expect_refused(g, "guidance.update");
  g = example_guidance();
  g["global_sets"] = 2.5;
  expect_refused(g, "guidance.global_sets");
  g = example_guidance();
  g["global_sets"] = -1;
  expect_refused(g, "guidance.global_sets");
  g = example_guidance();
  g["enough"] = "yes";
  expect_refused(g, "guidance.enough");
  g = example_guidance();
  g["history"][1]["position_mm"] = "big";
  expect_refused(g, "guidance.history[1].position_mm");
  g = example_guidance();
  g["history"] = {{"global_sets", 1}};
  expect_refused(g, "guidance.history");
  g = example_guidance();
  g["suggestion"]["outline"]["cam1"].erase(3);
  expect_refused(g, "guidance.suggestion.outline.cam1");
  g = example_guidance();
  g["suggestion"]["outline"]["cam3"][2] = {1.0, "x"};
  expect_refused(g, "guidance.suggestion.outline.cam3[2]");
  g = example_guidance();
  g["suggestion"]["outline"] = json::array();
  expect_refused(g, "guidance.suggestion.outline");
  g = example_guidance();
  g["suggestion"]["kind"] = "stereo";
  expect_refused(g, "guidance.suggestion.kind");
  g = example_guidance();
  g["intrinsic_suggestions"][0]["camera"] = nullptr;
  expect_refused(g, "guidance.intrinsic_suggestions[0].camera");
  g = example_guidance();
  g["intrinsic_suggestions"][0]["predicted"]["focal_px"] = -1;
  expect_refused(g, "guidance.intrinsic_suggestions[0].predicted.focal_px");
}

TEST(AutoCapture, ParsesTheProtocolsStatusAndEvent) {
  const auto a =
      rigcal::app::parse_auto_capture(json::parse(R"({"enabled":false,"kind":"global","camera":null,
      "still_s":1.0,"still_px":1.0,"min_distance_mm":20,"min_distance_deg":5,
      "state":"off","message":"cam3 does not see the whole board"})"));
  EXPECT_FALSE(a.enabled);
  EXPECT_EQ(a.kind, AutoCaptureKind::kGlobal);
  EXPECT_TRUE(a.camera.empty());
  EXPECT_DOUBLE_EQ(a.still_s, 1.0);
  EXPECT_DOUBLE_EQ(a.still_px, 1.0);
  EXPECT_DOUBLE_EQ(a.min_distance_mm, 20);
  EXPECT_DOUBLE_EQ(a.min_distance_deg, 5);
  EXPECT_EQ(a.state, "off");
  EXPECT_EQ(a.message, "cam3 does not see the whole board");

  const auto i = rigcal::app::parse_auto_capture(
      json{{"enabled", true}, {"kind", "intrinsic"}, {"camera", "cam2"}, {"state", "still"}});
  EXPECT_TRUE(i.enabled);
  EXPECT_EQ(i.kind, AutoCaptureKind::kIntrinsic);
  EXPECT_EQ(i.camera, "cam2");
  EXPECT_EQ(i.state, "still");

  const auto e = rigcal::app::parse_auto_capture_event(json::parse(
      R"json({"event":"auto_capture","set":17,"kind":"global","camera":null,"message":"auto-captured global set 17 (board still for 1.0 s)"})json"));
  EXPECT_EQ(e.set, 17);
  EXPECT_EQ(e.kind, AutoCaptureKind::kGlobal);
  EXPECT_EQ(e.message, "auto-captured global set 17 (board still for 1.0 s)");
  const auto bare = rigcal::app::parse_auto_capture_event(
      json{{"event", "auto_capture"}, {"set", 4}, {"kind", "intrinsic"}, {"camera", "cam2"}});
  EXPECT_EQ(bare.message, "auto-captured intrinsic set 4 of cam2")
      << "announced even without the daemon's text";
}

TEST(AutoCapture, RefusesBadValuesNamingTheMember) {
  const auto refused = [](const json& j, const std::string& member, bool event) {
    try {
      if (event) {
        rigcal::app::parse_auto_capture_event(j);
      } else {
        rigcal::app::parse_auto_capture(j);
      }
      ADD_FAILURE() << "accepted: " << j.dump();
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(member), std::string::npos) << e.what();
    }
  };
  refused(json::array(), "auto_capture", false);
  refused(json{{"enabled", "on"}}, "auto_capture.enabled", false);
  refused(json{{"kind", "both"}}, "auto_capture.kind", false);
  refused(json{{"still_s", -1}}, "auto_capture.still_s", false);
  refused(json{{"state", 3}}, "auto_capture.state", false);
  refused(json{{"event", "auto_capture"}}, "auto_capture event.set", true);
  refused(json{{"event", "auto_capture"}, {"set", "17"}}, "auto_capture event.set", true);
  refused(json{{"event", "auto_capture"}, {"set", 17}, {"message", 5}}, "auto_capture event.message", true);
}

}  // namespace

namespace {

// A rejected G (docs/protocol.md): the GUI reads the reason and the sets to look at, shows no
// figure of the rejected solution (even with solved updates in the history) and marks the sets.
TEST(Guidance, ARejectedEstimateIsReadWithItsSuspectsAndNoFigures) {
  json rejected = example_guidance();
  rejected["state"] = "rejected";
  rejected["message"] = "overall RMS 71.2 px exceeds quality.max_rms_px 1";
  rejected["suspect_sets"] = {5, 11};
  rejected["suspect_cameras"] = {"cam3"};
  rejected["suggestion"] = nullptr;
  rejected["intrinsic_suggestions"] = json::array();
  const rigcal::app::Guidance g = rigcal::app::parse_guidance(rejected);
  EXPECT_EQ(g.state, GuidanceState::kRejected);
  EXPECT_STREQ(rigcal::app::to_string(g.state), "rejected");
  EXPECT_EQ(g.message, "overall RMS 71.2 px exceeds quality.max_rms_px 1");
  EXPECT_EQ(g.suspect_sets, (std::vector<int>{5, 11}));
  EXPECT_EQ(g.suspect_cameras, std::vector<std::string>{"cam3"});
  EXPECT_EQ(g.rejection,
            "rejected: overall RMS 71.2 px exceeds quality.max_rms_px 1; look at sets 5, 11 of cam3");
  EXPECT_FALSE(g.history.empty());
  EXPECT_FALSE(rigcal::app::has_figures(g)) << "a rejected solution's sigma are no figures";
  EXPECT_TRUE(rigcal::app::is_suspect(g, 5));
  EXPECT_TRUE(rigcal::app::is_suspect(g, 11));
  EXPECT_FALSE(rigcal::app::is_suspect(g, 6));

  const rigcal::app::Guidance solved = rigcal::app::parse_guidance(example_guidance());
  EXPECT_TRUE(solved.suspect_sets.empty()) << "an older daemon's G has none";
  EXPECT_EQ(solved.rejection, "");
  EXPECT_FALSE(rigcal::app::is_suspect(solved, 5));

  rejected["suspect_sets"] = {"5"};
  EXPECT_THROW(rigcal::app::parse_guidance(rejected), std::invalid_argument);
}

}  // namespace
