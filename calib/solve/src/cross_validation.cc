#include "rigcal/calib/solve/cross_validation.h"

#include <ceres/ceres.h>

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <map>
#include <memory>

#include "rigcal/calib/formats/string_join.h"
#include "rigcal/calib/solve/closed_form_reprojection_cost.h"

namespace rigcal {

namespace {

// The observation without the corners `outlier` marks (the full fit's outliers stay out of every
// fold, so that each fold sees the full fit's data less its own sets).
RigObservation without_outliers(const RigObservation& obs, const std::vector<bool>* outlier) {
  if (!outlier) return obs;
  RigObservation out;
  out.set = obs.set;
  out.camera = obs.camera;
  for (std::size_t k = 0; k < obs.ids.size(); ++k) {
    if (k < outlier->size() && (*outlier)[k]) continue;
    out.ids.push_back(obs.ids[k]);
    out.pixels.push_back(obs.pixels[k]);
  }
  return out;
}

Eigen::Matrix<double, 6, 1> pose_vector(const Pose& p) {
  const std::array<double, 6> v = pose_to_params(p);
  return Eigen::Map<const Eigen::Matrix<double, 6, 1>>(v.data());
}

}  // namespace

RigState fit_board_poses(const RigProblem& problem, const RigSolveOptions& options, const RigState& start) {
  RigState out = start;
  std::unique_ptr<ceres::LossFunction> loss;
  if (options.loss == RobustLossKind::kHuber)
    loss = std::make_unique<ceres::HuberLoss>(options.loss_scale_px);
  if (options.loss == RobustLossKind::kCauchy)
    loss = std::make_unique<ceres::CauchyLoss>(options.loss_scale_px);
  std::map<int, std::vector<const RigObservation*>> by_set;
  for (const RigObservation& obs : problem.observations) by_set[obs.set].push_back(&obs);
  for (const auto& [set, observations] : by_set) {
    const int sp = out.set_position(set);
    if (sp < 0) continue;
    std::array<double, 6> board = pose_to_params(out.master_from_board[sp]);
    std::vector<std::array<double, 6>> cameras;
    for (const Pose& p : out.camera_from_master) cameras.push_back(pose_to_params(p));
    double n = out.index, d = out.thickness_mm;
    ceres::Problem::Options popts;
    popts.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem ceres_problem(popts);
    for (const RigObservation* obs : observations) {
      const int k = obs->camera;
      const bool glass = options.model_refraction && problem.cameras[k].side == Side::kBack &&
                         problem.glass.thickness_mm > 0;
      const bool cam_block = k != problem.master;
      std::vector<double*> blocks{board.data()};
      if (cam_block) blocks.push_back(cameras[k].data());
      if (glass) {
        blocks.push_back(&n);
        blocks.push_back(&d);
      }
      std::vector<Eigen::Vector3d> points;
      std::vector<Eigen::Vector2d> pixels;
      auto add = [&] {
        if (points.empty()) return;
        ceres_problem.AddResidualBlock(
            new ClosedFormReprojectionCost(false, cam_block, glass, std::move(points), std::move(pixels),
                                           problem.cameras[k].side, out.intrinsics[k].p),
            loss.get(), blocks);
        points.clear();
        pixels.clear();
      };
      for (std::size_t c = 0; c < obs->ids.size(); ++c) {
        points.push_back(problem.board.corner(obs->ids[c]));
        pixels.push_back(obs->pixels[c]);
        if (loss) add();
      }
      add();
      for (std::size_t b = 1; b < blocks.size(); ++b) ceres_problem.SetParameterBlockConstant(blocks[b]);
    }
    if (!ceres_problem.HasParameterBlock(board.data())) continue;
    ceres::Solver::Options sopts;
    sopts.linear_solver_type = ceres::DENSE_QR;
    sopts.max_num_iterations = options.max_iterations;
    sopts.function_tolerance = options.function_tolerance;
    sopts.parameter_tolerance = options.parameter_tolerance;
    sopts.gradient_tolerance = options.gradient_tolerance;
    sopts.logging_type = ceres::SILENT;
    ceres::Solver::Summary summary;
    ceres::Solve(sopts, &ceres_problem, &summary);
    out.master_from_board[sp] = params_to_pose(board.data());
  }
  return out;
}

namespace {

void check_validation_input(const RigSolution& full, int folds) {
  const std::vector<int>& set_ids = full.state.set_ids;
  if (folds < 2 || static_cast<int>(set_ids.size()) < folds) {
    throw RigCalibrationError(
        RigErrorKind::kInvalidInput,
        "validation needs 2 or more folds and at least one global set per fold: " + std::to_string(folds) +
            " folds for " + std::to_string(set_ids.size()) + " global sets");
  }
  if (!full.covariance.valid) {
    throw RigCalibrationError(
        RigErrorKind::kInvalidInput,
        "validation compares the fold fits with the full fit's 1 sigma, and the full fit's "
        "covariance is not valid (the geometry does not determine every parameter)");
  }
}

// Interleaved folds: set position p goes to fold p % K, so every fold spans the session.
int fold_of_set(const RigSolution& full, int set, int folds) { return full.state.set_position(set) % folds; }

// The fold of each intrinsic observation, -1 for none (in every fold's training data). Each camera's
// intrinsic sets are split too when they inform the estimate: the jackknife's spread covers only the
// data that is split, so unsplit intrinsic sets would leave their share of the 1 sigma out of it.
std::vector<int> intrinsic_folds(const RigProblem& problem, const RigSolveOptions& options, int folds) {
  std::vector<int> fold(problem.intrinsic_observations.size(), -1);
  if (!options.refine_intrinsics) return fold;
  for (int k = 0; k < static_cast<int>(problem.cameras.size()); ++k) {
    std::vector<std::pair<int, std::size_t>> mine;
    for (std::size_t o = 0; o < problem.intrinsic_observations.size(); ++o) {
      if (problem.intrinsic_observations[o].camera == k)
        mine.emplace_back(problem.intrinsic_observations[o].set, o);
    }
    std::sort(mine.begin(), mine.end());
    for (std::size_t r = 0; r < mine.size(); ++r) fold[mine[r].second] = static_cast<int>(r) % folds;
  }
  return fold;
}

// One fold: the data it trains on (the full fit's start less the held-out sets) and the data held out.
struct FoldSplit {
  RigProblem train, test;
  RigState start;
};

FoldSplit split_fold(const RigProblem& problem, const RigSolution& full,
                     const std::vector<int>& intrinsic_fold, int f, int folds) {
  FoldSplit split{problem, problem, full.state};
  split.train.observations.clear();
  split.train.intrinsic_observations.clear();
  split.test.observations.clear();
  split.test.intrinsic_observations.clear();
  RigState& start = split.start;
  start.set_ids.clear();
  start.master_from_board.clear();
  start.intrinsic_camera_from_board.clear();
  const std::vector<int>& set_ids = full.state.set_ids;
  for (std::size_t s = 0; s < set_ids.size(); ++s) {
    if (fold_of_set(full, set_ids[s], folds) == f) continue;
    start.set_ids.push_back(set_ids[s]);
    start.master_from_board.push_back(full.state.master_from_board[s]);
  }
  for (std::size_t o = 0; o < problem.observations.size(); ++o) {
    const RigObservation& obs = problem.observations[o];
    if (full.state.set_position(obs.set) < 0) continue;
    const std::vector<bool>* outlier = o < full.residuals.size() ? &full.residuals[o].outlier : nullptr;
    (fold_of_set(full, obs.set, folds) == f ? split.test : split.train)
        .observations.push_back(without_outliers(obs, outlier));
  }
  for (std::size_t o = 0; o < problem.intrinsic_observations.size(); ++o) {
    if (intrinsic_fold[o] == f) continue;
    const std::vector<bool>* outlier =
        o < full.intrinsic_residuals.size() ? &full.intrinsic_residuals[o].outlier : nullptr;
    split.train.intrinsic_observations.push_back(
        without_outliers(problem.intrinsic_observations[o], outlier));
    if (o < full.state.intrinsic_camera_from_board.size()) {
      start.intrinsic_camera_from_board.push_back(full.state.intrinsic_camera_from_board[o]);
    }
  }
  return split;
}

// The fold's calibration; its failure names the fold and the sets it leaves out.
RigSolution fit_fold(const FoldSplit& split, const RigSolveOptions& fold_options, int f, int folds,
                     const std::vector<int>& held_out) {
  try {
    return calibrate_rig(split.train, fold_options, split.start);
  } catch (const RigCalibrationError& e) {
    throw RigCalibrationError(e.kind(),
                              "validation fold " + std::to_string(f + 1) + " of " + std::to_string(folds) +
                                  " (without sets " + join(held_out) + "): " + e.what(),
                              e.cameras());
  }
}

// The held-out sets' residual norms at the fold's rig, per camera and all together: their board
// poses (the only parameters fitted) start where the full fit put them. Returns the fold's rig with
// those poses.
RigState add_held_out_residuals(const FoldSplit& split, const RigState& fold_rig,
                                const std::vector<int>& held_out, const RigSolution& full,
                                const RigSolveOptions& options, std::vector<std::vector<double>>* per_camera,
                                std::vector<double>* all) {
  RigState rig = fold_rig;
  rig.set_ids = held_out;
  rig.master_from_board.clear();
  for (int set : rig.set_ids)
    rig.master_from_board.push_back(full.state.master_from_board[full.state.set_position(set)]);
  rig = fit_board_poses(split.test, options, rig);
  for (const ObservationResiduals& r : rig_residuals(split.test, rig, options.model_refraction)) {
    for (std::size_t c = 0; c < r.after.size(); ++c) {
      if (!r.projected[c]) continue;
      (*per_camera)[r.camera].push_back(r.after[c].norm());
      all->push_back(r.after[c].norm());
    }
  }
  return rig;
}

// The spread of the fold fits' pose of a camera against the full fit's 1 sigma of it.
void compare_spread_with_sigma(const Pose& full_pose, const Eigen::Matrix<double, 6, 6>& sigma, int folds,
                               CameraValidation* v) {
  // Jackknife: a fold holds (K-1)/K of the data, so its estimate scatters by K/(K-1) of the full
  // fit's covariance, and two folds share (K-2)/K of it; sum_f (p_f - mean)(..)^T then averages
  // K/(K-1) Sigma, and V = (K-1)/K of it averages Sigma (docs/method.md, "Validation").
  const Eigen::Matrix<double, 6, 1> ref = pose_vector(full_pose);
  Eigen::Matrix<double, 6, 1> mean = Eigen::Matrix<double, 6, 1>::Zero();
  std::vector<Eigen::Matrix<double, 6, 1>> p;
  for (const Pose& pose : v->fold_poses) {
    p.push_back(pose_vector(pose) - ref);
    mean += p.back();
  }
  mean /= folds;
  Eigen::Matrix<double, 6, 6> V = Eigen::Matrix<double, 6, 6>::Zero();
  for (const auto& x : p) V += (x - mean) * (x - mean).transpose();
  V *= static_cast<double>(folds - 1) / folds;
  const Eigen::LDLT<Eigen::Matrix<double, 6, 6>> ldlt(sigma);
  v->spread_ratio = std::sqrt(std::max(0.0, (ldlt.solve(V)).trace() / 6));
  const Eigen::Matrix<double, 6, 1> spread = V.diagonal().cwiseMax(0).cwiseSqrt();
  const Eigen::Matrix<double, 6, 1> sd = sigma.diagonal().cwiseMax(0).cwiseSqrt();
  v->rotation_spread_deg = spread.head<3>() * 180 / M_PI;
  v->rotation_sigma_deg = sd.head<3>() * 180 / M_PI;
  v->t_spread_mm = spread.tail<3>();
  v->t_sigma_mm = sd.tail<3>();
}

}  // namespace

CrossValidation cross_validate(const RigProblem& problem, const RigSolveOptions& options,
                               const RigSolution& full, int folds,
                               const std::function<void(int, int)>& progress) {
  check_validation_input(full, folds);
  const int num_cameras = static_cast<int>(problem.cameras.size());
  const std::vector<int> intrinsic_fold = intrinsic_folds(problem, options, folds);

  RigSolveOptions fold_options = options;
  fold_options.compute_covariance = false;
  fold_options.outlier_sigmas = 0;  // the full fit's outliers are left out instead
  fold_options.progress = nullptr;

  CrossValidation out;
  out.folds = folds;
  out.spread_dof = 6 * (folds - 1);
  out.held_out_sets.resize(folds);
  for (int set : full.state.set_ids) out.held_out_sets[fold_of_set(full, set, folds)].push_back(set);
  out.cameras.resize(num_cameras);
  std::vector<std::vector<double>> held_out_norms(num_cameras);
  std::vector<double> all_held_out;

  for (int f = 0; f < folds; ++f) {
    const FoldSplit split = split_fold(problem, full, intrinsic_fold, f, folds);
    const RigSolution fit = fit_fold(split, fold_options, f, folds, out.held_out_sets[f]);
    out.iterations += fit.iterations;
    for (int k = 0; k < num_cameras; ++k)
      out.cameras[k].fold_poses.push_back(fit.state.camera_from_master[k]);
    out.fold_states.push_back(add_held_out_residuals(split, fit.state, out.held_out_sets[f], full, options,
                                                     &held_out_norms, &all_held_out));
    if (progress) progress(f + 1, folds);
  }

  out.in_sample = full.overall;
  out.held_out = residual_stats(all_held_out);
  for (int k = 0; k < num_cameras; ++k) {
    CameraValidation& v = out.cameras[k];
    v.in_sample = k < static_cast<int>(full.per_camera.size()) ? full.per_camera[k] : ResidualStats{};
    v.held_out = residual_stats(held_out_norms[k]);
    const Eigen::Matrix<double, 6, 6> sigma = full.covariance.camera_pose(k);
    if (k == problem.master || sigma.isZero()) continue;
    compare_spread_with_sigma(full.state.camera_from_master[k], sigma, folds, &v);
  }
  return out;
}

}  // namespace rigcal
