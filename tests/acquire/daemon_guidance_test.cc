// The daemon's live guidance (docs/daemon.md, "Live guidance"), in-process over fake cameras that
// show the simulator's frames of a glass board: a guidance event after every committed set, G in
// status, the suggestion published after the figures, deleted sets removed, the sets already in
// the session used after a restart; and the simulated operator (tests/support/simulated_operator.h)
// reaching the rig file's targets in fewer sets with the suggestions than with random poses.

#include <gtest/gtest.h>

#include <cstdio>

#include "rigcal/acquire/control_protocol.h"
#include "rigcal/acquire/protocol_messages.h"
#include "rigcal/acquire/status_text.h"
#include "rigcal/calib/sim/board_pose_sampler.h"
#include "support/protocol_client.h"
#include "support/simulated_operator.h"

namespace rigcal {
namespace {

using nlohmann::json;
using test::ProtocolClient;

// Sets at poses of the sampler, each capture followed by its guidance event: the Gs, in order.
std::vector<json> capture_sets(test::SimulatedRigDaemon& sim, ProtocolClient& control, ProtocolClient& events,
                               const std::vector<Pose>& poses, std::uint64_t seed) {
  std::vector<json> out;
  for (const Pose& pose : poses) {
    sim.show(pose, ++seed);
    const std::uint64_t before = sim.daemon->guidance_updates();
    auto reply = control.request({{"cmd", "capture_global"}}, 60000);
    EXPECT_TRUE(reply && reply->value("ok", false)) << (reply ? reply->dump() : "no reply");
    auto g = test::next_guidance(events, before, false, 60000);
    EXPECT_TRUE(g.has_value()) << "no guidance event after the set";
    if (!g) break;
    out.push_back(*g);
  }
  return out;
}

// The truth camera's image of a board point (board coordinates) at master_from_board.
Eigen::Vector2d truth_pixel(const SimRig& truth, int camera, const Pose& master_from_board,
                            const Eigen::Vector2d& xy) {
  const SimCamera& c = truth.cameras[static_cast<std::size_t>(camera)];
  Eigen::Vector2d px(-1, -1);
  project_print_point(c.intrinsics, c.camera_from_master * master_from_board, truth.thickness_mm,
                      truth.refractive_index, xy, &px);
  return px;
}

TEST(DaemonGuidance, PublishesAfterEverySetAndSuggestsWhereTheTruthRigSeesTheBoard) {
  test::SimulatedRigDaemon sim(test::small_glass_rig(), 3);
  sim.start();
  ProtocolClient control, events;
  ASSERT_TRUE(control.connect(sim.socket()));
  ASSERT_TRUE(events.connect(sim.socket()));
  ASSERT_TRUE(events.request({{"cmd", "watch"}}));
  auto status = control.request({{"cmd", "status"}});
  ASSERT_TRUE(status && status->value("ok", false));
  EXPECT_EQ((*status)["guidance"]["state"], "waiting");
  EXPECT_EQ((*status)["auto_capture"]["enabled"], false);
  EXPECT_EQ((*status)["auto_capture"]["state"], "off");

  SimRng rng(11);
  const std::vector<Pose> poses = sample_global_board_poses(sim.scene.truth(), 5, rng);
  const std::vector<json> gs = capture_sets(sim, control, events, poses, 100);
  ASSERT_EQ(gs.size(), 5u);
  // Two sets: each camera has too few views; from the third on, the figures.
  EXPECT_EQ(gs[0]["state"], "waiting");
  EXPECT_NE(gs[1]["message"].get<std::string>().find("needs 3"), std::string::npos) << gs[1]["message"];
  for (std::size_t k = 2; k < gs.size(); ++k) {
    const json& g = gs[k];
    ASSERT_EQ(g["state"], "solved") << g["message"];
    EXPECT_EQ(g["global_sets"], static_cast<int>(k + 1));
    EXPECT_EQ(g["cameras"].size(), 2u);
    EXPECT_EQ(g["cameras"][0]["master"], true);
    EXPECT_GT(g["cameras"][1]["position_mm"].get<double>(), 0);
    EXPECT_GT(g["cameras"][1]["orientation_deg"].get<double>(), 0);
    EXPECT_GT(g["cameras"][1]["focal_px"].get<double>(), 0);
    EXPECT_TRUE(g["index"].is_null()) << "n is fixed in this rig";
    EXPECT_DOUBLE_EQ(g["targets"]["position_mm"].get<double>(), 0.5);
    EXPECT_TRUE(g["targets"]["index"].is_null());
    EXPECT_EQ(g["history"].size(), k - 1) << "one entry per solved update";
    EXPECT_LT(g["rms_px"].get<double>(), 0.5);
    EXPECT_TRUE(g["suggestion"].is_null()) << "the figures go out before the suggestion";
  }
  // More sets, smaller sigma.
  EXPECT_LT(gs[4]["cameras"][1]["position_mm"].get<double>(),
            gs[2]["cameras"][1]["position_mm"].get<double>());

  // The suggestion follows the figures, for the same update; its outline is where the truth rig
  // would see the suggested pose (the estimate after five sets is good to a few pixels).
  auto with = test::next_guidance(events, gs[4]["update"].get<std::uint64_t>() - 1, true, 60000);
  ASSERT_TRUE(with.has_value());
  EXPECT_EQ((*with)["update"], gs[4]["update"]);
  const json& s = (*with)["suggestion"];
  ASSERT_TRUE(s.is_object());
  EXPECT_EQ(s["kind"], "global");
  EXPECT_TRUE(s["camera"].is_null());
  EXPECT_GT(s["predicted"]["position_mm"].get<double>(), 0);
  EXPECT_LE(s["predicted"]["position_mm"].get<double>(),
            gs[4]["cameras"][1]["position_mm"].get<double>() * 1.0001);
  const Pose suggested = test::pose_from_json(s["pose"]);
  const SimRig& truth = sim.scene.truth();
  const double w = (truth.cols - 1) * truth.square_mm, h = (truth.rows - 1) * truth.square_mm;
  const std::vector<Eigen::Vector2d> grid_corners = {{0, 0}, {w, 0}, {w, h}, {0, h}};
  for (int c = 0; c < 2; ++c) {
    const json& outline = s["outline"][c == 0 ? "cam1" : "cam2"];
    ASSERT_EQ(outline.size(), 4u) << s["outline"];
    // The outline's corners, whatever their order, each near one truth corner.
    for (const json& p : outline) {
      const Eigen::Vector2d px(p[0].get<double>(), p[1].get<double>());
      double nearest = 1e9;
      for (const Eigen::Vector2d& xy : grid_corners)
        nearest = std::min(nearest, (truth_pixel(truth, c, suggested, xy) - px).norm());
      EXPECT_LT(nearest, 3.0) << "cam" << c + 1;
    }
  }
  // Then, nothing new arriving, an intrinsic suggestion for each camera (both estimate their
  // intrinsics), outlined on that camera only.
  std::optional<json> intrinsic;
  while (!intrinsic) {
    auto line = events.read_line(60000);
    ASSERT_TRUE(line.has_value()) << "no intrinsic suggestions";
    const json e = json::parse(*line, nullptr, false);
    if (e.value("event", "") == "guidance" && !e["guidance"]["intrinsic_suggestions"].empty())
      intrinsic = e["guidance"];
  }
  EXPECT_EQ((*intrinsic)["update"], gs[4]["update"]);
  EXPECT_EQ((*intrinsic)["suggestion"], s) << "the global suggestion stays";
  ASSERT_EQ((*intrinsic)["intrinsic_suggestions"].size(), 2u);
  for (int c = 0; c < 2; ++c) {
    const json& is = (*intrinsic)["intrinsic_suggestions"][static_cast<std::size_t>(c)];
    const std::string name = c == 0 ? "cam1" : "cam2";
    EXPECT_EQ(is["kind"], "intrinsic");
    EXPECT_EQ(is["camera"], name);
    EXPECT_EQ(is["outline"].size(), 1u);
    EXPECT_EQ(is["outline"][name].size(), 4u);
    EXPECT_GT(is["predicted"]["focal_px"].get<double>(), 0);
    EXPECT_LT(is["predicted"]["focal_px"].get<double>(),
              gs[4]["cameras"][static_cast<std::size_t>(c)]["focal_px"].get<double>());
  }

  status = control.request({{"cmd", "status"}});
  ASSERT_TRUE(status);
  EXPECT_GE((*status)["guidance"]["update"].get<std::uint64_t>(), gs[4]["update"].get<std::uint64_t>());
  EXPECT_EQ((*status)["guidance"]["global_sets"], 5);

  // A deleted set leaves the estimate.
  const std::uint64_t before = sim.daemon->guidance_updates();
  auto deleted = control.request({{"cmd", "delete_set"}, {"set", 2}});
  ASSERT_TRUE(deleted && deleted->value("ok", false));
  auto after_delete = test::next_guidance(events, before, false, 60000);
  ASSERT_TRUE(after_delete.has_value());
  EXPECT_EQ((*after_delete)["global_sets"], 4);
  EXPECT_GT((*after_delete)["cameras"][1]["position_mm"].get<double>(),
            gs[4]["cameras"][1]["position_mm"].get<double>());

  // Restarted on the same session: the four sets there are detected in the background.
  sim.stop();
  sim.start();
  ProtocolClient again;
  ASSERT_TRUE(again.connect(sim.socket()));
  const std::optional<json> st = again.wait_for_status(
      [](const json& s) { return s.value("ok", false) && s["guidance"]["update"].get<std::uint64_t>() > 0; },
      60000);
  ASSERT_TRUE(st.has_value()) << "no update from the session's sets";
  const std::optional<json> restored = (*st)["guidance"];
  EXPECT_EQ((*restored)["state"], "solved");
  EXPECT_EQ((*restored)["global_sets"], 4);
  EXPECT_NEAR((*restored)["cameras"][1]["position_mm"].get<double>(),
              (*after_delete)["cameras"][1]["position_mm"].get<double>(),
              0.05 * (*after_delete)["cameras"][1]["position_mm"].get<double>());
}

// A rejected estimate (the quality gate's verdict, put in by the review hook on a real solve)
// reaches the clients as such: its reason and sets in the event and in status, nothing met, no
// suggestion searched, no history point; rigcal-ctl status says it in one line; deleting the set
// named, as the GUI offers, brings the next update.
TEST(DaemonGuidance, ARejectedEstimateIsPublishedWithItsSetsAndNothingMet) {
  test::SimulatedRigDaemon sim(test::small_glass_rig(), 3);
  sim.options.review_estimate = [](LiveUncertainty& u) {
    if (u.state != LiveState::kSolved || u.global_sets < 4) return;
    u.state = LiveState::kRejected;
    u.message = "cam2 moved between sets 3 and 4: 0.30 mm, 0.04 deg";
    u.suspect_sets = {4, 3};
    u.suspect_cameras = {"cam2"};
  };
  sim.start();
  ProtocolClient control, events;
  ASSERT_TRUE(control.connect(sim.socket()));
  ASSERT_TRUE(events.connect(sim.socket()));
  ASSERT_TRUE(events.request({{"cmd", "watch"}}));
  SimRng rng(11);
  const std::vector<Pose> poses = sample_global_board_poses(sim.scene.truth(), 4, rng);
  const std::vector<json> gs = capture_sets(sim, control, events, poses, 300);
  ASSERT_EQ(gs.size(), 4u);
  ASSERT_EQ(gs[2]["state"], "solved") << gs[2]["message"];
  ASSERT_EQ(gs[2]["history"].size(), 1u);

  const json& g = gs[3];
  ASSERT_EQ(g["state"], "rejected") << g.dump();
  EXPECT_EQ(g["message"], "cam2 moved between sets 3 and 4: 0.30 mm, 0.04 deg");
  EXPECT_EQ(g["suspect_sets"], json({3, 4})) << "ascending";
  EXPECT_EQ(g["suspect_cameras"], json({"cam2"}));
  EXPECT_EQ(g["global_sets"], 4);
  EXPECT_EQ(g["enough"], false);
  EXPECT_EQ(g["limiting"], "");
  for (const json& c : g["cameras"]) EXPECT_EQ(c["met"], false) << c;
  EXPECT_TRUE(g["suggestion"].is_null());
  EXPECT_EQ(g["history"].size(), 1u) << "a rejected update is no point of the trend";
  // No second publication of this update with suggestions: none is searched.
  for (const json& e : events.events_until_quiet("guidance", 1500)) {
    EXPECT_TRUE(e["guidance"]["suggestion"].is_null()) << e.dump();
    EXPECT_TRUE(e["guidance"]["intrinsic_suggestions"].empty()) << e.dump();
  }
  auto status = control.request({{"cmd", "status"}});
  ASSERT_TRUE(status && status->value("ok", false));
  EXPECT_EQ((*status)["guidance"]["state"], "rejected");
  EXPECT_EQ((*status)["guidance"]["suspect_sets"], json({3, 4}));
  const std::string text = status_to_text(protocol::read_status(*status, "status"));
  EXPECT_NE(
      text.find(
          "  rejected: cam2 moved between sets 3 and 4: 0.30 mm, 0.04 deg; look at sets 3, 4 of cam2\n"),
      std::string::npos)
      << text;
  EXPECT_NE(text.find("\nproblems:\n  guidance rejected: cam2 moved between sets 3 and 4"), std::string::npos)
      << text;

  const std::uint64_t before = sim.daemon->guidance_updates();
  auto deleted = control.request({{"cmd", "delete_set"}, {"set", 4}});
  ASSERT_TRUE(deleted && deleted->value("ok", false)) << (deleted ? deleted->dump() : "no reply");
  auto after = test::next_guidance(events, before, false, 60000);
  ASSERT_TRUE(after);
  EXPECT_EQ((*after)["state"], "solved") << "three sets left, the review passes them";
  EXPECT_EQ((*after)["global_sets"], 3);
  EXPECT_TRUE((*after)["suspect_sets"].empty());
}

// A deliberately mismatched global set, with no hook: cam2's frame of set 5 shows the board at
// another pose than cam1's (what a camera knocked between two sets, or a wrong frame, gives).
// The live quality gate must name it: rejected with set 5 to look at, or solved with set 5 taken
// out as inconsistent; never a solution that trusts it.
TEST(DaemonGuidance, AMismatchedSetIsNamedNeverTrusted) {
  test::SimulatedRigDaemon sim(test::small_glass_rig(), 3);
  sim.start();
  ProtocolClient control, events;
  ASSERT_TRUE(control.connect(sim.socket()));
  ASSERT_TRUE(events.connect(sim.socket()));
  ASSERT_TRUE(events.request({{"cmd", "watch"}}));
  SimRng rng(11);
  const std::vector<Pose> poses = sample_global_board_poses(sim.scene.truth(), 7, rng);
  std::vector<json> gs = capture_sets(sim, control, events, {poses.begin(), poses.begin() + 4}, 400);
  ASSERT_EQ(gs.size(), 4u);
  ASSERT_EQ(gs.back()["state"], "solved") << gs.back()["message"];
  // Set 5: cam1 sees poses[4], cam2 poses[6].
  sim.fakes[0]->show(sim.scene.render(0, poses[4], 4001));
  sim.fakes[1]->show(sim.scene.render(1, poses[6], 4002));
  const std::uint64_t before = sim.daemon->guidance_updates();
  auto reply = control.request({{"cmd", "capture_global"}}, 60000);
  ASSERT_TRUE(reply && reply->value("ok", false)) << (reply ? reply->dump() : "no reply");
  ASSERT_EQ((*reply)["set"]["id"], 5);
  auto g = test::next_guidance(events, before, false, 60000);
  ASSERT_TRUE(g);
  const std::string state = (*g)["state"].get<std::string>();
  ASSERT_TRUE(state == "rejected" || state == "solved") << g->dump();
  bool named = false;
  for (const json& id : (*g)["suspect_sets"]) named = named || id == 5;
  EXPECT_TRUE(named) << "set 5 is the one to look at: " << g->dump();
  if (state == "rejected") {
    EXPECT_EQ((*g)["enough"], false);
    for (const json& c : (*g)["cameras"]) EXPECT_EQ(c["met"], false) << c;
    EXPECT_NE(reply_to_text({{"ok", true}, {"guidance", *g}}).find("look at set"), std::string::npos);
  }
}

TEST(DaemonGuidance, SimulatedOperatorMeetsTheTargetsSoonerWithTheSuggestions) {
  int suggested = 0, random = 0;
  for (std::uint64_t seed : {1, 2}) {
    test::OperatorOptions o;
    o.seed = seed;
    o.max_sets = 30;
    o.global_candidates = 32;
    const test::OperatorResult a = test::run_simulated_operator(test::small_glass_rig(), o);
    o.follow_suggestion = false;
    const test::OperatorResult b = test::run_simulated_operator(test::small_glass_rig(), o);
    ASSERT_TRUE(a.enough) << "seed " << seed << ": " << a.error << " " << a.last_guidance.dump();
    ASSERT_TRUE(b.enough) << "seed " << seed << ": " << b.error << " " << b.last_guidance.dump();
    EXPECT_GT(a.followed, 0);
    EXPECT_EQ(b.followed, 0);
    EXPECT_EQ(a.publish_ms.size(), static_cast<std::size_t>(a.sets));
    std::printf("seed %d: targets met after %d suggested sets (%d followed), %d random sets\n",
                static_cast<int>(seed), a.sets, a.followed, b.sets);
    suggested += a.sets;
    random += b.sets;
  }
  EXPECT_LT(suggested, random);
}

}  // namespace
}  // namespace rigcal
