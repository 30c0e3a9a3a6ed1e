// The live estimate (live_estimate.h) on simulated sets of the paper rig (config/paper-rig.yaml):
// it waits, naming the camera, until every camera has its views; then it solves, warm-started,
// and its 1 sigma is the solve's own and shrinks as sets come in; its estimate is close to the
// simulation's truth; deleted sets leave the solve; board poses are found by PnP.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "rigcal/calib/formats/rig_config.h"
#include "rigcal/calib/guidance/live_estimate.h"
#include "rigcal/calib/guidance/predicted_covariance.h"
#include "rigcal/calib/solve/rig_solve_setup.h"
#include "support/live_set_simulation.h"

namespace rigcal {
namespace {

constexpr double kNoisePx = 0.2;

RigConfig paper_rig() { return load_rig_config(std::string(RIGCAL_SOURCE_DIR) + "/config/paper-rig.yaml"); }

TEST(LiveEstimate, WaitsNamingTheCameraThenSolvesAndNarrows) {
  const RigConfig rig = paper_rig();
  const SimRig truth = generate_sim_rig(rig, 7);
  SimRng rng(11);
  const std::vector<Pose> poses = sample_global_board_poses(truth, 12, rng);
  LiveEstimator live(rig);
  EXPECT_EQ(live.last().state, LiveState::kWaiting);
  ASSERT_EQ(live.last().cameras.size(), 4u);
  EXPECT_EQ(live.last().cameras[2].name, "cam3");
  EXPECT_EQ(live.update().state, LiveState::kWaiting);
  int id = 1;
  for (int k = 0; k < 2; ++k) live.add(test::simulated_global_set(truth, id++, poses[k], kNoisePx, rng));
  LiveUncertainty u = live.update();
  EXPECT_EQ(u.state, LiveState::kWaiting);
  EXPECT_NE(u.message.find("cam1 has 2 usable views"), std::string::npos) << u.message;
  EXPECT_FALSE(live.suggest_global(8, 1).valid);
  EXPECT_FALSE(live.locate_board(live.problem().observations).has_value());

  std::vector<double> position;
  for (int k = 2; k < 12; ++k) {
    live.add(test::simulated_global_set(truth, id++, poses[k], kNoisePx, rng));
    u = live.update();
    if (k < 3) continue;
    ASSERT_EQ(u.state, LiveState::kSolved) << u.message;
    position.push_back(u.cameras[2].position_mm);
  }
  EXPECT_EQ(u.global_sets, 12);
  EXPECT_LT(u.rms_px, 2 * kNoisePx);
  EXPECT_TRUE(u.index_estimated);
  EXPECT_GT(u.index_sigma, 0);
  EXPECT_TRUE(u.cameras[0].master);
  EXPECT_EQ(u.cameras[0].position_mm, 0);
  EXPECT_GT(u.cameras[0].focal_px, 0);  // the joint problem estimates the master's intrinsics too
  EXPECT_LT(position.back(), 0.6 * position.front());
  // The figures are the solve's own 1 sigma.
  const RigSolution& s = *live.solution();
  EXPECT_DOUBLE_EQ(u.cameras[2].position_mm, s.camera_sigma[2].t_mm.maxCoeff());
  EXPECT_DOUBLE_EQ(u.index_sigma, s.index.sigma);
  // Against the truth: within a few sigma.
  for (std::size_t k = 1; k < truth.cameras.size(); ++k) {
    const Eigen::Vector3d err = s.state.camera_from_master[k].t - truth.cameras[k].camera_from_master.t;
    EXPECT_LT(err.cwiseAbs().maxCoeff(), 5 * u.cameras[k].position_mm + 1e-3) << truth.cameras[k].name;
  }
  EXPECT_LT(std::abs(s.state.index - truth.refractive_index), 5 * u.index_sigma + 1e-6);

  // The warm start: the same minimum as a solve from the initialisation, in fewer iterations.
  {
    RigProblem cold = live.problem();
    const std::vector<CameraIntrinsicsStart> starts =
        initialize_intrinsics(cold, rig_intrinsics_init_options(rig));
    for (std::size_t k = 0; k < cold.cameras.size(); ++k) cold.cameras[k].intrinsics = starts[k].intrinsics;
    const RigSolution fresh = calibrate_rig(cold, rig_solve_options(rig, true));
    EXPECT_LT(s.iterations, fresh.iterations);
    for (std::size_t k = 1; k < truth.cameras.size(); ++k) {
      const double dt = (s.state.camera_from_master[k].t - fresh.state.camera_from_master[k].t).norm();
      EXPECT_LT(dt, 0.05 * u.cameras[k].position_mm) << truth.cameras[k].name;
    }
    EXPECT_LT(std::abs(s.state.index - fresh.state.index), 0.05 * u.index_sigma);
  }

  // A board pose found from the corners agrees with the solved one.
  const std::vector<std::pair<int, Pose>> sets = live.global_set_poses();
  ASSERT_EQ(sets.size(), 12u);
  std::vector<RigObservation> views;
  for (const RigObservation& o : live.problem().observations) {
    if (o.set == sets[5].first) views.push_back(o);
  }
  const std::optional<Pose> located = live.locate_board(views);
  ASSERT_TRUE(located.has_value());
  EXPECT_LT((located->t - sets[5].second.t).norm(), 2.0);
  EXPECT_LT(rotation_distance_deg(located->R, sets[5].second.R), 0.5);

  live.remove(sets[0].first);
  u = live.update();
  ASSERT_EQ(u.state, LiveState::kSolved) << u.message;
  EXPECT_EQ(u.global_sets, 11);
}

TEST(LiveEstimate, TargetsSayWhatLimits) {
  RigConfig rig = paper_rig();
  rig.quality.target_sigma_mm = 1e-6;  // unreachable
  const SimRig truth = generate_sim_rig(rig, 3);
  SimRng rng(5);
  LiveEstimator live(rig);
  std::vector<LiveSet> sets;
  int id = 1;
  for (const Pose& p : sample_global_board_poses(truth, 6, rng)) {
    sets.push_back(test::simulated_global_set(truth, id++, p, kNoisePx, rng));
    live.add(sets.back());
  }
  LiveUncertainty u = live.update();
  ASSERT_EQ(u.state, LiveState::kSolved) << u.message;
  EXPECT_TRUE(u.has_targets);
  EXPECT_FALSE(u.enough);
  EXPECT_NE(u.limiting.find("position"), std::string::npos) << u.limiting;
  EXPECT_NE(u.limiting.find("target 1e-06 mm"), std::string::npos) << u.limiting;
  EXPECT_TRUE(u.cameras[0].met);  // the master has no pose to meet a target with
  EXPECT_FALSE(u.cameras[1].met);

  rig.quality.target_sigma_mm = 1e3;  // met at once
  LiveEstimator easy(rig);
  for (const LiveSet& set : sets) easy.add(set);
  u = easy.update();
  ASSERT_EQ(u.state, LiveState::kSolved) << u.message;
  EXPECT_TRUE(u.enough);
  EXPECT_TRUE(u.limiting.empty()) << u.limiting;
}

}  // namespace
}  // namespace rigcal

