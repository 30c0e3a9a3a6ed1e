#pragma once
// Which of a camera's 10 intrinsics (camera_model.h) a solve estimates: the rig file's lens-model
// switches (calibration.fix_aspect_ratio, fix_k3, fix_tangential) and the skew, which Zhang and
// OpenCV hold at 0. The free intrinsics are x + B delta for a tangent vector delta: B's columns
// pick one parameter each, except that with a fixed aspect one column moves fx and fy together.
// LensModelManifold hands that map to Ceres, so a fixed parameter never moves and fy stays fx.

#include <ceres/manifold.h>

#include <Eigen/Core>

#include "rigcal/calib/geometry/camera_model.h"

namespace rigcal {

struct LensModel {
  bool fix_skew = true;
  bool fix_aspect = false;  // fy = fx
  bool fix_k3 = false;
  bool fix_tangential = false;  // p1 = p2 = 0
};

// B: kNumIntrinsics x (number of free directions).
Eigen::MatrixXd lens_model_basis(const LensModel& model);

class LensModelManifold : public ceres::Manifold {
 public:
  explicit LensModelManifold(const LensModel& model);
  int AmbientSize() const override { return kNumIntrinsics; }
  int TangentSize() const override { return static_cast<int>(basis_.cols()); }
  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override;
  bool PlusJacobian(const double* x, double* jacobian) const override;
  bool Minus(const double* y, const double* x, double* y_minus_x) const override;
  bool MinusJacobian(const double* x, double* jacobian) const override;

 private:
  Eigen::MatrixXd basis_;
  Eigen::MatrixXd pseudo_inverse_;
};

}  // namespace rigcal
