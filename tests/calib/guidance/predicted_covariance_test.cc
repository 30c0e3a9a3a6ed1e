// The covariance predicted after adding a set (predicted_covariance.h, through LiveEstimator)
// against the covariance actually obtained after adding that set and re-solving, over 24 cases on
// three rigs: the paper rig (config/paper-rig.yaml: 2 front, 2 back cameras, n estimated), the
// opaque stereo pair (config/opaque-stereo.yaml: 9x6 board, no glass) and a small glass rig with
// n and d estimated and a fixed aspect ratio (the lens model's tangent map). Each rig gets 6 global
// and 2 intrinsic sets per camera, then each case adds one more: a global set at a pose from the
// pose sampler, or an intrinsic set of one camera.
//
// Corners: exact projections of the simulator's truth (through the glass for a back camera) plus
// Gaussian noise of 0.2 px (live_set_simulation.h); no images are rendered, which keeps the test
// within seconds (under the sanitizers too). The trace compared is the normalised one
// (normalised_trace: every parameter in units of its 1 sigma before the set), so that no unit
// dominates (the requirement: within 10 %); the reduction of that trace is held to 30 %. The prediction is
// made at the pose the estimate places the board (the truth's pose: the master frame is the master camera's
// in both), the actual figure re-estimates the pixel noise from the new residuals, as the live estimate does.

#include <gtest/gtest.h>

#include <cstdio>

#include "rigcal/calib/guidance/live_estimate.h"
#include "rigcal/calib/guidance/predicted_covariance.h"
#include "support/live_set_simulation.h"
#include "support/sim_test_rig.h"

namespace rigcal {
namespace {

constexpr double kNoisePx = 0.2;

struct Case {
  std::string name;
  RigConfig rig;
};

std::vector<Case> rigs() {
  std::vector<Case> out;
  out.push_back({"paper", load_rig_config(std::string(RIGCAL_SOURCE_DIR) + "/config/paper-rig.yaml")});
  out.push_back(
      {"opaque-stereo", load_rig_config(std::string(RIGCAL_SOURCE_DIR) + "/config/opaque-stereo.yaml")});
  RigConfig small = test::sim_test_rig({Side::kFront, Side::kBack, Side::kBack});
  small.board.glass.estimate_thickness = true;
  small.calibration.fix_aspect_ratio = true;
  out.push_back({"small-glass-n-d", small});
  return out;
}

TEST(PredictedCovariance, TraceMatchesTheReSolveWithinTenPercent) {
  int cases = 0;
  double worst = 0;
  for (const Case& c : rigs()) {
    const SimRig truth = generate_sim_rig(c.rig, 21);
    SimRng rng(4);
    LiveEstimator live(c.rig);
    int id = 1;
    for (const Pose& p : sample_global_board_poses(truth, 6, rng)) {
      live.add(test::simulated_global_set(truth, id++, p, kNoisePx, rng));
    }
    for (std::size_t k = 0; k < truth.cameras.size(); ++k) {
      for (const Pose& p : sample_intrinsic_board_poses(truth, static_cast<int>(k), 2, rng)) {
        live.add(test::simulated_intrinsic_set(truth, id++, static_cast<int>(k),
                                               truth.cameras[k].camera_from_master * p, kNoisePx, rng));
      }
    }
    const LiveUncertainty start = live.update();
    ASSERT_EQ(start.state, LiveState::kSolved) << c.name << ": " << start.message;
    const RigCovariance& before = live.solution()->covariance;
    ASSERT_TRUE(before.valid) << c.name;
    const double p = normalised_trace(before, before);

    // 6 global candidates and one intrinsic set per camera (at most 2 cameras).
    std::vector<LiveSet> added;
    std::vector<RigCovariance> predicted;
    for (const Pose& pose : sample_global_board_poses(truth, 6, rng)) {
      predicted.push_back(live.predicted_global_covariance(pose));
      added.push_back(test::simulated_global_set(truth, id++, pose, kNoisePx, rng));
    }
    for (int k = 0; k < std::min<int>(2, static_cast<int>(truth.cameras.size())); ++k) {
      const Pose A = truth.cameras[static_cast<std::size_t>(k)].camera_from_master *
                     sample_intrinsic_board_poses(truth, k, 1, rng).front();
      predicted.push_back(live.predicted_intrinsic_covariance(k, A));
      added.push_back(test::simulated_intrinsic_set(truth, id++, k, A, kNoisePx, rng));
    }
    for (std::size_t i = 0; i < added.size(); ++i) {
      LiveEstimator after = live;
      after.add(added[i]);
      const LiveUncertainty u = after.update();
      ASSERT_EQ(u.state, LiveState::kSolved) << c.name << ": " << u.message;
      ASSERT_TRUE(predicted[i].valid);
      const double pred = normalised_trace(before, predicted[i]);
      const double actual = normalised_trace(before, after.solution()->covariance);
      const double rel = std::abs(pred - actual) / actual;
      worst = std::max(worst, rel);
      std::printf(
          "%-16s %s set: trace before %.2f, predicted %.3f, actual %.3f (%.1f %%); reduction predicted "
          "%.3f, actual %.3f\n",
          c.name.c_str(), added[i].intrinsic ? "intrinsic" : "global   ", p, pred, actual, 100 * rel,
          p - pred, p - actual);
      EXPECT_LT(rel, 0.10) << c.name << " case " << i;
      // The stricter figure, what the set changes: the re-solve re-estimates the pixel noise from
      // its residuals (a few % at these corner counts), which bounds how closely it can match.
      EXPECT_LT(std::abs((p - pred) - (p - actual)), 0.3 * (p - actual)) << c.name << " case " << i;
      EXPECT_LT(pred, p);  // a set never adds uncertainty
      ++cases;
    }
  }
  std::printf("%d cases, worst relative difference %.1f %%\n", cases, 100 * worst);
  EXPECT_GE(cases, 20);
}

}  // namespace
}  // namespace rigcal
