#pragma once
// K-fold validation of a rig solve on data the fit never saw (docs/method.md, "Validation"): the
// check a user has on real data, where no truth exists. The global sets are split into K folds
// (and, when the intrinsics are estimated, each camera's intrinsic sets too); the problem is
// solved K times, each time without one fold, warm-started from the full fit. Per camera:
//   - the reprojection RMS of the held-out global sets (their board poses fitted with the fold's
//     rig fixed) against the full fit's in-sample RMS: far above it, the model does not predict
//     new views;
//   - the delete-a-group jackknife spread of the K pose estimates against the full fit's 1 sigma:
//     near 1 the reported sigma can be trusted; far above 1 the model misses something (glass not
//     flat, board not flat, refraction index wrong).
//
// Typical use:
//   const RigSolution full = calibrate_rig(problem, options);
//   const CrossValidation v = cross_validate(problem, options, full, 10);

#include <Eigen/Core>
#include <functional>
#include <string>
#include <vector>

#include "rigcal/calib/solve/rig_calibration.h"

namespace rigcal {

struct CameraValidation {
  ResidualStats in_sample;  // the full fit's, over the global sets
  ResidualStats held_out;   // every held-out global-set corner, each at its fold's rig
  // The camera pose's spread over the folds: sqrt(trace(Sigma^-1 V) / 6) with V the jackknife
  // covariance (K-1)/K sum_f (p_f - p_mean)(p_f - p_mean)^T of the pose parameters [angle-axis,
  // t] and Sigma the full fit's covariance of them. 0 for the master (its pose is the frame).
  double spread_ratio = 0;
  // Per component: the jackknife 1 sigma (sqrt of V's diagonal) and the full fit's.
  Eigen::Vector3d rotation_spread_deg = Eigen::Vector3d::Zero();
  Eigen::Vector3d rotation_sigma_deg = Eigen::Vector3d::Zero();
  Eigen::Vector3d t_spread_mm = Eigen::Vector3d::Zero();
  Eigen::Vector3d t_sigma_mm = Eigen::Vector3d::Zero();
  std::vector<Pose> fold_poses;  // camera_from_master of every fold's fit
};

struct CrossValidation {
  int folds = 0;
  // The ratios' degrees of freedom, 6 (K - 1): with the right model and Gaussian corner noise,
  // spread_ratio^2 follows chi2(dof) / dof to first order.
  int spread_dof = 0;
  std::vector<std::vector<int>> held_out_sets;  // per fold, the global set ids it left out
  // Per fold: its rig (cameras, intrinsics, glass) with the held-out sets' board poses fitted at
  // it, set_ids = held_out_sets[f]: what the held-out 3D acceptance test measures with.
  std::vector<RigState> fold_states;
  std::vector<CameraValidation> cameras;  // parallel to RigProblem::cameras
  ResidualStats in_sample;                // over every camera
  ResidualStats held_out;
  int iterations = 0;  // LM iterations of the K fold fits together
};

// Throws RigCalibrationError: kInvalidInput when folds < 2, there are fewer global sets than
// folds or `full` has no valid covariance; a fold's own error (e.g. too few views of a camera
// without the fold's sets), its message prefixed with the fold and its sets. `progress` is called
// after every fold with (done, folds).
CrossValidation cross_validate(const RigProblem& problem, const RigSolveOptions& options,
                               const RigSolution& full, int folds,
                               const std::function<void(int, int)>& progress = {});

// The board pose of every set of `problem` fitted to its corners with everything else (cameras,
// intrinsics, glass) held at `rig`'s; `start` gives the sets' ids and starting poses. Sets of
// `problem` that `start` lacks are left out.
RigState fit_board_poses(const RigProblem& problem, const RigSolveOptions& options, const RigState& start);

}  // namespace rigcal
