#pragma once
// The paper's synthetic experiment (section 4.1, Figs 6-8) and beyond it (docs/experiments.md):
// Monte Carlo trials of the refractive rig solve (rig_calibration.h) on exactly projected,
// noise-corrupted corners, compared with the ground truth and with the Cramer-Rao bound
// predicted by the information matrix at the truth.
//
// Set-up (section 4.1): camera 2592x2048, f = 2604 px, c = (1296.5, 1024.5), no distortion;
// 14x13 inner corners at 12 mm; glass d = 4 mm, n = 1.5; camera-board distance 300-400 mm;
// board attitude within +-15 deg of the nominal (alpha, beta, gamma) = (180, 90, 0) deg.
// We read the angles as R_board->camera = Rz(beta) Ry(gamma) Rx(alpha): alpha about the board x
// axis turns the print to face the camera (180: the camera looks at the print through the glass,
// from z > d; 0 for a front camera), gamma tilts about the camera's y axis, beta rolls the board
// about the optical axis (90: board rows run along image columns). With the board centre on the
// optical axis this puts the board in front of the camera, filling the middle of the view; the
// paper's reading cannot be one where beta = 90 deg tilts the board edge-on.
//
// Scenarios: one_back_fixed_n, one_back_estimated_n (one back camera; errors of the camera's pose
// relative to the board in each view), two_back (two back cameras, n estimated), four_cameras (two
// front, two back, n estimated), pinhole_baseline (the four_cameras data solved with refraction
// ignored, as a plain pinhole tool would). Multi-camera errors are those of each non-master
// camera's pose relative to the master, averaged over cameras.

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace rigcal {

struct ExperimentOptions {
  std::vector<std::string> scenarios;  // names from experiment_scenario_names(); empty: all
  int trials = 100;
  int views = 20;
  std::vector<double> noise_px = {0.0, 0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4};
  std::uint64_t seed = 1;
  int threads = 0;            // 0: all cores
  double index_start = 1.45;  // starting value of n when it is estimated (truth 1.5)
};

// Error magnitudes in the report's units: degrees, millimetres, refractive index.
struct ExperimentErrors {
  double rot_err_deg = 0;
  double trans_err_mm = 0;
  double n_err = 0;
};

struct ExperimentRow {
  double noise_px = 0;
  double rel_rot_err = 0;    // mean |v_est - v_true| / |v_true| of the Rodrigues vector
  double rel_trans_err = 0;  // mean |T_est - T_true| / |T_true|
  ExperimentErrors rms;      // empirical root-mean-square over trials (and cameras or views)
  ExperimentErrors crb;      // the same predicted by the covariance at the truth
  ExperimentErrors bias;     // norm of the mean error vector (rms over cameras or views)
  int failed_trials = 0;     // solves that threw or did not converge (left out of the figures)
  // Multi-camera scenarios: rms and bias of each non-master camera (ExperimentScenario::units).
  std::vector<ExperimentErrors> unit_rms;
  std::vector<ExperimentErrors> unit_bias;
};

struct ExperimentScenario {
  std::string name;
  std::string description;
  int cameras = 0;
  bool refraction_modelled = true;
  bool index_estimated = false;
  std::vector<std::string> units;   // the non-master cameras, in ExperimentRow::unit_rms order
  std::vector<ExperimentRow> rows;  // one per noise level
  double wall_s = 0;
};

struct ExperimentResult {
  std::vector<ExperimentScenario> scenarios;
  int trials = 0;
  int views = 0;
  std::uint64_t seed = 0;
  double wall_s = 0;
};

std::vector<std::string> experiment_scenario_names();

// Runs the trials in parallel (oneTBB); the result depends only on the options, not on the number
// of threads. Throws std::invalid_argument for an unknown scenario or bad counts.
ExperimentResult run_experiment(const ExperimentOptions& options);

// A fixed-width table of one scenario, for stdout.
std::string experiment_table(const ExperimentScenario& scenario);

// {"scenarios": [{"name", "rows": [{"noise_px", "rel_rot_err", "rel_trans_err", "rms": {...},
// "crb": {...}, "bias": {...}}]}]}; n_err is null where n is not a parameter (pinhole_baseline).
nlohmann::json experiment_to_json(const ExperimentResult& result);

}  // namespace rigcal
