#include "rigcal/calib/guidance/predicted_covariance.h"

#include <Eigen/Cholesky>
#include <array>

#include "rigcal/calib/geometry/lens_model.h"
#include "rigcal/calib/solve/closed_form_reprojection_cost.h"

namespace rigcal {

namespace {

using RowMat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

}  // namespace

Eigen::MatrixXd added_information(const RigProblem& problem, const RigSolveOptions& options,
                                  const RigState& state, const RigCovariance& covariance,
                                  const PlannedSet& set) {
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
    const bool glass = !set.intrinsic && options.model_refraction && cam.side == Side::kBack &&
                       problem.glass.thickness_mm > 0;
    // An intrinsic view is direct; its side only says where the camera must stay (rig_calibration.cc).
    const Side side = set.intrinsic ? (set.board.inverse().t.z() < 0 ? Side::kFront : Side::kBack) : cam.side;
    const std::array<double, 6> camera_pose =
        pose_to_params(state.camera_from_master[static_cast<std::size_t>(camera)]);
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
    // The view's corners in one block; when one of them does not project the block fails, and
    // the corners go one at a time so that only that one drops.
    auto add_corners = [&](const std::vector<int>& corner_ids) {
      std::vector<Eigen::Vector3d> points;
      for (int id : corner_ids) points.push_back(problem.board.corner(id));
      const Eigen::Index rows = 2 * static_cast<Eigen::Index>(points.size());
      const ClosedFormReprojectionCost cost(
          options.refine_intrinsics, cam_block, glass, std::move(points),
          std::vector<Eigen::Vector2d>(corner_ids.size(), Eigen::Vector2d::Zero()), side, intr.p);
      std::vector<RowMat> jac(sizes.size());
      std::vector<double*> jac_ptr(sizes.size());
      for (std::size_t b = 0; b < sizes.size(); ++b) {
        jac[b].resize(rows, sizes[b]);
        jac_ptr[b] = jac[b].data();
      }
      Eigen::VectorXd residual(rows);
      if (!cost.Evaluate(params.data(), residual.data(), jac_ptr.data()) || !residual.allFinite())
        return false;
      Eigen::MatrixXd G = Eigen::MatrixXd::Zero(rows, dim);
      std::size_t b = 0;
      if (options.refine_intrinsics) {
        const int col = covariance.intrinsics_tangent[static_cast<std::size_t>(camera)];
        if (col >= 0) G.middleCols(col, lens_basis.cols()) = jac[b] * lens_basis;
        ++b;
      }
      Eigen::MatrixXd B = jac[b++];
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
      B_rows.push_back(std::move(B));
      rows_total += rows;
      return true;
    };
    if (!add_corners(ids)) {
      for (int id : ids) add_corners({id});
    }
  }
  Eigen::MatrixXd G(rows_total, dim), B(rows_total, 6);
  Eigen::Index at = 0;
  for (std::size_t k = 0; k < G_rows.size(); ++k) {
    G.middleRows(at, G_rows[k].rows()) = G_rows[k];
    B.middleRows(at, B_rows[k].rows()) = B_rows[k];
    at += G_rows[k].rows();
  }
  if (rows_total < 6) return Eigen::MatrixXd::Zero(dim, dim);  // too few corners to fix its own pose
  Eigen::MatrixXd GtG = Eigen::MatrixXd::Zero(dim, dim);
  GtG.selfadjointView<Eigen::Lower>().rankUpdate(G.transpose());
  GtG = GtG.selfadjointView<Eigen::Lower>();
  const Eigen::LDLT<Eigen::MatrixXd> BtB(B.transpose() * B);
  if (BtB.info() != Eigen::Success) return Eigen::MatrixXd::Zero(dim, dim);
  const Eigen::MatrixXd BtG = B.transpose() * G;
  return GtG - BtG.transpose() * BtB.solve(BtG);
}

double normalised_trace(const RigCovariance& reference, const RigCovariance& covariance,
                        const std::vector<int>& rows) {
  const Eigen::Index n = reference.matrix.rows();
  if (covariance.matrix.rows() != n) return 0;
  double sum = 0;
  auto term = [&](Eigen::Index i) {
    const double r = reference.matrix(i, i);
    if (r > 0) sum += covariance.matrix(i, i) / r;
  };
  if (rows.empty()) {
    for (Eigen::Index i = 0; i < n; ++i) term(i);
  } else {
    for (int i : rows) term(i);
  }
  return sum;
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
