#pragma once
// The refractive global calibration of a rig (the paper's section 3, docs/method.md): given each
// camera's intrinsics (fixed, or a start when they are estimated) and the board corners every
// camera saw in every global set, estimate
//   - each non-master camera's pose relative to the master (X_cam = R X_master + t),
//   - the board's pose in every set (X_master = R X_board + t),
//   - the glass's refractive index n (and its thickness d when asked),
//   - with refine_intrinsics, every camera's intrinsics (its lens model's free ones) from all its
//     views: the global sets (through the refraction for a back camera) and its intrinsic sets,
//     each of which adds one board pose relative to the camera (the joint problem),
// by minimising the reprojection error of eq. (14) with the exact refractive projection
// (refractive_projection.h), starting from the PnP initialisation of rig_initialization.h.
// Afterwards: residual statistics (eqs 15-16), outliers, the 1 sigma of every estimated parameter
// and the covariance of the global parameters (the board poses eliminated by their Schur
// complement), plus, when fixed intrinsics come with a covariance, what their uncertainty adds
// (first order).
//
// Typical use:
//   RigProblem problem = ...;                        // cameras, board, glass, observations
//   RigSolution s = calibrate_rig(problem, RigSolveOptions{});   // throws RigCalibrationError
//
// For an uncertainty prediction at a known truth (Cramer-Rao-like): pass the truth as `start`,
// options.max_iterations = 0 and options.noise_px = the pixel noise; RigSolution::covariance then
// holds the covariance of the estimate that noise would give.

#include <Eigen/Core>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "rigcal/calib/formats/calibration_file.h"
#include "rigcal/calib/formats/rig_config.h"
#include "rigcal/calib/geometry/camera_model.h"
#include "rigcal/calib/geometry/lens_model.h"
#include "rigcal/calib/geometry/pose.h"
#include "rigcal/calib/solve/camera_move_detection.h"
#include "rigcal/calib/solve/rig_problem.h"
#include "rigcal/calib/solve/view_consistency.h"

