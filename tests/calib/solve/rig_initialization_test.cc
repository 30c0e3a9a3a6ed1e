#include "rigcal/calib/solve/rig_initialization.h"

#include <gtest/gtest.h>

#include <random>

#include "support/synthetic_rig.h"

namespace rigcal {
namespace {

using testing::four_camera_rig;
using testing::make_synthetic_rig;

TEST(RigInitialization, RobustRotationMeanIgnoresOutliers) {
  std::mt19937 rng(3);
  std::normal_distribution<double> small(0, 0.1 * M_PI / 180);
  const Eigen::Matrix3d truth = angle_axis_to_rotation(Eigen::Vector3d(0.3, -0.2, 1.1));
  std::vector<Eigen::Matrix3d> rotations;
  for (int k = 0; k < 20; ++k) {
    rotations.push_back(angle_axis_to_rotation(Eigen::Vector3d(small(rng), small(rng), small(rng))) * truth);
  }
  rotations.push_back(angle_axis_to_rotation(Eigen::Vector3d(0.6, 0, 0)) * truth);  // a 34 deg blunder
  rotations.push_back(angle_axis_to_rotation(Eigen::Vector3d(0, 0, -1.0)) * truth);
  const Eigen::Matrix3d mean = robust_rotation_mean(rotations);
  EXPECT_LT(rotation_distance_deg(mean, truth), 0.08);
  EXPECT_NEAR(mean.determinant(), 1.0, 1e-12);
  EXPECT_LT((mean * mean.transpose() - Eigen::Matrix3d::Identity()).norm(), 1e-12);
  // Without the outliers' removal the chordal mean would move by degrees.
  Eigen::Matrix3d sum = Eigen::Matrix3d::Zero();
  for (const auto& R : rotations) sum += R;
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(sum, Eigen::ComputeFullU | Eigen::ComputeFullV);
  EXPECT_GT(rotation_distance_deg(svd.matrixU() * svd.matrixV().transpose(), truth), 1.0);
}

TEST(RigInitialization, ComponentMedian) {
  const Eigen::Vector3d m = component_median({{1, 10, -1}, {2, 30, -5}, {300, 20, -3}});
  EXPECT_EQ(m, Eigen::Vector3d(2, 20, -3));
}

// Without glass PnP is exact: the initialisation is the truth.
TEST(RigInitialization, ExactWithoutGlass) {
  auto opts = four_camera_rig();
  opts.thickness_mm = 0;
  const auto rig = make_synthetic_rig(opts);
  const RigState s = initialize_rig(rig.problem);
  for (int k = 0; k < 4; ++k) {
    EXPECT_LT(rotation_distance_deg(s.camera_from_master[k].R, rig.truth.camera_from_master[k].R), 1e-7) << k;
    EXPECT_LT((s.camera_from_master[k].t - rig.truth.camera_from_master[k].t).norm(), 1e-6) << k;
  }
  ASSERT_EQ(s.set_ids, rig.truth.set_ids);
  for (std::size_t i = 0; i < s.set_ids.size(); ++i) {
    EXPECT_LT((s.master_from_board[i].t - rig.truth.master_from_board[i].t).norm(), 1e-6) << i;
  }
}

// With glass the back cameras' PnP absorbs the refraction: close (mm, tenths of a degree), not
// exact; the front cameras stay exact. Board poses come from the master.
TEST(RigInitialization, BackCamerasCloseDespiteRefraction) {
  const auto rig = make_synthetic_rig(four_camera_rig());
  const RigState s = initialize_rig(rig.problem);
  EXPECT_LT((s.camera_from_master[1].t - rig.truth.camera_from_master[1].t).norm(), 1e-6);
  for (int k = 2; k < 4; ++k) {
    EXPECT_LT(rotation_distance_deg(s.camera_from_master[k].R, rig.truth.camera_from_master[k].R), 0.5) << k;
    EXPECT_LT((s.camera_from_master[k].t - rig.truth.camera_from_master[k].t).norm(), 5.0) << k;
  }
  EXPECT_EQ(s.index, rig.problem.glass.index);
  EXPECT_EQ(s.thickness_mm, rig.problem.glass.thickness_mm);
}

// Any board pose the rig sees: spun by any angle about its normal, tilted up to 20 deg per axis,
// an upside-down camera, the master on the far side; no starting values given.
TEST(RigInitialization, WorksFromArbitraryBoardPosesAndABackMaster) {
  auto opts = four_camera_rig(0.3, 9);
  opts.master = 3;
  opts.max_board_tilt_deg = 20;
  opts.max_board_spin_deg = 180;
  opts.cameras[0].roll_deg = 170;  // upside-down camera
  const auto rig = make_synthetic_rig(opts);
  const RigState s = initialize_rig(rig.problem);
  for (int k = 0; k < 4; ++k) {
    EXPECT_LT(rotation_distance_deg(s.camera_from_master[k].R, rig.truth.camera_from_master[k].R), 0.5) << k;
    EXPECT_LT((s.camera_from_master[k].t - rig.truth.camera_from_master[k].t).norm(), 5.0) << k;
  }
  const RigSolution solved = calibrate_rig(rig.problem, RigSolveOptions{});
  for (int k = 0; k < 4; ++k) {
    EXPECT_LT((solved.state.camera_from_master[k].t - rig.truth.camera_from_master[k].t).norm(), 0.3) << k;
  }
}

// A camera that never shares a set with the master is chained through the cameras it does share
// sets with (the spanning tree).
TEST(RigInitialization, ChainsThroughOtherCameras) {
  auto opts = four_camera_rig();
  opts.thickness_mm = 0;
  auto rig = make_synthetic_rig(opts);
  auto& obs = rig.problem.observations;
  obs.erase(std::remove_if(obs.begin(), obs.end(),
                           [](const RigObservation& o) {
                             return (o.camera == 3 && o.set < 10) || (o.camera == 0 && o.set >= 10) ||
                                    (o.camera == 2 && o.set >= 15);
                           }),
            obs.end());
  const RigState s = initialize_rig(rig.problem);
  EXPECT_LT((s.camera_from_master[3].t - rig.truth.camera_from_master[3].t).norm(), 1e-6);
  // Sets the master did not see still get a board pose, through the other cameras.
  ASSERT_EQ(s.set_ids.size(), 20u);
  EXPECT_LT((s.master_from_board[15].t - rig.truth.master_from_board[15].t).norm(), 1e-6);
}

// A view symmetric about the camera's tilt plane is where IPPE's two solutions can swap; the
// pixel residual must pick the right one.
TEST(RigInitialization, PicksTheRightPlanarPnpSolution) {
  auto opts = four_camera_rig();
  opts.thickness_mm = 0;
  opts.max_board_tilt_deg = 0;
  const auto rig = make_synthetic_rig(opts);
  std::vector<std::string> warnings;
  for (const ViewPose& v : pnp_views(rig.problem, &warnings)) {
    EXPECT_LT(v.rms_px, 1e-6) << "set " << v.set << " camera " << v.camera;
  }
  EXPECT_TRUE(warnings.empty());
}

TEST(RigInitialization, PnpSkipsViewsWithTooFewCorners) {
  auto rig = make_synthetic_rig(four_camera_rig());
  rig.problem.observations[0].ids.resize(3);
  rig.problem.observations[0].pixels.resize(3);
  std::vector<std::string> warnings;
  const auto views = pnp_views(rig.problem, &warnings);
  EXPECT_EQ(views.size(), rig.problem.observations.size() - 1);
  for (const ViewPose& v : views) EXPECT_LT(v.rms_px, 3.0);
}

}  // namespace
}  // namespace rigcal
