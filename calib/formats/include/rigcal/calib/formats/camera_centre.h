#pragma once
// Where a calibrated camera stands in the master's frame.

#include <Eigen/Core>

#include "rigcal/calib/formats/calibration_file.h"

namespace rigcal {

// X_camera = R X_master + t is zero at the centre: C = -R^T t (mm).
inline Eigen::Vector3d camera_centre_mm(const CameraCalibration& camera) {
  return -camera.R.transpose() * camera.t_mm;
}

}  // namespace rigcal
