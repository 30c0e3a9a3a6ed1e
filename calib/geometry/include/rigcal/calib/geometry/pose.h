#pragma once
// A rigid transform X_to = R * X_from + t, and its 6-vector parameter block
// [angle-axis (3), translation (3)] as Ceres sees it.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>

namespace rigcal {

struct Pose {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();

  Eigen::Vector3d operator*(const Eigen::Vector3d& x) const { return R * x + t; }
  // (a * b) applies b first: X_c = a * (b * X_a).
  Pose operator*(const Pose& b) const { return {R * b.R, R * b.t + t}; }
  Pose inverse() const { return {R.transpose(), -(R.transpose() * t)}; }
};

// Angle-axis (Rodrigues) vector of R, and back.
Eigen::Vector3d rotation_to_angle_axis(const Eigen::Matrix3d& R);
Eigen::Matrix3d angle_axis_to_rotation(const Eigen::Vector3d& v);

std::array<double, 6> pose_to_params(const Pose& pose);
Pose params_to_pose(const double* params);

// Rotation angle of a^-1 b in degrees: how far apart two orientations are.
double rotation_distance_deg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b);

}  // namespace rigcal
