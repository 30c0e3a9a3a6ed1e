// The live estimate (live_estimate.h) on simulated sets of the paper rig (config/paper-rig.yaml):
// it waits, naming the camera, until every camera has its views; then it solves, warm-started,
// and its 1 sigma is the solve's own and shrinks as sets come in; its estimate is close to the
// simulation's truth; deleted sets leave the solve; board poses are found by PnP.

#include <gtest/gtest.h>

#include "live_set_simulation.h"
#include "rigcal/calib/live_estimate.h"
#include "rigcal/calib/rig_config.h"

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
    const Eigen::Vector3d err = s.state.camera_from_master[k].t - truth.cameras[k].from_master.t;
    EXPECT_LT(err.cwiseAbs().maxCoeff(), 5 * u.cameras[k].position_mm + 1e-3) << truth.cameras[k].name;
  }
  EXPECT_LT(std::abs(s.state.index - truth.refractive_index), 5 * u.index_sigma + 1e-6);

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
