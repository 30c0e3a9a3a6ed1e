#include "rigcal/calib/solve/closed_form_reprojection_cost.h"

#include <ceres/jet.h>
#include <ceres/rotation.h>

#include <Eigen/Geometry>
#include <cmath>
#include <utility>

#include "rigcal/calib/geometry/camera_model.h"
#include "rigcal/calib/geometry/refractive_projection.h"

namespace rigcal {

namespace {

using Jet12 = ceres::Jet<double, 12>;
using Matrix6x12 = Eigen::Matrix<double, 6, 12>;
using RowMajorX6 = Eigen::Matrix<double, Eigen::Dynamic, 6, Eigen::RowMajor>;

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d S;
  S << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return S;
}

// A = C_k B_i (camera == nullptr: the master, C_k = identity) and, when M is wanted, the
// derivatives of its left perturbation (w, tau) with respect to the 12 pose parameters.
void compose(const double* board, const double* camera, Eigen::Matrix3d* R, Eigen::Vector3d* t,
             Matrix6x12* M) {
  if (!M) {
    pose_block_rt(board, R, t);
    if (camera) {
      Eigen::Matrix3d R_camera_from_master;
      Eigen::Vector3d t_camera_from_master;
      pose_block_rt(camera, &R_camera_from_master, &t_camera_from_master);
      *t = R_camera_from_master * *t + t_camera_from_master;
      *R = R_camera_from_master * *R;
    }
    return;
  }
  Jet12 b[6], c[6];
  for (int i = 0; i < 6; ++i) {
    b[i] = Jet12(board[i], i);
    c[i] = camera ? Jet12(camera[i], 6 + i) : Jet12(0.0);
  }
  Eigen::Matrix<Jet12, 3, 3> R_master_from_board, R_camera_from_master;
  Eigen::Matrix<Jet12, 3, 1> t_master_from_board, t_camera_from_master;
  pose_block_rt(b, &R_master_from_board, &t_master_from_board);
  pose_block_rt(c, &R_camera_from_master, &t_camera_from_master);
  const Eigen::Matrix<Jet12, 3, 3> RA = R_camera_from_master * R_master_from_board;
  const Eigen::Matrix<Jet12, 3, 1> tA = R_camera_from_master * t_master_from_board + t_camera_from_master;
  for (int r = 0; r < 3; ++r) {
    (*t)(r) = tA(r).a;
    for (int k = 0; k < 3; ++k) (*R)(r, k) = RA(r, k).a;
  }
  for (int j = 0; j < 12; ++j) {
    Eigen::Matrix3d dR;
    Eigen::Vector3d dt;
    for (int r = 0; r < 3; ++r) {
      dt(r) = tA(r).v[j];
      for (int k = 0; k < 3; ++k) dR(r, k) = RA(r, k).v[j];
    }
    // dR = [w]x R, so [w]x = dR R^T (skew up to rounding); tau = dt - w x t.
    const Eigen::Matrix3d W = dR * R->transpose();
    const Eigen::Vector3d w = 0.5 * Eigen::Vector3d(W(2, 1) - W(1, 2), W(0, 2) - W(2, 0), W(1, 0) - W(0, 1));
    M->col(j) << w, dt - w.cross(*t);
  }
}

}  // namespace

ClosedFormReprojectionCost::ClosedFormReprojectionCost(bool intrinsics_block, bool camera_block,
                                                       bool glass_blocks, std::vector<Eigen::Vector3d> points,
                                                       std::vector<Eigen::Vector2d> pixels, Side side,
                                                       const std::array<double, kNumIntrinsics>& intrinsics)
    : intrinsics_block_(intrinsics_block),
      camera_block_(camera_block),
      glass_blocks_(glass_blocks),
      points_(std::move(points)),
      pixels_(std::move(pixels)),
      side_(side),
      intrinsics_(intrinsics) {
  set_num_residuals(static_cast<int>(2 * points_.size()));
  if (intrinsics_block_) mutable_parameter_block_sizes()->push_back(kNumIntrinsics);
  mutable_parameter_block_sizes()->push_back(6);
  if (camera_block_) mutable_parameter_block_sizes()->push_back(6);
  if (glass_blocks_) {
    mutable_parameter_block_sizes()->push_back(1);
    mutable_parameter_block_sizes()->push_back(1);
  }
}