namespace rigcal {

struct SolveProgress {
  int round = 0;  // 0: first solve; 1, 2, ...: re-solves after removing outliers
  int iteration = 0;
  double cost = 0;    // 1/2 sum of squared residuals (px^2)
  double rms_px = 0;  // sqrt(2 cost / number of corners)
  double step_norm = 0;
};

struct RigSolveOptions {
  // Beyond the paper: every camera's intrinsics are parameters of the solve, from all its views
  // (the joint problem). Which of the 10 are free is `lens`.
  bool refine_intrinsics = false;
  LensModel lens;
  bool model_refraction = true;  // false: every camera projects directly (a plain pinhole tool)
  RobustLossKind loss = RobustLossKind::kNone;  // rig_config.h: the rig file names the same choice
  double loss_scale_px = 1.0;
  // After a solve, a corner whose residual norm exceeds outlier_sigmas * sigma (sigma from the
  // median residual norm, robust to the outliers themselves, but at least outlier_min_px) is an
  // outlier; the problem is re-solved without the outliers, at most max_outlier_rounds times.
  // outlier_sigmas <= 0 disables the rejection.
  double outlier_sigmas = 5.0;
  double outlier_min_px = 0.01;
  int max_outlier_rounds = 2;
  int max_iterations = 100;
  double function_tolerance = 1e-14;
  double parameter_tolerance = 1e-14;
  double gradient_tolerance = 1e-16;
  int num_threads = 1;
  bool compute_covariance = true;
  // Pixel noise 1 sigma for the covariance; 0: estimated from the residuals (sqrt(SSR / (2N - p))).
  double noise_px = 0;
  // The covariance also carries each view's smooth error field, estimated from the residuals
  // (view_error_field.h); false: the corners' independent noise alone, as the synthetic experiments
  // whose noise is exactly that.
  bool view_error_fields = true;
  // Per camera, the covariance (10x10, the intrinsic block's layout) of the fixed intrinsics, e.g.
  // Zhang's; when given (and the intrinsics are not refined) the reported covariance carries it
  // into the global parameters. Empty: the intrinsics are taken as exact.
  std::vector<Eigen::MatrixXd> intrinsics_covariance;
  // Warn (RigSolution::warnings) when n's 1 sigma per pixel of noise exceeds this: the geometry
  // barely determines n (e.g. one far-side camera, little tilt).
  double index_sigma_warn_per_px = 0.01;
  // All board orientations within this angle of one another count as parallel views.
  double min_view_spread_deg = 2.0;
  // After the first solve, before any corner is set aside: a view-level robust solve from it, then
  // the views inconsistent with the rest are taken out whole (view_consistency.h) and every
  // camera's pose relative to the master is searched for a step in set order
  // (camera_move_detection.h). When a view was taken out (or a camera moved) the rounds start again
  // from the robust solution; a clean session goes on from its first solve, unchanged. Off, and
  // with max_iterations 0 (a prediction at a given state), nothing is screened.
  bool screen_views = true;
  ViewConsistencyOptions view_consistency;
  CameraMoveOptions camera_moves;
  // Called after every iteration; return false to stop the solve early.
  std::function<bool(const SolveProgress&)> progress;
};

struct RigOutlier {
  int set = 0;
  int camera = 0;
  int id = 0;
  double residual_px = 0;
};

// Residual vectors (measured - predicted, px) of every corner of one observation, parallel to
// RigObservation::ids; `before` at the initialisation, `after` at the solution.
struct ObservationResiduals {
  int set = 0;
  int camera = 0;
  std::vector<int> ids;
  std::vector<Eigen::Vector2d> before;
  std::vector<Eigen::Vector2d> after;
  std::vector<bool> outlier;
  std::vector<bool> projected;  // false: the corner did not project at the solution (residual 0)
};

// Covariance of the estimated global parameters, in parameter units: angle-axis (rad), mm, n, d,
// intrinsics (px, unitless). Board poses are marginalised out (they are nuisance parameters).
// Layout: for each non-master camera k in order, 6 entries [rx, ry, rz, tx, ty, tz] of its
// camera_from_master; then n (if estimated), d (if estimated); then, with refine_intrinsics, 10
// intrinsics per camera (those the lens model fixes have zero variance; with a fixed aspect fy's
// row is fx's). names[i] says what entry i is, e.g. "cam2.rx", "n", "d", "cam1.fx".
//
// Without the intrinsics' covariance the matrix holds only what pixel noise does with the
// intrinsics known exactly, which on a real rig is the smaller part: with Zhang's intrinsics from
// 15 views the camera poses' errors were 11-19x that 1 sigma (docs/method.md, "Uncertainty").
struct RigCovariance {
  bool valid = false;                // false: singular (the geometry does not determine the parameters)
  double noise_px = 0;               // the pixel sigma the matrix is scaled to
  double view_field_px = 0;          // the views' error field tau in it (view_error_field.h), 0: none
  bool includes_intrinsics = false;  // the fixed intrinsics' own uncertainty is included
  std::vector<std::string> names;
  Eigen::MatrixXd matrix;              // full covariance at noise_px
  std::vector<int> camera_offset;      // per camera: first row of its pose block, -1 for the master
  int index_offset = -1;               // row of n, -1 when fixed
  int thickness_offset = -1;           // row of d, -1 when fixed
  std::vector<int> intrinsics_offset;  // per camera: first row of its intrinsics, -1 when fixed
  // The normal equations behind `matrix`, for predictions (predicted_covariance.h): the reduced
  // information H = J^T J (board poses eliminated) at 1 px of noise, in the solve's tangent space
  // (the lens model's free directions for the intrinsics), and the map T from that space to the
  // layout above, so that matrix = noise_px^2 T H^-1 T^T (plus the views' error fields' and the fixed
  // intrinsics' terms). The
  // *_tangent members are the first tangent column of each block, -1 where the layout has none.
  Eigen::MatrixXd information;
  Eigen::MatrixXd tangent_to_layout;
  std::vector<int> camera_tangent;
  int index_tangent = -1;
  int thickness_tangent = -1;
  std::vector<int> intrinsics_tangent;
  // With fixed intrinsics whose uncertainty is included: per camera, the covariance of the layout
  // above with its intrinsics, cov(theta, I_k) = S_k Sigma_I,k (dim x 10), what a measurement
  // needs to carry both (docs/measurement.md); empty for a camera without that term.
  std::vector<Eigen::MatrixXd> fixed_intrinsics_cross;

  Eigen::Matrix<double, 6, 6> camera_pose(int camera) const;  // zero for the master
};

struct RigSolution {
  RigState initial;  // the initialisation
  RigState state;    // the solution
  bool converged = false;
  int iterations = 0;
  double solve_ms = 0;  // wall time of the bundle adjustment (all rounds)
  double initial_rms_px = 0;
  double final_rms_px = 0;

