#pragma once
// A calibration beside a known truth (the simulator's truth.yaml): how far each camera's pose
// relative to the master and the glass index are from it.

#include <string>
#include <vector>

#include "rigcal/calib/formats/calibration_file.h"

namespace rigcal {

struct CameraError {
  std::string name;
  Side side = Side::kFront;
  double rotation_deg = 0;          // angle of R_truth^T R_estimate
  double translation_mm = 0;        // |t_estimate - t_truth|
  double translation_sigma_mm = 0;  // the estimate's 1 sigma along the error (0: none reported)
  double focal_rel = 0;             // |f - f_truth| / f_truth, mean of fx and fy
};

struct CalibrationComparison {
  std::vector<CameraError> cameras;  // in the estimate's order
  double index_error = 0;            // n - n_truth
  double index_sigma = 0;
};

// Throws std::invalid_argument naming a camera of the estimate that the truth lacks or whose
// master differs.
CalibrationComparison compare_calibrations(const CalibrationResult& estimate, const CalibrationResult& truth);

std::string comparison_table(const CalibrationComparison& comparison);

}  // namespace rigcal
