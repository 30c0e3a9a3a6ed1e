// K-fold validation (cross_validation.h) on corner-level simulations of the paper rig (2 front,
// 2 back cameras, 0.1 px): with the model right, held-out RMS matches in-sample and the jackknife
// spread of the fold fits matches the full fit's 1 sigma; held-out board poses are fitted exactly.
#include <gtest/gtest.h>

#include <set>

#include "rigcal/calib/solve/cross_validation.h"
#include "support/synthetic_rig.h"

namespace rigcal {
namespace {

RigSolveOptions joint_options() {
  RigSolveOptions o;
  o.refine_intrinsics = true;
  return o;
}

// 20 global and 10 intrinsic sets per camera in 10 folds: 2 global and 1 intrinsic set each, and
// 6 x 9 = 54 degrees of freedom per camera, so the ratio is 1 +- 0.1 (over 20 noise seeds x 3
// cameras: 1.04 +- 0.11, range 0.78-1.26; with 5 folds 1.04 +- 0.16, range 0.64-1.41, too wide
// for a 0.7-1.4 bound). The joint solve starts from the truth; what is tested is the validation.
TEST(CrossValidation, OnTheTrueModelHeldOutMatchesInSampleAndTheSpreadMatchesSigma) {
  auto o = testing::four_camera_rig(0.1, 7);
  o.intrinsic_sets = 10;
  o.noise_seed = 3;
  const testing::SyntheticRig rig = testing::make_synthetic_rig(o);
  const RigSolution full = calibrate_rig(rig.problem, joint_options(), rig.truth);
  ASSERT_TRUE(full.covariance.valid);
  const CrossValidation v = cross_validate(rig.problem, joint_options(), full, 10);
  EXPECT_EQ(v.folds, 10);
  EXPECT_EQ(v.spread_dof, 54);
  std::multiset<int> held_out;
  for (const auto& fold : v.held_out_sets) {
    EXPECT_EQ(fold.size(), 2u);
    held_out.insert(fold.begin(), fold.end());
  }
  EXPECT_EQ(held_out, std::multiset<int>(full.state.set_ids.begin(), full.state.set_ids.end()));
  ASSERT_EQ(v.cameras.size(), 4u);
  for (std::size_t k = 0; k < v.cameras.size(); ++k) {
    const CameraValidation& c = v.cameras[k];
    EXPECT_EQ(c.fold_poses.size(), 10u);
    EXPECT_EQ(c.held_out.count, c.in_sample.count) << k;  // every global corner is held out once
    EXPECT_NEAR(c.held_out.rms_px / c.in_sample.rms_px, 1.0, 0.1) << k;
    if (static_cast<int>(k) == rig.problem.master) {
      EXPECT_EQ(c.spread_ratio, 0);
      continue;
    }
    EXPECT_GE(c.spread_ratio, 0.7) << k;
    EXPECT_LE(c.spread_ratio, 1.4) << k;
    // The per-component figures are the same matrices' diagonals.
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(c.t_sigma_mm(i), full.camera_sigma[k].t_mm(i), 1e-12) << k;
      EXPECT_GT(c.t_spread_mm(i), 0) << k;
    }
  }
  EXPECT_NEAR(v.held_out.rms_px / v.in_sample.rms_px, 1.0, 0.1);
}

TEST(CrossValidation, HeldOutBoardPosesAreFittedWithTheRigFixed) {
  const testing::SyntheticRig rig = testing::make_synthetic_rig(testing::four_camera_rig(0, 3));
  RigState start = rig.truth;
  for (Pose& p : start.master_from_board) {
    p.R = angle_axis_to_rotation(Eigen::Vector3d(0.01, -0.02, 0.015)) * p.R;
    p.t += Eigen::Vector3d(2, -1, 3);
  }
  const RigState fitted = fit_board_poses(rig.problem, RigSolveOptions{}, start);
  ASSERT_EQ(fitted.master_from_board.size(), rig.truth.master_from_board.size());
  for (std::size_t s = 0; s < fitted.master_from_board.size(); ++s) {
    EXPECT_LT(rotation_distance_deg(fitted.master_from_board[s].R, rig.truth.master_from_board[s].R), 1e-7)
        << s;
    EXPECT_LT((fitted.master_from_board[s].t - rig.truth.master_from_board[s].t).norm(), 1e-9) << s;
  }
  // The rig itself stays where it was.
  for (std::size_t k = 0; k < fitted.camera_from_master.size(); ++k) {
    EXPECT_EQ(fitted.camera_from_master[k].t, start.camera_from_master[k].t);
  }
}

TEST(CrossValidation, RefusesFewerSetsThanFoldsOrFewerThanTwoFolds) {
  auto o = testing::four_camera_rig(0.1, 5);
  o.sets = 4;
  const testing::SyntheticRig rig = testing::make_synthetic_rig(o);
  const RigSolution full = calibrate_rig(rig.problem, RigSolveOptions{}, rig.truth);
  for (int folds : {1, 5}) {
    try {
      cross_validate(rig.problem, RigSolveOptions{}, full, folds);
      ADD_FAILURE() << folds << " folds accepted";
    } catch (const RigCalibrationError& e) {
      EXPECT_EQ(e.kind(), RigErrorKind::kInvalidInput);
      EXPECT_NE(std::string(e.what()).find("4 global sets"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace rigcal
