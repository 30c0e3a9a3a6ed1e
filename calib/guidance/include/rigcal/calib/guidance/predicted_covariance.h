#pragma once
// The covariance predicted after adding one more set to a solved rig (docs/guidance.md,
// "Prediction"), without an image and without solving again. The new set brings its own board
// pose b and residuals r(theta, b) whose Jacobians at the current solution are G (global
// parameters theta, in the solve's tangent space) and B (b). Eliminating b as the solve eliminates
// every board pose (its Schur complement) gives the information the set adds,
//   dH = G^T G - G^T B (B^T B)^-1 B^T G,
// and, at the current pixel noise sigma, the predicted covariance
//   Sigma' = sigma^2 T (H + dH)^-1 T^T
// (H and T from RigCovariance). First order: it holds while the solution moves little, which a
// set added to an already solved rig does.

#include <Eigen/Core>
#include <utility>
#include <vector>

#include "rigcal/calib/geometry/pose.h"
#include "rigcal/calib/solve/rig_calibration.h"

namespace rigcal {

// One set that could be added: a global set (board pose in the master frame, seen by some
// cameras) or an intrinsic set of one camera (board pose relative to that camera).
struct PlannedSet {
  bool intrinsic = false;
  Pose board;  // global: board -> master; intrinsic: board -> camera
  // Per camera that would see it: the board corner ids it would find. Intrinsic: one entry.
  std::vector<std::pair<int, std::vector<int>>> views;
};

// dH of the set at `state` (layout of covariance.information). Corners that do not project at the
// state are left out. The views use the solve's conventions: refraction for a back camera with
// glass (options.model_refraction), intrinsics rows only with options.refine_intrinsics.
Eigen::MatrixXd added_information(const RigProblem& problem, const RigSolveOptions& options,
                                  const RigState& state, const RigCovariance& covariance,
                                  const PlannedSet& set);

// The covariance after adding dH (same layout, names and noise as `current`); invalid when
// `current` carries no normal equations.
RigCovariance predicted_covariance(const RigCovariance& current, const Eigen::MatrixXd& added_information);

// The trace of `covariance` with every parameter in units of its 1 sigma in `reference` (same
// layout): sum_i covariance_ii / reference_ii over the parameters reference estimates (variance
// > 0), or over `rows` when given. reference itself scores its number of estimated parameters, a
// set that halves every variance half that; no unit (mm, rad, px, n) dominates.
double normalised_trace(const RigCovariance& reference, const RigCovariance& covariance,
                        const std::vector<int>& rows = {});

}  // namespace rigcal
