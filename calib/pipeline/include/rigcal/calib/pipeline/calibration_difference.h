#pragma once
// Two calibrations of the same rig side by side (rigcal-run --compare): each camera's pose
// difference with the 1 sigma of that difference from both files' 1 sigma, the two estimates
// treated as independent (two sessions' corners are; docs/method.md, "Comparing calibrations").
// calibration.yaml holds each parameter's 1 sigma, not their correlations, so the chi2 is the
// sum of the squared normalised component differences: its expectation is the number of
// components whatever the correlations, its spread grows with them.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "rigcal/calib/formats/calibration_file.h"

namespace rigcal {

struct CameraDifference {
  std::string name;
  // a - b of the angle-axis components of R (deg) and of t (mm), X_cam = R X_master + t, and the
  // 1 sigma of each difference, sqrt(sigma_a^2 + sigma_b^2).
  Eigen::Vector3d rotation_deg = Eigen::Vector3d::Zero();
  Eigen::Vector3d rotation_sigma_deg = Eigen::Vector3d::Zero();
  Eigen::Vector3d t_mm = Eigen::Vector3d::Zero();
  Eigen::Vector3d t_sigma_mm = Eigen::Vector3d::Zero();
  double angle_deg = 0;           // the angle of R_a R_b^T
  double distance_mm = 0;         // |t_a - t_b|
  double centre_distance_mm = 0;  // between the camera centres -R^T t, in the master frame
  double chi2 = 0;                // sum over the 6 components of (difference / its 1 sigma)^2
  int dof = 0;                    // components with a 1 sigma > 0 (0 for the master)
};

struct CalibrationDifference {
  std::vector<CameraDifference> cameras;  // in a's order
  double index = 0;                       // n_a - n_b
  double index_sigma = 0;                 // 0 when neither estimated n
  double chi2 = 0;                        // over every camera and n
  int dof = 0;
};

// Throws std::invalid_argument when the masters differ or a camera of a is not in b (named).
CalibrationDifference calibration_difference(const CalibrationResult& a, const CalibrationResult& b);

}  // namespace rigcal
