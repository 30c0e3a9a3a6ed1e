// calibration_difference: two calibrations of the same rig side by side (rigcal-run --compare).
#include <gtest/gtest.h>

#include <cmath>

#include "rigcal/calib/geometry/pose.h"
#include "rigcal/calib/pipeline/calibration_difference.h"

namespace rigcal {
namespace {

CalibrationResult two_cameras() {
  CalibrationResult c;
  c.master = "left";
  CameraCalibration left;
  left.name = "left";
  CameraCalibration right;
  right.name = "right";
  right.R = angle_axis_to_rotation(Eigen::Vector3d(0.02, -0.3, 0.01));
  right.t_mm = Eigen::Vector3d(-120, 2, 15);
  right.sigma.rotation_deg = Eigen::Vector3d(0.003, 0.004, 0.002);
  right.sigma.t_mm = Eigen::Vector3d(0.03, 0.02, 0.05);
  c.cameras = {left, right};
  c.refractive_index = {1.51, 0.001, true};
  return c;
}

TEST(CalibrationDifference, AKnownPerturbationComesOutExactlyWithTheCombinedSigma) {
  const CalibrationResult a = two_cameras();
  CalibrationResult b = a;
  const Eigen::Vector3d dt(0.06, 0, -0.1);
  b.cameras[1].t_mm -= dt;
  b.cameras[1].sigma.t_mm = Eigen::Vector3d(0.04, 0.02, 0.05);  // b's own 1 sigma
  b.refractive_index.value = 1.508;
  const CalibrationDifference d = calibration_difference(a, b);
  ASSERT_EQ(d.cameras.size(), 2u);
  EXPECT_EQ(d.cameras[0].dof, 0);  // the master: nothing to compare
  const CameraDifference& r = d.cameras[1];
  EXPECT_NEAR((r.t_mm - dt).norm(), 0, 1e-12);
  EXPECT_NEAR(r.distance_mm, dt.norm(), 1e-12);
  EXPECT_NEAR(r.angle_deg, 0, 1e-9);
  EXPECT_NEAR(r.t_sigma_mm(0), 0.05, 1e-12);  // hypot(0.03, 0.04): the two taken as independent
  EXPECT_NEAR(r.t_sigma_mm(2), std::sqrt(2) * 0.05, 1e-12);
  EXPECT_NEAR(r.rotation_sigma_deg(1), std::sqrt(2) * 0.004, 1e-12);
  EXPECT_EQ(r.dof, 6);
  EXPECT_NEAR(r.chi2, std::pow(0.06 / 0.05, 2) + std::pow(0.1 / (std::sqrt(2) * 0.05), 2), 1e-9);
  // The rotation alone: a turn of 0.01 deg about the camera's z axis.
  b = a;
  b.cameras[1].R = angle_axis_to_rotation(Eigen::Vector3d(0, 0, 0.01 * M_PI / 180)) * a.cameras[1].R;
  EXPECT_NEAR(calibration_difference(a, b).cameras[1].angle_deg, 0.01, 1e-9);
  EXPECT_NEAR(calibration_difference(a, b).cameras[1].distance_mm, 0, 1e-12);
  EXPECT_NEAR(d.index, 0.002, 1e-12);
  EXPECT_NEAR(d.index_sigma, std::sqrt(2) * 0.001, 1e-12);
  EXPECT_EQ(d.dof, 7);
}

TEST(CalibrationDifference, RefusesAnotherMasterOrAMissingCamera) {
  const CalibrationResult a = two_cameras();
  CalibrationResult b = a;
  b.master = "right";
  EXPECT_THROW(calibration_difference(a, b), std::invalid_argument);
  b = a;
  b.cameras.pop_back();
  try {
    calibration_difference(a, b);
    ADD_FAILURE() << "a missing camera was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("camera right"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace rigcal
