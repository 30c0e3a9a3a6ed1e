// The generator's documented geometry (rig_generator.h) and the pose sampler's guarantees
// (board_pose_sampler.h), checked by projecting with the independent exact refractive projection.

#include <gtest/gtest.h>

#include <cmath>

#include "rigcal/calib/geometry/refractive_projection.h"
#include "rigcal/calib/sim/board_pose_sampler.h"
#include "rigcal/calib/sim/rig_generator.h"
#include "support/sim_test_rig.h"

namespace rigcal {
namespace {

constexpr double kPi = 3.14159265358979323846;

const std::vector<Side> kFourCameras = {Side::kFront, Side::kFront, Side::kBack, Side::kBack};

TEST(RigGeneratorTest, CamerasSitOnTheirSideLookingAtTheBoardCentre) {
  const RigConfig cfg = test::sim_test_rig(kFourCameras);
  const SimRig rig = generate_sim_rig(cfg, 4);
  ASSERT_EQ(rig.cameras.size(), 4u);
  EXPECT_TRUE(rig.cameras[0].camera_from_master.R.isIdentity(0));
  EXPECT_TRUE(rig.cameras[0].camera_from_master.t.isZero(0));
  const Eigen::Vector3d centre = rig.board_centre();
  for (const SimCamera& cam : rig.cameras) {
    const Pose camera_from_board = cam.camera_from_master * rig.rest_master_from_board;
    const Eigen::Vector3d C = camera_centre_in_board(cam, rig.rest_master_from_board);
    if (cam.side == Side::kFront) {
      EXPECT_LT(C.z(), 0) << cam.name;
      EXPECT_GE((C - centre).norm(), 300 - 1e-9) << cam.name;
      EXPECT_LE((C - centre).norm(), 400 + 1e-9) << cam.name;
    } else {
      const Eigen::Vector3d face = centre + Eigen::Vector3d(0, 0, rig.thickness_mm);
      EXPECT_GT(C.z(), rig.thickness_mm) << cam.name;
      EXPECT_GE((C - face).norm(), 300 - 1e-9) << cam.name;
      EXPECT_LE((C - face).norm(), 400 + 1e-9) << cam.name;
    }
    // The optical axis passes through the board centre.
    const Eigen::Vector3d Xc = camera_from_board * centre;
    EXPECT_NEAR(Xc.x() / Xc.z(), 0, 1e-12) << cam.name;
    EXPECT_NEAR(Xc.y() / Xc.z(), 0, 1e-12) << cam.name;
    // Off the board normal by the documented 12-25 deg (two cameras per side).
    const double off_axis = std::acos(std::abs((C - centre).normalized().z())) * 180 / kPi;
    EXPECT_GT(off_axis, 11) << cam.name;
    EXPECT_LT(off_axis, 26) << cam.name;
    // The paper's camera scaled to 640 px: f ~ 2604 * 640 / 2592.
    EXPECT_NEAR(cam.intrinsics.p[kFx], 2604.0 * 640 / 2592, 0.021 * 2604.0 * 640 / 2592) << cam.name;
    EXPECT_LT(cam.intrinsics.p[kK1], 0) << cam.name;
  }
}

TEST(RigGeneratorTest, SameSeedSameRigOtherSeedOtherRig) {
  const RigConfig cfg = test::sim_test_rig(kFourCameras);
  const SimRig a = generate_sim_rig(cfg, 9), b = generate_sim_rig(cfg, 9), c = generate_sim_rig(cfg, 10);
  for (std::size_t k = 0; k < a.cameras.size(); ++k) {
    EXPECT_EQ(a.cameras[k].camera_from_master.t, b.cameras[k].camera_from_master.t);
    EXPECT_EQ(a.cameras[k].intrinsics.p, b.cameras[k].intrinsics.p);
  }
  EXPECT_NE(a.cameras[1].camera_from_master.t, c.cameras[1].camera_from_master.t);
}

TEST(RigGeneratorTest, TruthRoundTripKeepsCamerasAndGlass) {
  const RigConfig cfg = test::sim_test_rig(kFourCameras);
  const SimRig rig = generate_sim_rig(cfg, 4);
  const CalibrationResult truth = sim_rig_to_calibration(rig, {7}, {rig.rest_master_from_board});
  const SimRig back = sim_rig_from_truth(cfg, truth);
  EXPECT_EQ(back.thickness_mm, rig.thickness_mm);
  EXPECT_EQ(back.refractive_index, rig.refractive_index);
  for (std::size_t k = 0; k < rig.cameras.size(); ++k) {
    EXPECT_TRUE(back.cameras[k].camera_from_master.R.isApprox(rig.cameras[k].camera_from_master.R, 1e-12));
    EXPECT_LT((back.cameras[k].camera_from_master.t - rig.cameras[k].camera_from_master.t).norm(), 1e-9);
    EXPECT_EQ(back.cameras[k].intrinsics.p, rig.cameras[k].intrinsics.p);
  }
  EXPECT_LT((back.rest_master_from_board.t - rig.rest_master_from_board.t).norm(), 1e-9);
}

TEST(RigGeneratorTest, TruthMissingACameraIsRefused) {
  const RigConfig cfg = test::sim_test_rig(kFourCameras);
  CalibrationResult truth = sim_rig_to_calibration(generate_sim_rig(cfg, 4), {}, {});
  truth.cameras.pop_back();
  try {
    sim_rig_from_truth(cfg, truth);
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("cam4"), std::string::npos) << e.what();
  }
}

// Every global pose shows the whole print to every camera, through the independent projection.
TEST(BoardPoseSamplerTest, GlobalPosesShowTheWholeBoardToEveryCameraWithSpreadTilts) {
  const SimRig rig = generate_sim_rig(test::sim_test_rig(kFourCameras), 4);
  SimRng rng(2);
  const std::vector<Pose> poses = sample_global_board_poses(rig, 12, rng);
  ASSERT_EQ(poses.size(), 12u);
  double min_tilt = 180, max_tilt = 0;
  for (const Pose& p : poses) {
    const double tilt = rotation_distance_deg(p.R, rig.rest_master_from_board.R);
    min_tilt = std::min(min_tilt, tilt);
    max_tilt = std::max(max_tilt, tilt);
    for (const SimCamera& cam : rig.cameras) {
      const Pose b2c = cam.camera_from_master * p;
      const auto view = make_camera_from_board<double>(b2c.R, b2c.t);
      for (const Eigen::Vector3d& corner :
           {Eigen::Vector3d(-2 * rig.square_mm, -2 * rig.square_mm, 0),
            Eigen::Vector3d((rig.cols + 1) * rig.square_mm, (rig.rows + 1) * rig.square_mm, 0)}) {
        Eigen::Vector2d px;
        ASSERT_TRUE(project_board_point<double>(cam.intrinsics.p.data(), view, cam.side, rig.refractive_index,
                                                rig.thickness_mm, corner, &px))
            << cam.name;
        EXPECT_GT(px.x(), 0) << cam.name;
        EXPECT_GT(px.y(), 0) << cam.name;
        EXPECT_LT(px.x(), cam.intrinsics.width - 1) << cam.name;
        EXPECT_LT(px.y(), cam.intrinsics.height - 1) << cam.name;
      }
    }
  }
  EXPECT_GT(max_tilt - min_tilt, 8) << "tilts not spread";
}

TEST(BoardPoseSamplerTest, IntrinsicPosesTurnThePrintTowardsTheCamera) {
  const SimRig rig = generate_sim_rig(test::sim_test_rig(kFourCameras), 4);
  SimRng rng(3);
  for (int c : {0, 3}) {
    for (const Pose& p : sample_intrinsic_board_poses(rig, c, 5, rng)) {
      EXPECT_LT(camera_centre_in_board(rig.cameras[c], p).z(), 0) << rig.cameras[c].name;
      std::string why;
      EXPECT_TRUE(print_fully_visible(rig, c, rig.cameras[c].camera_from_master * p, 5, 70, nullptr, &why))
          << why;
    }
  }
}

TEST(BoardPoseSamplerTest, RefractedProjectionMatchesTheCoreProjection) {
  const SimRig rig = generate_sim_rig(test::sim_test_rig(kFourCameras), 4);
  const SimCamera& cam = rig.cameras[2];
  const Pose b2c = cam.camera_from_master * rig.rest_master_from_board;
  const auto view = make_camera_from_board<double>(b2c.R, b2c.t);
  for (const Eigen::Vector2d& xy :
       {Eigen::Vector2d(0, 0), Eigen::Vector2d(150, 20), Eigen::Vector2d(70, 140)}) {
    Eigen::Vector2d mine, core;
    ASSERT_TRUE(project_print_point(cam.intrinsics, b2c, rig.thickness_mm, rig.refractive_index, xy, &mine));
    ASSERT_TRUE(project_board_point<double>(cam.intrinsics.p.data(), view, Side::kBack, rig.refractive_index,
                                            rig.thickness_mm, Eigen::Vector3d(xy.x(), xy.y(), 0), &core));
    EXPECT_LT((mine - core).norm(), 1e-6);
  }
}

// A camera turned away from the board: a clear error naming it, after a bounded search.
TEST(BoardPoseSamplerTest, CameraPointingAwayIsNamed) {
  SimRig rig = generate_sim_rig(test::sim_test_rig(kFourCameras), 4);
  const Eigen::Matrix3d half_turn = Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitY()).toRotationMatrix();
  rig.cameras[2].camera_from_master =
      Pose{half_turn, Eigen::Vector3d::Zero()} * rig.cameras[2].camera_from_master;
  SimRng rng(1);
  try {
    sample_global_board_poses(rig, 3, rng);
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("camera cam3 cannot see the board"), std::string::npos) << what;
    EXPECT_EQ(what.find("cam1"), std::string::npos) << what;
  }
}

}  // namespace
}  // namespace rigcal
