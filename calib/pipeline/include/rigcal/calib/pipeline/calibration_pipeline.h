#pragma once
// The whole headless calibration of a captured session, as rigcal-run and the GUI's Calibrate
// panel run it: read the session, detect corners (parallel, cached), start every camera's
// intrinsics (intrinsics_initialization.h), initialise the rig, solve the joint refractive bundle
// adjustment over all views (or, two-stage, Zhang per camera on its intrinsic sets, at least the
// rig file's quality.min_intrinsic_sets of them, and the global solve with them fixed; or given
// intrinsics, fixed), write calibration.yaml, the report and the exports.

#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "rigcal/calib/formats/calibration_file.h"
#include "rigcal/calib/measure/validation_3d.h"
#include "rigcal/calib/pipeline/calibration_difference.h"
#include "rigcal/calib/pipeline/report.h"
#include "rigcal/calib/solve/cross_validation.h"

namespace rigcal {

struct PipelineProgress {
  std::string stage;  // "detect", "intrinsics", "initialise", "solve", "validate", "report"
  int done = 0;
  int total = 0;
  std::string message;
};

struct PipelineOptions {
  std::string session_dir;
  std::string rig_path;         // empty: the rig in session.yaml
  std::string intrinsics_path;  // empty: estimate them; else fixed at this calibration.yaml's
  bool two_stage = false;       // the two-stage method whatever the rig file's calibration.method
  std::string
      corners_path;     // a corners.vnl to take the detections from; empty: detect (session_detections.h)
  std::string out_dir;  // empty: SESSION/calibration
  // The global sets to calibrate from, e.g. "11-20" or "1-9,12" (rigcal-run --sets): after a camera
  // moved, the sets of one of its positions. Empty: all. Intrinsic sets are always all used: a
  // camera that moves on its mount keeps its lens.
  std::string sets;
  bool force = false;  // overwrite an earlier result in out_dir
  // K > 0: also fit K times, each without one of K folds of the sets, and compare with the full
  // fit (cross_validation.h); needs a 1 sigma without Zhang's intrinsics term (joint, or
  // --intrinsics).
  int validate_folds = 0;
  std::string compare_path;  // a calibration.yaml of the same rig to set the result beside
  int threads = 0;           // detection and the per-camera work; 0: all cores
  // Ceres threads of the rig solve. One keeps calibration.yaml bit-reproducible: with more, Ceres
  // sums the Schur complement and the gradient per thread in whatever order the threads finish,
  // which can change the last digits between two runs on the same data.
  int solver_threads = 1;
  bool write_report = true;
  bool write_exports = true;
  // Serialised under a lock, possibly from worker threads; must not block for long.
  std::function<void(const PipelineProgress&)> progress;
};

struct PipelineResult {
  CalibrationResult calibration;
  std::string calibration_path;
  std::string report_path;  // report/index.html
  std::vector<std::string> export_paths;
  // Every corner of the global sets with its residual at the initial estimate and the solution
  // (camera = index into calibration.cameras), outliers marked: what the report plots.
  std::vector<ResidualSample> residuals;
  std::optional<CrossValidation> validation;  // with validate_folds
  // The 3D acceptance test with its curves (the figures are also calibration.validation_3d).
  std::optional<Validation3dResult> validation_3d;
  std::optional<CalibrationDifference> comparison;  // with compare_path: this result - that file
  std::vector<std::string> warnings;                // skipped images, sets without a detection, ...
  bool quality_ok = true;
  std::string quality_reason;     // why the quality gate failed (quality_gate.h)
  std::vector<int> quality_sets;  // the sets it names, to look at or delete
};

// Bad input (exit code 2 in rigcal-run): the message names the file, set, camera or key.
class PipelineError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

PipelineResult run_calibration_pipeline(const PipelineOptions& options);

// "11-20,25" as inclusive ranges; throws PipelineError naming --sets for anything else.
std::vector<std::pair<int, int>> parse_set_selection(const std::string& text);

}  // namespace rigcal