bool ClosedFormReprojectionCost::Evaluate(double const* const* parameters, double* residuals,
                                          double** jacobians) const {
  const int board_at = intrinsics_block_ ? 1 : 0;
  const int camera_at = camera_block_ ? board_at + 1 : -1;
  const int glass_at = camera_block_ ? board_at + 2 : board_at + 1;
  const double* intr = intrinsics_block_ ? parameters[0] : intrinsics_.data();
  const double n = glass_blocks_ ? parameters[glass_at][0] : 1.0;
  const double d = glass_blocks_ ? parameters[glass_at + 1][0] : 0.0;
  double* J_intr = jacobians && intrinsics_block_ ? jacobians[0] : nullptr;
  double* J_board = jacobians ? jacobians[board_at] : nullptr;
  double* J_camera = jacobians && camera_block_ ? jacobians[camera_at] : nullptr;
  double* J_n = jacobians && glass_blocks_ ? jacobians[glass_at] : nullptr;
  double* J_d = jacobians && glass_blocks_ ? jacobians[glass_at + 1] : nullptr;
  const bool want = J_board || J_camera || J_n || J_d;

  Eigen::Matrix3d R;
  Eigen::Vector3d t;
  Matrix6x12 M = Matrix6x12::Zero();
  compose(parameters[board_at], camera_block_ ? parameters[camera_at] : nullptr, &R, &t,
          J_board || J_camera ? &M : nullptr);
  const Eigen::Vector3d C = -R.transpose() * t;
  // The camera must be on its side of the glass (board_point_in_camera).
  if (side_ == Side::kFront ? !(C.z() < 0) : !(C.z() > d)) return false;
  const bool refract = side_ == Side::kBack && d > 0;

  const int rows = num_residuals();
  const Eigen::Matrix3d t_skew = skew(t);
  const Eigen::Matrix3d tk_skew =
      camera_block_ ? skew(Eigen::Vector3d(parameters[camera_at] + 3)) : Eigen::Matrix3d::Zero();
  const Eigen::Matrix3d Rk = M.block<3, 3>(3, 3);  // d tau / d t_i

  for (std::size_t j = 0; j < points_.size(); ++j) {
    const Eigen::Vector3d& P = points_[j];
    Eigen::Vector3d X;
    // Back camera: dQ/dC, dQ/dn, dQ/dd (zero for a direct view).
    Eigen::Matrix3d dQ_dC;
    Eigen::Vector3d dQ_dn, dQ_dd;
    if (!refract) {
      X = R * P + t;
    } else {
      const Eigen::Vector2d D = (C - P).head<2>();
      const double rho2 = D.squaredNorm(), h_a = C.z() - d, h_g = d - P.z();
      double s = 0;
      if (!solve_interface_fraction(rho2, h_a, h_g, n, &s)) return false;
      X = R * Eigen::Vector3d(P.x() + s * D.x(), P.y() + s * D.y(), d) + t;
      if (want) {
        const double u = 1 - s;
        const double ia = 1 / std::sqrt(s * s * rho2 + h_g * h_g);
        const double ib = 1 / std::sqrt(u * u * rho2 + h_a * h_a);
        const double ia3 = ia * ia * ia, ib3 = ib * ib * ib;
        const double inv_dg_ds = 1 / (n * h_g * h_g * ia3 + h_a * h_a * ib3);
        const double ds_drho2 = -0.5 * (u * u * u * ib3 - n * s * s * s * ia3) * inv_dg_ds;
        const double ds_dha = -u * h_a * ib3 * inv_dg_ds;
        const double ds_dhg = n * s * h_g * ia3 * inv_dg_ds;
        const double ds_dn = -s * ia * inv_dg_ds;
        dQ_dC.setZero();
        dQ_dC.topLeftCorner<2, 2>() = s * Eigen::Matrix2d::Identity() + 2 * ds_drho2 * D * D.transpose();
        dQ_dC.block<2, 1>(0, 2) = ds_dha * D;
        dQ_dn << ds_dn * D, 0;
        dQ_dd << (ds_dhg - ds_dha) * D, 1;
      }
    }

    Eigen::Vector2d px;
    Eigen::Matrix<double, 2, 3> Jp;  // d pixel / d X
    if (!project_camera_point_with_jacobian(intr, X, &px, want ? &Jp : nullptr)) return false;
    residuals[2 * j] = pixels_[j](0) - px(0);
    residuals[2 * j + 1] = pixels_[j](1) - px(1);
    const int row = static_cast<int>(2 * j);
    if (J_intr) {
      Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, kNumIntrinsics, Eigen::RowMajor>>(J_intr, rows,
                                                                                         kNumIntrinsics)
          .middleRows<2>(row) = -projection_intrinsics_jacobian(intr, X);
    }
    if (!want) continue;

    // e = x - pi, de = -Jp dX: E_w = Jp [X]x, E_tau = -Jp (I - R dQ/dC R^T), E_n = -Jp R dQ/dn, ...
    const Eigen::Matrix<double, 2, 3> E_w = Jp * skew(X);
    Eigen::Matrix<double, 2, 3> E_tau = -Jp;
    Eigen::Vector2d E_n = Eigen::Vector2d::Zero(), E_d = Eigen::Vector2d::Zero();
    if (refract) {
      const Eigen::Matrix<double, 2, 3> JpR = Jp * R;
      E_tau.noalias() += (JpR * dQ_dC) * R.transpose();
      E_n = -JpR * dQ_dn;
      E_d = -JpR * dQ_dd;
    }
    // Through M's structure (compose): for the board's rotation tau = [t]x w, for the camera's
    // tau = [t_k]x w, and the translations enter tau alone.
    if (J_board) {
      auto J = Eigen::Map<RowMajorX6>(J_board, rows, 6).middleRows<2>(row);
      J.leftCols<3>() = (E_w + E_tau * t_skew) * M.block<3, 3>(0, 0);
      J.rightCols<3>() = E_tau * Rk;
    }
    if (J_camera) {
      auto J = Eigen::Map<RowMajorX6>(J_camera, rows, 6).middleRows<2>(row);
      J.leftCols<3>() = (E_w + E_tau * tk_skew) * M.block<3, 3>(0, 6);
      J.rightCols<3>() = E_tau;
    }
    if (J_n) {
      J_n[row] = E_n(0);
      J_n[row + 1] = E_n(1);
    }
    if (J_d) {
      J_d[row] = E_d(0);
      J_d[row + 1] = E_d(1);
    }
  }
  return true;
}

}  // namespace rigcal
