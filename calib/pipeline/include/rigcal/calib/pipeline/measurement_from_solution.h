#pragma once
// What a measurement needs from a rig solve: the covariance calibration.yaml carries
// (calibration_file.h's ParameterCovariance) and the solve's own views of the board as the 3D
// acceptance test's input (validation_3d.h).

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "rigcal/calib/formats/calibration_file.h"
#include "rigcal/calib/measure/validation_3d.h"
#include "rigcal/calib/pipeline/report.h"
#include "rigcal/calib/solve/cross_validation.h"
#include "rigcal/calib/solve/rig_calibration.h"

namespace rigcal {

// The solve's covariance with named parameters. With intrinsics refined in the solve they are in
// it already; held fixed with Zhang's uncertainty (fixed_intrinsics_covariance, per camera, empty
// for none), their rows are appended with their cross-covariance to the poses; held fixed as exact,
// they are left out (includes_intrinsics false). None when the solve has no regular covariance.
std::optional<ParameterCovariance> measurement_covariance(
    const RigSolution& solution, const std::vector<std::string>& camera_names,
    const std::vector<Eigen::MatrixXd>& fixed_intrinsics_covariance, bool intrinsics_refined);

// Every solved global set with its board pose and the corners the solve kept (views taken out and
// corner outliers left out: the acceptance test measures what the calibration trusted).
std::vector<BoardSet> board_sets(const RigProblem& problem, const RigSolution& solution);

// The report's uncertainty maps (uncertainty_map.h): for the pairs of the acceptance test (at most
// 12, those with the most lengths) the 3D sigma on three planes through the volume the board swept
// (its central pose, and offset along its normal by the spread of the poses, at least 5 mm), and
// every camera's projection sigma at its mean distance to the boards. Reads report's calibration
// and board; runs in parallel on the calling TBB arena.
void add_uncertainty_maps(ReportInput* report);

// The held-out acceptance test's input (rigcal-run --validate): every fold's sets, each measured
// with its fold's rig, which is `calibration` with the fold fit's cameras and glass and the full
// fit's covariance times K / (K - 1) (a fold holds (K - 1) / K of the data). sets[i].rig points
// into rigs.
struct HeldOutSets {
  std::vector<std::unique_ptr<MeasurementRig>> rigs;
  std::vector<BoardSet> sets;
};
HeldOutSets held_out_sets(const CalibrationResult& calibration, const RigProblem& problem,
                          const RigSolution& full, const CrossValidation& validation);

}  // namespace rigcal
