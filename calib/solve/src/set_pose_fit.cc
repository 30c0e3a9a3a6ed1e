#include "rigcal/calib/solve/set_pose_fit.h"

#include <Eigen/Cholesky>
#include <array>
#include <cmath>
#include <memory>

#include "rigcal/calib/solve/closed_form_reprojection_cost.h"
#include "rigcal/calib/solve/view_error_field.h"

namespace rigcal {
namespace {

// One view of the fit: its error term and where its camera's pose comes from.
struct FitView {
  std::unique_ptr<ClosedFormReprojectionCost> cost;
  int rows = 0;
  bool camera_block = false;
  bool free_camera = false;
  bool glass = false;
  std::array<double, 6> camera{};  // the fixed pose of another camera
  Eigen::MatrixXd field;  // B_v of view_error_field.h (with a free camera only, whose covariance uses it)
};

// The fit's normal equations at params = [board (6), free camera (6)], or its cost alone.
struct Normal {
  bool ok = true;
  double cost = 0;  // 1/2 sum of squared residuals
  Eigen::MatrixXd H;
  Eigen::VectorXd g;
  Eigen::MatrixXd M;  // sum_v J_v^T B_v B_v^T J_v: what the views' error fields weigh
};

Normal evaluate(std::vector<FitView>& views, const Eigen::VectorXd& params, double n, double d,
                bool derivatives) {
  const Eigen::Index size = params.size();
  Normal out;
  out.H = Eigen::MatrixXd::Zero(size, size);
  out.g = Eigen::VectorXd::Zero(size);
  out.M = Eigen::MatrixXd::Zero(size, size);
  using RowMat = Eigen::Matrix<double, Eigen::Dynamic, 6, Eigen::RowMajor>;
  for (FitView& v : views) {
    std::vector<const double*> blocks{params.data()};
    if (v.camera_block) blocks.push_back(v.free_camera ? params.data() + 6 : v.camera.data());
    if (v.glass) {
      blocks.push_back(&n);
      blocks.push_back(&d);
    }
    Eigen::VectorXd r(v.rows);
    RowMat J_board(v.rows, 6), J_camera(v.rows, 6);
    std::vector<double*> jac(blocks.size(), nullptr);
    if (derivatives) {
      jac[0] = J_board.data();
      if (v.free_camera) jac[1] = J_camera.data();
    }
    if (!v.cost->Evaluate(blocks.data(), r.data(), derivatives ? jac.data() : nullptr)) {
      out.ok = false;
      return out;
    }
    out.cost += 0.5 * r.squaredNorm();
    if (!derivatives) continue;
    Eigen::MatrixXd J = Eigen::MatrixXd::Zero(v.rows, size);
    J.leftCols(6) = J_board;
    if (v.free_camera) J.rightCols(6) = J_camera;
    out.H += J.transpose() * J;
    out.g += J.transpose() * r;
    if (v.field.size() == 0) continue;
    const Eigen::MatrixXd G = v.field.transpose() * J;
    out.M += G.transpose() * G;
  }
  return out;
}

}  // namespace

SetPoseFit fit_set_pose(const RigProblem& problem, const RigState& state, bool model_refraction,
                        const std::vector<int>& views, int free_camera,
                        const std::vector<std::vector<bool>>& skip) {
  SetPoseFit fit;
  if (views.empty()) return fit;
  const int sp = state.set_position(problem.observations[static_cast<std::size_t>(views[0])].set);
  if (sp < 0) return fit;
  fit.master_from_board = state.master_from_board[sp];
  if (free_camera >= 0) fit.camera_from_master = state.camera_from_master[free_camera];

  std::vector<FitView> terms;
  bool free_camera_seen = false;
  for (int o : views) {
    const RigObservation& obs = problem.observations[static_cast<std::size_t>(o)];
    std::vector<Eigen::Vector3d> points;
    std::vector<Eigen::Vector2d> pixels;
    for (std::size_t k = 0; k < obs.ids.size(); ++k) {
      if (!skip.empty() && skip[static_cast<std::size_t>(o)][k]) continue;
      points.push_back(problem.board.corner(obs.ids[k]));
      pixels.push_back(obs.pixels[k]);
    }
    if (points.empty()) continue;
    FitView v;
    v.rows = 2 * static_cast<int>(points.size());
    if (free_camera >= 0) v.field = view_field_basis(pixels);
    fit.corners += static_cast<int>(points.size());
    v.camera_block = obs.camera != problem.master;
    v.free_camera = v.camera_block && obs.camera == free_camera;
    free_camera_seen = free_camera_seen || v.free_camera;
    v.glass = sees_through_glass(problem, obs.camera, model_refraction);
    if (v.camera_block && !v.free_camera) v.camera = pose_to_params(state.camera_from_master[obs.camera]);
    v.cost = std::make_unique<ClosedFormReprojectionCost>(false, v.camera_block, v.glass, std::move(points),
                                                          std::move(pixels), problem.cameras[obs.camera].side,
                                                          state.intrinsics[obs.camera].p);
    terms.push_back(std::move(v));
  }
  if (fit.corners == 0 || (free_camera >= 0 && !free_camera_seen)) return fit;

  // Levenberg-Marquardt from the state, which is close: a few steps. Ceres would spend more on
  // setting up each of these small problems than on solving them.
  const Eigen::Index size = free_camera >= 0 ? 12 : 6;
  Eigen::VectorXd params(size);
  const std::array<double, 6> board = pose_to_params(state.master_from_board[sp]);
  std::copy(board.begin(), board.end(), params.data());
  if (free_camera >= 0) {
    const std::array<double, 6> camera = pose_to_params(state.camera_from_master[free_camera]);
    std::copy(camera.begin(), camera.end(), params.data() + 6);
  }
  const double n = state.index, d = state.thickness_mm;
  Normal at = evaluate(terms, params, n, d, true);
  if (!at.ok) return fit;
  double lambda = 1e-6;
  for (int iteration = 0; iteration < 20; ++iteration) {
    Eigen::MatrixXd A = at.H;
    A.diagonal() += lambda * at.H.diagonal().cwiseMax(1e-12);
    const Eigen::VectorXd step = -A.ldlt().solve(at.g);
    if (!step.allFinite()) return fit;
    const Eigen::VectorXd next = params + step;
    const Normal trial = evaluate(terms, next, n, d, false);
    if (trial.ok && trial.cost <= at.cost) {
      const bool converged = at.cost - trial.cost <= 1e-10 * at.cost || step.norm() < 1e-10;
      params = next;
      at = evaluate(terms, params, n, d, true);
      if (!at.ok) return fit;
      lambda = std::max(lambda / 10, 1e-12);
      if (converged) break;
    } else {
      lambda *= 10;
      if (lambda > 1e8) break;
    }
  }

  const Eigen::MatrixXd& H = at.H;
  const Eigen::LLT<Eigen::MatrixXd> Hbb(H.topLeftCorner(6, 6));
  if (Hbb.info() != Eigen::Success) return fit;
  if (free_camera >= 0) {
    const Eigen::Matrix<double, 6, 6> S =
        H.bottomRightCorner(6, 6) - H.bottomLeftCorner(6, 6) * Hbb.solve(H.topRightCorner(6, 6));
    const Eigen::LLT<Eigen::Matrix<double, 6, 6>> Sc(S);
    if (Sc.info() != Eigen::Success) return fit;
    fit.camera_covariance = Sc.solve(Eigen::Matrix<double, 6, 6>::Identity());
    const Eigen::LDLT<Eigen::MatrixXd> Hf(H);
    const Eigen::MatrixXd H_inv = Hf.solve(Eigen::MatrixXd::Identity(size, size));
    fit.camera_covariance_field = (H_inv * at.M * H_inv).bottomRightCorner(6, 6);
    fit.camera_from_master = params_to_pose(params.data() + 6);
  }
  fit.master_from_board = params_to_pose(params.data());
  fit.rms_px = std::sqrt(2 * at.cost / fit.corners);
  fit.ok = true;
  return fit;
}

}  // namespace rigcal
