#include "rigcal/calib/predicted_covariance.h"

#include <Eigen/Cholesky>
#include <array>

#include "rigcal/calib/lens_model.h"
#include "rigcal/calib/rig_reprojection_cost.h"

namespace rigcal {

namespace {

using RowMat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

}  // namespace

Eigen::MatrixXd added_information(const RigProblem& problem, const RigSolveOptions& options, const RigState& state,
                                  const RigCovariance& covariance, const PlannedSet& set) {
  const Eigen::Index dim = covariance.information.rows();
  const Eigen::MatrixXd lens_basis = lens_model_basis(options.lens);
  const std::array<double, 6> board = pose_to_params(set.board);
  // Stacked Jacobians of all the set's corners: G (global, tangent columns) and B (its board pose).
  std::vector<Eigen::MatrixXd> G_rows, B_rows;
  Eigen::Index rows_total = 0;
  for (const auto& [camera, ids] : set.views) {
    if (camera < 0 || camera >= static_cast<int>(problem.cameras.size()) || ids.empty()) continue;
    const RigCamera& cam = problem.cameras[static_cast<std::size_t>(camera)];
    const CameraIntrinsics& intr = state.intrinsics[static_cast<std::size_t>(camera)];
    const bool cam_block = !set.intrinsic && camera != problem.master;
    const bool glass =
        !set.intrinsic && options.model_refraction && cam.side == Side::kBack && problem.glass.thickness_mm > 0;
    // An intrinsic view is direct; its side only says where the camera must stay (rig_calibration.cc).
    const Side side = set.intrinsic ? (set.board.inverse().t.z() < 0 ? Side::kFront : Side::kBack) : cam.side;
    const std::array<double, 6> camera_pose = pose_to_params(state.camera_from_master[static_cast<std::size_t>(camera)]);
    std::vector<const double*> params;
    std::vector<int> sizes;
    if (options.refine_intrinsics) {
      params.push_back(intr.p.data());
      sizes.push_back(kNumIntrinsics);
    }
    params.push_back(board.data());
    sizes.push_back(6);
    if (cam_block) {
      params.push_back(camera_pose.data());
      sizes.push_back(6);
    }
    if (glass) {
      params.push_back(&state.index);
      params.push_back(&state.thickness_mm);
      sizes.push_back(1);
      sizes.push_back(1);
    }
    // One corner at a time, so that a corner that does not project drops alone.
    for (int id : ids) {
      const RigReprojectionCost cost(options.refine_intrinsics, cam_block, glass, {problem.board.corner(id)},
                                     {Eigen::Vector2d::Zero()}, side, intr.p);
      std::vector<RowMat> jac(sizes.size());
      std::vector<double*> jac_ptr(sizes.size());
      for (std::size_t b = 0; b < sizes.size(); ++b) {
        jac[b].resize(2, sizes[b]);
        jac_ptr[b] = jac[b].data();
      }
      Eigen::Vector2d residual;
      if (!cost.Evaluate(params.data(), residual.data(), jac_ptr.data()) || !residual.allFinite()) continue;
      Eigen::MatrixXd G = Eigen::MatrixXd::Zero(2, dim);
      std::size_t b = 0;
      if (options.refine_intrinsics) {
        const int col = covariance.intrinsics_tangent[static_cast<std::size_t>(camera)];
        if (col >= 0) G.middleCols(col, lens_basis.cols()) = jac[b] * lens_basis;
        ++b;
      }
      const Eigen::MatrixXd B = jac[b++];
      if (cam_block) {
        const int col = covariance.camera_tangent[static_cast<std::size_t>(camera)];
        if (col >= 0) G.middleCols(col, 6) = jac[b];
        ++b;
      }
      if (glass) {
        if (covariance.index_tangent >= 0) G.col(covariance.index_tangent) = jac[b];
        if (covariance.thickness_tangent >= 0) G.col(covariance.thickness_tangent) = jac[b + 1];
      }
      G_rows.push_back(std::move(G));
      B_rows.push_back(B);
      rows_total += 2;
    }
  }
  Eigen::MatrixXd G(rows_total, dim), B(rows_total, 6);
  Eigen::Index at = 0;
  for (std::size_t k = 0; k < G_rows.size(); ++k, at += 2) {
    G.middleRows(at, 2) = G_rows[k];
    B.middleRows(at, 2) = B_rows[k];
  }
  const Eigen::MatrixXd GtG = G.transpose() * G;
  if (rows_total < 6) return Eigen::MatrixXd::Zero(dim, dim);  // too few corners to fix its own pose
  const Eigen::LDLT<Eigen::MatrixXd> BtB(B.transpose() * B);
  if (BtB.info() != Eigen::Success) return Eigen::MatrixXd::Zero(dim, dim);
  const Eigen::MatrixXd BtG = B.transpose() * G;
  return GtG - BtG.transpose() * BtB.solve(BtG);
}

RigCovariance predicted_covariance(const RigCovariance& current, const Eigen::MatrixXd& added) {
  RigCovariance out = current;
  if (current.information.size() == 0 || added.rows() != current.information.rows()) {
    out.valid = false;
    return out;
  }
  out.information = current.information + added;
  bool regular = false;
  const Eigen::MatrixXd inv = symmetric_inverse(out.information, &regular);
  out.matrix = (current.noise_px * current.noise_px) *
               (current.tangent_to_layout * inv * current.tangent_to_layout.transpose());
  out.valid = regular && out.matrix.allFinite();
  return out;
}

}  // namespace rigcal
