#include "rigcal/calib/solve/view_consistency.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "rigcal/calib/solve/rig_calibration.h"
#include "support/synthetic_rig.h"

namespace rigcal {
namespace {

using testing::four_camera_rig;
using testing::make_synthetic_rig;

constexpr int kBack1 = 2;  // four_camera_placements(): front1, front2, back1, back2

RigSolveOptions joint_options() {
  RigSolveOptions o;
  o.refine_intrinsics = true;
  return o;
}

std::size_t observation_of(const RigProblem& p, int set, int camera) {
  for (std::size_t o = 0; o < p.observations.size(); ++o) {
    if (p.observations[o].set == set && p.observations[o].camera == camera) return o;
  }
  ADD_FAILURE() << "no view of camera " << camera << " in set " << set;
  return 0;
}

// The largest difference of any camera's pose parameters between two solutions, in units of the
// reference's 1 sigma of that parameter.
double largest_difference_in_sigma(const RigSolution& a, const RigSolution& ref) {
  double worst = 0;
  for (std::size_t k = 0; k < ref.state.camera_from_master.size(); ++k) {
    const Eigen::Vector3d t_sigma = ref.camera_sigma[k].t_mm;
    if (t_sigma.norm() == 0) continue;  // the master
    const Eigen::Vector3d dt = a.state.camera_from_master[k].t - ref.state.camera_from_master[k].t;
    const Eigen::Vector3d dr = (rotation_to_angle_axis(a.state.camera_from_master[k].R) -
                                rotation_to_angle_axis(ref.state.camera_from_master[k].R)) *
                               180 / M_PI;
    for (int i = 0; i < 3; ++i) {
      worst = std::max(worst, std::abs(dt(i)) / t_sigma(i));
      worst = std::max(worst, std::abs(dr(i)) / ref.camera_sigma[k].rotation_deg(i));
    }
  }
  return std::max(worst, std::abs(a.index.value - ref.index.value) / ref.index.sigma);
}

// What a lost or late trigger does: one back camera's frame of set 5 is its frame of set 6.
TEST(ViewConsistency, AViewFromTheNextTriggerIsTakenOutWholeAndNamed) {
  auto o = four_camera_rig(0.1, 4);
  o.intrinsic_sets = 8;
  const auto rig = make_synthetic_rig(o);
  RigProblem bad = rig.problem;
  const std::size_t wrong = observation_of(bad, 5, kBack1);
  const RigObservation next = bad.observations[observation_of(bad, 6, kBack1)];
  bad.observations[wrong].ids = next.ids;
  bad.observations[wrong].pixels = next.pixels;
  RigProblem without = rig.problem;
  without.observations.erase(without.observations.begin() + static_cast<std::ptrdiff_t>(wrong));

  const RigSolution clean = calibrate_rig(rig.problem, joint_options());
  const RigSolution screened = calibrate_rig(bad, joint_options());
  const RigSolution reference = calibrate_rig(without, joint_options());

  EXPECT_TRUE(clean.rejected_views.empty());
  ASSERT_EQ(screened.rejected_views.size(), 1u);
  const RejectedView& v = screened.rejected_views[0];
  EXPECT_EQ(v.set, 5);
  EXPECT_EQ(v.camera, kBack1);
  EXPECT_FALSE(v.intrinsic);
  EXPECT_GT(v.median_px, 10 * v.typical_px);
  EXPECT_GT(v.disagreement_mm, 1.0);
  EXPECT_NE(v.reason.find("set 5 back1"), std::string::npos) << v.reason;
  EXPECT_NE(v.reason.find("another trigger"), std::string::npos) << v.reason;
  // The corner rounds start without it: they lose no more than the clean session does.
  EXPECT_LE(screened.outliers.size(), clean.outliers.size());
  // The result is the session without that view, and the clean one but for that view's share.
  EXPECT_LT(largest_difference_in_sigma(screened, reference), 0.1);
  EXPECT_LT(largest_difference_in_sigma(screened, clean), 1.0);
}

TEST(ViewConsistency, AFewWildCornersAreLeftToTheCornerRounds) {
  const auto rig = make_synthetic_rig(four_camera_rig(0.1, 5));
  RigProblem p = rig.problem;
  RigObservation& obs = p.observations[observation_of(p, 3, 1)];
  for (int k = 0; k < 3; ++k) obs.pixels[static_cast<std::size_t>(10 * k)] += Eigen::Vector2d(20, -15);
  const RigSolution s = calibrate_rig(p, RigSolveOptions{});
  EXPECT_TRUE(s.rejected_views.empty());
  int found = 0;
  for (const RigOutlier& out : s.outliers) found += out.set == 3 && out.camera == 1 && out.residual_px > 10;
  EXPECT_EQ(found, 3);
}

// A board that moved during one intrinsic view's exposure: half its corners from one pose, half
// from a pose 2 mm away.
TEST(ViewConsistency, AnIntrinsicViewThatFitsNoPoseIsTakenOut) {
  auto o = four_camera_rig(0.1, 6);
  o.intrinsic_sets = 8;
  const auto rig = make_synthetic_rig(o);
  RigProblem p = rig.problem;
  const std::size_t victim = 3;
  RigObservation& obs = p.intrinsic_observations[victim];
  const Pose A = rig.truth.intrinsic_camera_from_board[victim];
  const Pose B{A.R, A.t + Eigen::Vector3d(2, 0, 0)};
  for (std::size_t k = obs.ids.size() / 2; k < obs.ids.size(); ++k) {
    Eigen::Vector2d a, b;
    ASSERT_TRUE(project_camera_point<double>(o.intrinsics.p.data(), A * p.board.corner(obs.ids[k]), &a));
    ASSERT_TRUE(project_camera_point<double>(o.intrinsics.p.data(), B * p.board.corner(obs.ids[k]), &b));
    obs.pixels[k] += b - a;
  }
  const RigSolution s = calibrate_rig(p, joint_options());
  ASSERT_EQ(s.rejected_views.size(), 1u);
  EXPECT_TRUE(s.rejected_views[0].intrinsic);
  EXPECT_EQ(s.rejected_views[0].set, obs.set);
  EXPECT_EQ(s.rejected_views[0].camera, obs.camera);
  EXPECT_NE(s.rejected_views[0].reason.find("do not fit the camera's model"), std::string::npos);
}

// No view of a clean session is inconsistent, whatever the seed, the noise or the camera.
TEST(ViewConsistency, CleanSessionsLoseNoView) {
  for (unsigned seed = 1; seed <= 6; ++seed) {
    auto o = four_camera_rig(seed % 2 ? 0.1 : 0.3, seed);
    o.intrinsic_sets = seed % 3 == 0 ? 6 : 0;
    const auto rig = make_synthetic_rig(o);
    const RigSolution s = calibrate_rig(rig.problem, seed % 3 == 0 ? joint_options() : RigSolveOptions{});
    EXPECT_TRUE(s.rejected_views.empty()) << "seed " << seed << ": " << s.rejected_views[0].reason;
    EXPECT_TRUE(s.camera_moves.empty()) << "seed " << seed;
  }
}

// Too many inconsistent views of one camera are not bad frames: they are kept, and said so. Here 8
// of its 20 views are frames of the next set.
TEST(ViewConsistency, ACameraWithManyInconsistentViewsKeepsThemWithAWarning) {
  const auto rig = make_synthetic_rig(four_camera_rig(0.1, 7));
  RigProblem p = rig.problem;
  for (int set = 0; set < 16; set += 2) {
    const RigObservation next = rig.problem.observations[observation_of(rig.problem, set + 1, kBack1)];
    RigObservation& obs = p.observations[observation_of(p, set, kBack1)];
    obs.ids = next.ids;
    obs.pixels = next.pixels;
  }
  const RigSolution s = calibrate_rig(p, RigSolveOptions{});
  EXPECT_TRUE(s.rejected_views.empty());
  const bool warned = std::any_of(s.warnings.begin(), s.warnings.end(), [](const std::string& w) {
    return w.find("back1: 8 of 20 global views disagree") != std::string::npos;
  });
  EXPECT_TRUE(warned) << ::testing::PrintToString(s.warnings);
}

}  // namespace
}  // namespace rigcal
