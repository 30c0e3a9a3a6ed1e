#include "rigcal/calib/geometry/pose.h"

#include <ceres/rotation.h>

#include <cmath>

namespace rigcal {

Eigen::Vector3d rotation_to_angle_axis(const Eigen::Matrix3d& R) {
  Eigen::Vector3d v;
  ceres::RotationMatrixToAngleAxis(ceres::ColumnMajorAdapter3x3(R.data()), v.data());
  return v;
}

Eigen::Matrix3d angle_axis_to_rotation(const Eigen::Vector3d& v) {
  Eigen::Matrix3d R;
  ceres::AngleAxisToRotationMatrix(v.data(), ceres::ColumnMajorAdapter3x3(R.data()));
  return R;
}

std::array<double, 6> pose_to_params(const Pose& pose) {
  const Eigen::Vector3d v = rotation_to_angle_axis(pose.R);
  return {v(0), v(1), v(2), pose.t(0), pose.t(1), pose.t(2)};
}

Pose params_to_pose(const double* params) {
  return {angle_axis_to_rotation(Eigen::Vector3d(params[0], params[1], params[2])),
          Eigen::Vector3d(params[3], params[4], params[5])};
}

double rotation_distance_deg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return rotation_to_angle_axis(a.transpose() * b).norm() * 180.0 / M_PI;
}

}  // namespace rigcal