  // eqs (15)-(16) over residual norms, outliers excluded from the statistics and counted.
  ResidualStats overall;
  std::vector<ResidualStats> per_camera;        // parallel to RigProblem::cameras
  std::vector<ResidualStats> per_set;           // parallel to state.set_ids
  std::vector<ObservationResiduals> residuals;  // parallel to RigProblem::observations
  std::vector<RigOutlier> outliers;
  // Views taken out whole before the corner rounds (their corners are neither in the statistics
  // nor in `outliers`; their residuals are flagged as outliers), and the cameras that moved.
  std::vector<RejectedView> rejected_views;
  std::vector<CameraMove> camera_moves;
  // With refine_intrinsics and intrinsic observations: their residuals at the solution (`before`
  // at the start), parallel to RigProblem::intrinsic_observations, and their statistics per camera
  // (outliers among them are flagged here, not listed in `outliers`).
  std::vector<ObservationResiduals> intrinsic_residuals;
  std::vector<ResidualStats> per_camera_intrinsic;

  // 1 sigma of every estimated parameter (zero for what was fixed): camera rotation in degrees of
  // the angle-axis components, translation in mm, intrinsics when refined.
  std::vector<CameraSigma> camera_sigma;  // parallel to cameras; the master's is zero
  Estimate index;
  Estimate thickness_mm;
  std::vector<Correlation> correlations;  // |value| descending, at most 10; n-d first when both free
  RigCovariance covariance;

  std::vector<std::string> warnings;  // e.g. "n is poorly determined by this geometry (1 sigma ...)"
};

// Why the input cannot be calibrated.
enum class RigErrorKind {
  kInvalidInput,          // bad master index, empty rig, ids out of range, mismatched sizes
  kBadCorner,             // a NaN or out-of-image corner (names set, camera, id)
  kTooFewViews,           // a camera with fewer than 3 views (names the cameras)
  kDisconnected,          // cameras never seen together with the master's component (names them)
  kParallelViews,         // all board orientations parallel while n, d or intrinsics are estimated
  kInitialisationFailed,  // PnP failed for every view of a camera
  kSolveFailed,           // Ceres reported failure
};

const char* to_string(RigErrorKind kind);

class RigCalibrationError : public std::runtime_error {
 public:
  RigCalibrationError(RigErrorKind kind, const std::string& what, std::vector<std::string> cameras = {})
      : std::runtime_error(what), kind_(kind), cameras_(std::move(cameras)) {}
  RigErrorKind kind() const { return kind_; }
  const std::vector<std::string>& cameras() const { return cameras_; }  // the cameras concerned

 private:
  RigErrorKind kind_;
  std::vector<std::string> cameras_;
};

// Sorts the observations by (set, camera) and the intrinsic observations by (camera, set): the
// problem's canonical form. The solve's sums follow the order of the observations, so a problem
// built in this order gives the same bits however its frames were read.
void sort_observations(RigProblem* problem);

// Throws RigCalibrationError for every degenerate-input class that can be seen before solving
// (all but kParallelViews, which needs the initial board poses, and kSolveFailed).
void validate_rig_problem(const RigProblem& problem);

// Initialisation (rig_initialization.h) then the bundle adjustment.
RigSolution calibrate_rig(const RigProblem& problem, const RigSolveOptions& options);

// The bundle adjustment from a given start (e.g. the truth, for a covariance prediction).
RigSolution calibrate_rig(const RigProblem& problem, const RigSolveOptions& options, const RigState& start);

// Inverse of a symmetric positive semi-definite matrix (normal equations), or its pseudo-inverse
// when it is singular to working precision (then *regular is false). Scaled by its diagonal first,
// so that parameters in mm and in radians compare.
Eigen::MatrixXd symmetric_inverse(const Eigen::MatrixXd& H, bool* regular);

// Reprojection residual (measured - predicted) of every corner at a state, in `after`; corners that
// do not project (behind the camera, wrong side of the glass) have projected[k] == false.
std::vector<ObservationResiduals> rig_residuals(const RigProblem& problem, const RigState& state,
                                                bool model_refraction = true);

// The same for the intrinsic observations (direct projection with their own board poses).
std::vector<ObservationResiduals> rig_intrinsic_residuals(const RigProblem& problem, const RigState& state);

// Eqs (15)-(16) over residual norms (outliers already left out of them, and counted).
ResidualStats residual_stats(const std::vector<double>& norms, int outliers = 0);

}  // namespace rigcal