namespace rigcal {
namespace {

// A solved paper rig (6 global, 2 intrinsic sets per camera) and its truth.
struct Solved {
  RigConfig rig;
  SimRig truth;
  LiveEstimator live;
};

Solved solved_paper_rig(std::uint64_t seed, bool targets = true) {
  RigConfig rig = paper_rig();
  if (targets) rig.quality.target_sigma_mm = 0.05;
  Solved s{rig, generate_sim_rig(rig, seed), LiveEstimator(rig)};
  SimRng rng(seed + 1);
  int id = 1;
  for (const Pose& p : sample_global_board_poses(s.truth, 6, rng)) {
    s.live.add(test::simulated_global_set(s.truth, id++, p, kNoisePx, rng));
  }
  for (std::size_t k = 0; k < s.truth.cameras.size(); ++k) {
    for (const Pose& p : sample_intrinsic_board_poses(s.truth, static_cast<int>(k), 2, rng)) {
      s.live.add(test::simulated_intrinsic_set(s.truth, id++, static_cast<int>(k),
                                               s.truth.cameras[k].camera_from_master * p, kNoisePx, rng));
    }
  }
  return s;
}

// The suggestion's outline is where the truth's cameras would see the board's outer corners, in
// order (the estimate from 6 sets is off the truth by 0.2 mm and 0.03 deg per camera, a few px at
// 2592 px), and its predicted figures improve on the current ones.
TEST(LiveEstimate, SuggestionOutlineIsWhereTheCamerasWouldSeeTheBoard) {
  Solved s = solved_paper_rig(9);
  ASSERT_EQ(s.live.update().state, LiveState::kSolved);
  const PoseSuggestion g = s.live.suggest_global(8, 3);
  ASSERT_TRUE(g.valid) << g.predicted.message;
  EXPECT_FALSE(g.intrinsic);
  ASSERT_EQ(g.outline.size(), s.truth.cameras.size());
  const int cols = s.truth.cols, rows = s.truth.rows;
  const int corner_ids[4] = {0, cols - 1, cols * rows - 1, (rows - 1) * cols};
  SimRng rng(1);
  const LiveSet shown = test::simulated_global_set(s.truth, 1000, g.board_pose, 0.0, rng);
  ASSERT_EQ(shown.views.size(), s.truth.cameras.size());  // every camera sees the suggested pose
  for (const RigObservation& v : shown.views) {
    const std::vector<Eigen::Vector2d>& outline = g.outline[static_cast<std::size_t>(v.camera)];
    ASSERT_EQ(outline.size(), 4u) << s.truth.cameras[static_cast<std::size_t>(v.camera)].name;
    for (int c = 0; c < 4; ++c) {
      const auto at = std::find(v.ids.begin(), v.ids.end(), corner_ids[c]);
      ASSERT_NE(at, v.ids.end());
      EXPECT_LT(
          (v.pixels[static_cast<std::size_t>(at - v.ids.begin())] - outline[static_cast<std::size_t>(c)])
              .norm(),
          6.0)
          << s.truth.cameras[static_cast<std::size_t>(v.camera)].name << " corner " << c;
    }
  }
  // Its prediction is no worse than the current figures, and at least one of them shrinks.
  const LiveUncertainty& now = s.live.last();
  EXPECT_EQ(g.predicted.global_sets, now.global_sets + 1);
  for (std::size_t k = 1; k < now.cameras.size(); ++k) {
    EXPECT_LE(g.predicted.cameras[k].position_mm, now.cameras[k].position_mm);
  }
  EXPECT_LT(g.predicted.index_sigma, now.index_sigma);

  const PoseSuggestion in = s.live.suggest_intrinsic(2, 8, 3);
  ASSERT_TRUE(in.valid) << in.predicted.message;
  EXPECT_TRUE(in.intrinsic);
  EXPECT_EQ(in.camera, 2);
  EXPECT_EQ(in.outline[2].size(), 4u);
  EXPECT_TRUE(in.outline[0].empty());
  EXPECT_LT(in.predicted.cameras[2].focal_px, now.cameras[2].focal_px);
  EXPECT_FALSE(s.live.suggest_intrinsic(7, 8, 3).valid);
}

// Without targets a suggestion's score is the normalised trace of its predicted covariance, and
// the best of 12 candidates beats a random pose from the simulator's sampler.
TEST(LiveEstimate, WithoutTargetsTheScoreIsTheNormalisedTrace) {
  int beaten = 0;
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    Solved s = solved_paper_rig(seed, /*targets=*/false);
    ASSERT_EQ(s.live.update().state, LiveState::kSolved);
    const PoseSuggestion best = s.live.suggest_global(12, seed);
    ASSERT_TRUE(best.valid) << best.predicted.message;
    const RigCovariance& now = s.live.solution()->covariance;
    EXPECT_NEAR(best.score, normalised_trace(now, s.live.predicted_global_covariance(best.board_pose)),
                1e-9 * best.score);
    EXPECT_LT(best.score, normalised_trace(now, now));
    SimRng rng(seed + 50);
    const Pose random = sample_global_board_poses(s.truth, 1, rng).front();
    if (best.score < normalised_trace(now, s.live.predicted_global_covariance(random))) ++beaten;
  }
  EXPECT_GE(beaten, 2);
}

// The suggested intrinsic pose narrows that camera's intrinsics more, once captured and solved,
// than random intrinsic poses from the simulator's sampler do.
TEST(LiveEstimate, SuggestedIntrinsicPoseNarrowsTheIntrinsicsMost) {
  Solved s = solved_paper_rig(6);
  ASSERT_EQ(s.live.update().state, LiveState::kSolved);
  constexpr int kCamera = 3;  // a back camera
  const RigCovariance now = s.live.solution()->covariance;
  std::vector<int> rows;
  for (int i = 0; i < kNumIntrinsics; ++i) rows.push_back(now.intrinsics_offset[kCamera] + i);
  auto after = [&](const Pose& camera_from_board, std::uint64_t seed) {
    LiveEstimator live = s.live;
    SimRng rng(seed);
    live.add(test::simulated_intrinsic_set(s.truth, 900, kCamera, camera_from_board, kNoisePx, rng));
    EXPECT_EQ(live.update().state, LiveState::kSolved);
    return normalised_trace(now, live.solution()->covariance, rows);
  };
  const PoseSuggestion best = s.live.suggest_intrinsic(kCamera, 16, 2);
  ASSERT_TRUE(best.valid) << best.predicted.message;
  const double suggested = after(best.board_pose, 1);
  SimRng rng(8);
  const std::vector<Pose> random = sample_intrinsic_board_poses(s.truth, kCamera, 4, rng);
  for (std::size_t k = 0; k < random.size(); ++k) {
    const double r = after(s.truth.cameras[kCamera].camera_from_master * random[k], 10 + k);
    std::printf("intrinsics of cam4, normalised trace after the set: suggested %.3f, random %.3f\n",
                suggested, r);
    EXPECT_LT(suggested, r);
  }
}

// Bad corners never throw: the update fails, naming the camera.
TEST(LiveEstimate, BadCornersFailNamingTheCamera) {
  Solved s = solved_paper_rig(5);
  ASSERT_EQ(s.live.update().state, LiveState::kSolved);
  LiveSet bad;
  bad.set = 500;
  RigObservation v;
  v.camera = 3;
  for (int id = 0; id < 10; ++id) {
    v.ids.push_back(id);
    v.pixels.emplace_back(100 + id, std::nan(""));
  }
  bad.views.push_back(v);
  s.live.add(bad);
  const LiveUncertainty u = s.live.update();
  EXPECT_EQ(u.state, LiveState::kFailed);
  EXPECT_NE(u.message.find("cam4"), std::string::npos) << u.message;
  ASSERT_EQ(u.cameras.size(), 4u);
  EXPECT_FALSE(u.enough);
  // The last solution still serves suggestions; removing the bad set recovers.
  EXPECT_TRUE(s.live.suggest_global(4, 1).valid);
  s.live.remove(500);
  EXPECT_EQ(s.live.update().state, LiveState::kSolved);
}

// One camera's frame of another moment in a global set (a late trigger): the live solve takes that
// view out, names its set at the rig, and its figures stand without it.
TEST(LiveEstimate, AMismatchedGlobalSetIsNamedAtTheRig) {
  Solved s = solved_paper_rig(8);
  ASSERT_EQ(s.live.update().state, LiveState::kSolved);
  SimRng rng(81);
  const std::vector<Pose> poses = sample_global_board_poses(s.truth, 2, rng);
  LiveSet mixed = test::simulated_global_set(s.truth, 600, poses[0], kNoisePx, rng);
  const LiveSet other = test::simulated_global_set(s.truth, 601, poses[1], kNoisePx, rng);
  for (RigObservation& v : mixed.views) {
    if (v.camera != 2) continue;
    for (const RigObservation& w : other.views) {
      if (w.camera == 2) v = RigObservation{600, 2, w.ids, w.pixels};
    }
  }
  s.live.add(mixed);
  const LiveUncertainty u = s.live.update();
  ASSERT_EQ(u.state, LiveState::kSolved) << u.message;
  EXPECT_EQ(u.suspect_sets, std::vector<int>{600});
  EXPECT_EQ(u.suspect_cameras, std::vector<std::string>{"cam3"});
  EXPECT_NE(u.message.find("set 600 cam3"), std::string::npos) << u.message;
  EXPECT_LT(u.rms_px, 2 * kNoisePx);
}

// Sets whose cameras saw different board poses (a desynchronised trigger, or a replay served out of
// order) have no consistent solution: the live estimate says rejected, names sets, and shows no
// figure as met.
TEST(LiveEstimate, ADivergedSolveIsRejectedNamingSetsAndShowsNoFigure) {
  RigConfig rig = paper_rig();
  rig.quality.target_sigma_mm = 10;  // a target every figure of a solution would meet
  const SimRig truth = generate_sim_rig(rig, 9);
  SimRng rng(91);
  const std::vector<Pose> poses = sample_global_board_poses(truth, 16, rng);
  LiveEstimator live(rig);
  for (int k = 0; k < 8; ++k) {
    LiveSet set = test::simulated_global_set(truth, k + 1, poses[static_cast<std::size_t>(k)], kNoisePx, rng);
    const LiveSet other =
        test::simulated_global_set(truth, k + 1, poses[static_cast<std::size_t>(15 - k)], kNoisePx, rng);
    for (RigObservation& v : set.views) {
      if (v.camera % 2 == 0) continue;
      for (const RigObservation& w : other.views) {
        if (w.camera == v.camera) v = w;
      }
    }
    live.add(set);
  }
  const LiveUncertainty u = live.update();
  ASSERT_EQ(u.state, LiveState::kRejected) << to_string(u.state) << ": " << u.message;
  EXPECT_FALSE(u.message.empty());
  EXPECT_FALSE(u.suspect_sets.empty());
  EXPECT_FALSE(u.enough);
  for (const LiveCameraSigma& c : u.cameras) {
    EXPECT_FALSE(c.met) << c.name;
    EXPECT_EQ(c.position_mm, 0) << c.name;
  }
  EXPECT_FALSE(live.suggest_global(4, 1).valid);
}

}  // namespace
}  // namespace rigcal
