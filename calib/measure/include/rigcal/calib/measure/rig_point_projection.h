#pragma once
// Projection of a point of the master frame into one camera of a calibrated rig, directly or, for
// a back camera, through a glass plate (plate_refraction.h): the model every measurement inverts.
// Templated on the scalar so that autodiff gives its derivatives with respect to the point, the
// camera's parameter blocks and the plate's n and d.

#include <Eigen/Core>

#include "rigcal/calib/formats/rig_config.h"
#include "rigcal/calib/geometry/camera_model.h"
#include "rigcal/calib/geometry/plate_refraction.h"
#include "rigcal/calib/geometry/pose.h"
#include "rigcal/calib/geometry/refractive_projection.h"

namespace rigcal {

// A plane-parallel plate between the measured points and the back cameras. In its frame the
// points are at z <= 0 and the plate fills 0 <= z <= d; a board's frame is such a frame, its print
// at z = 0.
struct GlassPlate {
  Pose plate_from_master;  // X_plate = R X_master + t
  double thickness_mm = 0;
  double index = 1.5;
  // n and d are the calibration's own: their uncertainty goes into the measurement's.
  bool from_calibration = false;
};

// The pixel of master-frame point X in a camera with intrinsics and camera_from_master (R, t). A
// back camera sees X through `plate` when one is given, with index n and thickness d. False (px
// untouched) when X is not in front of the camera, or the back camera is not beyond the plate.
template <typename T>
bool project_rig_point(const T* intrinsics, const Eigen::Matrix<T, 3, 3>& R, const Eigen::Matrix<T, 3, 1>& t,
                       Side side, const GlassPlate* plate, const T& n, const T& d,
                       const Eigen::Matrix<T, 3, 1>& X, Eigen::Matrix<T, 2, 1>* px) {
  if (side == Side::kFront || plate == nullptr) return project_camera_point<T>(intrinsics, R * X + t, px);
  const Eigen::Matrix<T, 3, 3> Rp = plate->plate_from_master.R.cast<T>();
  const Eigen::Matrix<T, 3, 1> tp = plate->plate_from_master.t.cast<T>();
  const Eigen::Matrix<T, 3, 1> C = Rp * (-(R.transpose() * t)) + tp;
  const Eigen::Matrix<T, 3, 1> P = Rp * X + tp;
  Eigen::Matrix<T, 3, 1> Q;
  if (!plate_exit_point<T>(C, P, n, d, &Q)) return false;
  return project_camera_point<T>(intrinsics, R * (Rp.transpose() * (Q - tp)) + t, px);
}

// The same with the camera's pose as a parameter block [angle-axis, t].
template <typename T>
bool project_rig_point(const T* intrinsics, const T* camera_from_master, Side side, const GlassPlate* plate,
                       const T& n, const T& d, const Eigen::Matrix<T, 3, 1>& X, Eigen::Matrix<T, 2, 1>* px) {
  Eigen::Matrix<T, 3, 3> R;
  Eigen::Matrix<T, 3, 1> t;
  pose_block_rt(camera_from_master, &R, &t);
  return project_rig_point<T>(intrinsics, R, t, side, plate, n, d, X, px);
}

}  // namespace rigcal
