#pragma once
// The error term of the global bundle adjustment (eq. 14) with its Jacobian in closed form. Same
// parameter blocks and residuals as AutodiffReprojectionError (autodiff_reprojection_error.h), which stays
// the autodiff reference the tests hold this one to.
//
// Why a second form: with autodiff every corner carries Jets over all 14 parameters of its block
// through the refraction, and that was most of the solve's time. Here the block's board -> camera
// transform A = (R, t) is perturbed on the left,
//   R' = exp([w]x) R,   t' = t + [w]x t + tau,
// so a camera point X = R Y + t of a point Y fixed in the board frame moves by dX = -[X]x w + tau.
// Once per block, M = d(w, tau) / d(board pose, camera pose) (6 x 12) comes from Jets over the
// composition R = R_k R_i, t = R_k t_i + t_k; per corner only the 8 local derivatives (w, tau, n, d)
// are formed, in closed form, and chained through M.
//
// Per corner, board point P:
//   front camera (or no glass): X = R P + t,  dX/dw = -[X]x,  dX/dtau = I.
//   back camera: the centre C = -R^T t moves by dC = -R^T tau (w leaves it in place to first
//   order). The pinhole sees Q = (P_xy + s D, d), D = (C - P)_xy, s the root of Snell's equation
//   g(s; rho2, h_a, h_g, n) = 0 (refractive_projection.h) with rho2 = |D|^2, h_a = C_z - d,
//   h_g = d - P_z. By the implicit-function theorem ds/dq = -(dg/dq) / g', where, with u = 1 - s,
//   a = s^2 rho2 + h_g^2, b = u^2 rho2 + h_a^2,
//     dg/drho2 = (u^3 b^-3/2 - n s^3 a^-3/2) / 2,   dg/dh_a = u h_a b^-3/2,
//     dg/dh_g  = -n s h_g a^-3/2,                   dg/dn   = s a^-1/2.
//   Hence dQ_xy/dC_xy = s I + 2 ds/drho2 D D^T, dQ_xy/dC_z = ds/dh_a D, dQ_xy/dn = ds/dn D,
//   dQ_xy/dd = (ds/dh_g - ds/dh_a) D, dQ_z/dd = 1, and with X = R Q + t
//     dX/dw = -[X]x,  dX/dtau = I - R dQ/dC R^T,  dX/dn = R dQ/dn,  dX/dd = R dQ/dd.
// Finally e = x - pi(K, D, X) (eqs 1-5), de = -dpi/dX dX with dpi/dX in closed form. M has
// structure the chain exploits: w depends only on the rotations, and tau = [t]x w for the board's
// rotation (t_k for the camera's), tau = R_k dt_i and dt_k for the translations.
// With the intrinsics as a block (the joint problem), de/dI = -dpi/dI: eq. (2) is linear in
// fx, fy, cx, cy and the skew, eqs (3)-(5) in the distortion coefficients
// (projection_intrinsics_jacobian, camera_model.h).

#include <ceres/cost_function.h>

#include <Eigen/Core>
#include <array>
#include <vector>

#include "rigcal/calib/formats/rig_config.h"
#include "rigcal/calib/geometry/camera_model.h"

namespace rigcal {

// Parameter blocks, in this order: [intrinsics(10)] board(6) [camera(6)] [n(1) d(1)]; without the
// intrinsics block they are fixed at `intrinsics`, with it `intrinsics` is unused.
class ClosedFormReprojectionCost : public ceres::CostFunction {
 public:
  ClosedFormReprojectionCost(bool intrinsics_block, bool camera_block, bool glass_blocks,
                             std::vector<Eigen::Vector3d> points, std::vector<Eigen::Vector2d> pixels,
                             Side side, const std::array<double, kNumIntrinsics>& intrinsics);

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

  // The measured corners, whose residuals are rows 2j (x) and 2j + 1 (y).
  const std::vector<Eigen::Vector2d>& pixels() const { return pixels_; }

 private:
  bool intrinsics_block_;
  bool camera_block_;
  bool glass_blocks_;
  std::vector<Eigen::Vector3d> points_;
  std::vector<Eigen::Vector2d> pixels_;
  Side side_;
  std::array<double, kNumIntrinsics> intrinsics_;
};

}  // namespace rigcal
