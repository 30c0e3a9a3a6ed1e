#include "rigcal/calib/solve/camera_move_detection.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "rigcal/calib/solve/quality_gate.h"
#include "rigcal/calib/solve/rig_calibration.h"
#include "support/synthetic_rig.h"

namespace rigcal {
namespace {

using testing::four_camera_rig;
using testing::make_synthetic_rig;
using testing::SyntheticRigOptions;

constexpr int kBack1 = 2;

// Measurements of a pose with covariance sigma^2 I, set ids 1..n, the second part shifted by
// `step` (mm along tx) from set `at` on.
std::vector<SetCameraPose> sequence(int n, int at, double step, double sigma, std::mt19937* rng) {
  std::normal_distribution<double> noise(0, sigma);
  std::vector<SetCameraPose> seq;
  for (int s = 1; s <= n; ++s) {
    SetCameraPose m;
    m.set = s;
    for (int i = 0; i < 6; ++i) m.x(i) = noise(*rng);
    if (s >= at) m.x(3) += step;
    m.covariance = sigma * sigma * Eigen::Matrix<double, 6, 6>::Identity();
    seq.push_back(m);
  }
  return seq;
}

// Chi-square 6 beyond 40 has probability 5e-7: over 2000 sequences of 20 sets (15 splits each)
// a false alarm would show the statistic is not what the header says.
TEST(CameraMoveDetection, PureNoiseSequencesRaiseNoAlarm) {
  std::mt19937 rng(11);
  double largest = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    const CameraMove m = find_camera_step(sequence(20, 21, 0, 0.05, &rng), Pose{}, CameraMoveOptions{});
    largest = std::max(largest, m.statistic);
  }
  EXPECT_LT(largest, CameraMoveOptions{}.threshold);
  EXPECT_GT(largest, 5);  // the statistic is alive: its largest over 30000 splits is not small
}

TEST(CameraMoveDetection, AStepIsLocatedAndMeasuredDespiteOneWildSet) {
  std::mt19937 rng(12);
  std::vector<SetCameraPose> seq = sequence(20, 11, 0.3, 0.02, &rng);
  seq[4].x(2) += 5;  // a bad view of set 5: an outlier alone, no step
  const CameraMove m = find_camera_step(seq, Pose{}, CameraMoveOptions{});
  EXPECT_GT(m.statistic, CameraMoveOptions{}.threshold);
  EXPECT_EQ(m.last_set_before, 10);
  EXPECT_EQ(m.first_set_after, 11);
  EXPECT_EQ(m.sets_before, 9);
  EXPECT_EQ(m.sets_after, 10);
  EXPECT_NEAR(m.translation_mm, 0.3, 0.03);
}

// Sets 4-6 share an offset (a pose the detector treats one way, captured in a row) and sets 1-3 do
// not: a split after set 6 has a large T, but half of its first side sides with the rest. Without
// the own-side rule that is a "move".
TEST(CameraMoveDetection, AFewSetsSharingAnOffsetAreNoStep) {
  std::mt19937 rng(14);
  const double sigma = 0.01;
  std::vector<SetCameraPose> seq = sequence(20, 21, 0, sigma, &rng);
  for (int s = 3; s < 6; ++s) seq[static_cast<std::size_t>(s)].x(3) += 5.5 * sigma;
  CameraMoveOptions without_rule;
  without_rule.own_side_fraction = 0;
  const CameraMove alarm = find_camera_step(seq, Pose{}, without_rule);
  EXPECT_GT(alarm.statistic, without_rule.threshold);
  EXPECT_LT(find_camera_step(seq, Pose{}, CameraMoveOptions{}).statistic, CameraMoveOptions{}.threshold);
}

TEST(CameraMoveDetection, TooFewSetsOnASideAreNotTested) {
  std::mt19937 rng(13);
  const CameraMove m = find_camera_step(sequence(20, 19, 1.0, 0.02, &rng), Pose{}, CameraMoveOptions{});
  EXPECT_NE(m.first_set_after, 19);
}

SyntheticRigOptions moved_rig(double move_mm, unsigned seed) {
  auto o = four_camera_rig(0.1, seed);
  o.move_camera = kBack1;
  o.move_after_sets = 10;
  o.move_centre_mm = Eigen::Vector3d(move_mm, 0, 0);
  return o;
}

TEST(CameraMoveDetection, ABackCameraKnockedHalfwayIsNamedAndFailsTheGate) {
  const auto rig = make_synthetic_rig(moved_rig(0.3, 21));
  const RigSolution s = calibrate_rig(rig.problem, RigSolveOptions{});
  ASSERT_EQ(s.camera_moves.size(), 1u);
  const CameraMove& m = s.camera_moves[0];
  EXPECT_EQ(m.camera, kBack1);
  EXPECT_EQ(m.last_set_before, 9);
  EXPECT_EQ(m.first_set_after, 10);
  EXPECT_NEAR(m.translation_mm, 0.3, 0.05);
  const QualityVerdict v = check_rig_quality(rig.problem, s, QualityConfig{});
  EXPECT_FALSE(v.ok);
  EXPECT_NE(v.reason.find("back1 moved between sets 9 and 10: "), std::string::npos) << v.reason;
  EXPECT_EQ(v.sets, (std::vector<int>{9, 10}));
  EXPECT_EQ(v.cameras, (std::vector<std::string>{"back1"}));
}

// Each half alone has no move and calibrates to its own truth (within 3 sigma on every axis).
TEST(CameraMoveDetection, EachHalfAloneCalibratesToItsOwnTruth) {
  const auto rig = make_synthetic_rig(moved_rig(0.3, 22));
  for (int half = 0; half < 2; ++half) {
    RigProblem p = rig.problem;
    p.observations.erase(
        std::remove_if(p.observations.begin(), p.observations.end(),
                       [&](const RigObservation& o) { return (o.set >= 10) != (half == 1); }),
        p.observations.end());
    const RigSolution s = calibrate_rig(p, RigSolveOptions{});
    EXPECT_TRUE(s.camera_moves.empty()) << "half " << half;
    EXPECT_TRUE(check_rig_quality(p, s, QualityConfig{}).ok) << "half " << half;
    const RigState& truth = half ? rig.truth_after_move : rig.truth;
    const Eigen::Vector3d dt = s.state.camera_from_master[kBack1].t - truth.camera_from_master[kBack1].t;
    for (int i = 0; i < 3; ++i) {
      EXPECT_LT(std::abs(dt(i)), 3 * s.camera_sigma[kBack1].t_mm(i)) << "half " << half << " axis " << i;
    }
  }
}

TEST(CameraMoveDetection, AMovedMasterShowsAsEveryCameraMovingAtOnce) {
  auto o = four_camera_rig(0.1, 23);
  o.move_camera = 0;
  o.move_after_sets = 10;
  o.move_centre_mm = Eigen::Vector3d(0, 0.4, 0);
  const auto rig = make_synthetic_rig(o);
  const RigSolution s = calibrate_rig(rig.problem, RigSolveOptions{});
  EXPECT_EQ(s.camera_moves.size(), 3u);
  const QualityVerdict v = check_rig_quality(rig.problem, s, QualityConfig{});
  EXPECT_NE(v.reason.find("the master probably moved"), std::string::npos) << v.reason;
}

}  // namespace
}  // namespace rigcal
