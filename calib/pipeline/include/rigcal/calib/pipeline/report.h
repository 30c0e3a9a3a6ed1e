#pragma once
// The HTML report an operator reads to decide whether to trust a calibration: REPORT_DIR/index.html,
// one file that opens offline, its plots drawn by its scripts from the data it holds, and the same
// plots as PNGs beside it, which it shows where scripts are off (docs/report.md).

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "rigcal/calib/formats/calibration_file.h"
#include "rigcal/calib/measure/uncertainty_map.h"
#include "rigcal/calib/measure/validation_3d.h"
#include "rigcal/calib/pipeline/calibration_difference.h"
#include "rigcal/calib/solve/cross_validation.h"

namespace rigcal {

// One corner observation of the global solve, before and after optimisation.
struct ResidualSample {
  int set_id = 0;
  int camera = 0;  // index into CalibrationResult::cameras
  int corner = 0;
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();   // observed
  Eigen::Vector2d before = Eigen::Vector2d::Zero();  // observed - projected, at the initial estimate
  Eigen::Vector2d after = Eigen::Vector2d::Zero();   // observed - projected, at the solution
  bool outlier = false;
};

// How one global set was taken (its set.yaml): the trigger's spread and the board's motion just
// before, the largest over its cameras (not known for sets of an older daemon or the simulator).
struct SetCapture {
  int set = 0;
  double spread_ms = 0;
  std::optional<double> motion_px;
  std::string motion_camera;  // the camera of motion_px
};

// The image file of one camera's view of a global set, which the report links.
struct ViewImage {
  int set = 0;
  int camera = 0;  // index into CalibrationResult::cameras
  std::string path;
};

struct ReportInput {
  CalibrationResult calibration;
  std::vector<ViewImage> images;     // of the global sets' views; a view without one is not linked
  std::vector<SetCapture> captures;  // per global set solved
  std::vector<ResidualSample> samples;
  // Per camera: every corner position used for its intrinsics (coverage of the image).
  std::vector<std::vector<Eigen::Vector2d>> intrinsic_corners;
  int board_cols = 0;
  int board_rows = 0;
  double square_mm = 0;
  std::vector<std::string> warnings;
  std::string quality_verdict;  // "passed" or the reason it failed
  // The 1 sigma covers the intrinsics' uncertainty (Zhang's carried in, or the intrinsics refined);
  // false: the intrinsics were taken as exact (RigCovariance::includes_intrinsics).
  bool sigma_includes_intrinsics = true;
  // rigcal-run --validate: cameras parallel to calibration.cameras.
  std::optional<CrossValidation> validation;
  // The 3D acceptance test's curves (its figures are calibration.validation_3d).
  std::optional<Validation3dResult> validation_3d;
  // Uncertainty where the user measures (uncertainty_map.h): per pair of cameras the 3D sigma on
  // planes through the volume the board swept, per camera the projection's sigma over its image.
  struct PairMaps {
    std::string a, b;
    std::vector<PlaneMap> planes;  // offset along the board's normal: -s, 0, +s
    std::vector<double> offsets_mm;
  };
  std::vector<PairMaps> pair_maps;
  std::vector<Eigen::MatrixXd> projection_maps;  // parallel to calibration.cameras; empty: none
  std::vector<double> projection_distance_mm;
  // rigcal-run --compare: this calibration minus the file's.
  std::optional<CalibrationDifference> comparison;
  std::string comparison_path;
};

// Writes the report into report_dir (replacing an earlier one only once the new one is complete)
// and returns the path of index.html.
std::string write_report(const ReportInput& input, const std::string& report_dir);

// The rig seen from above (x-z of the master frame) or from the side (y-z): cameras with their
// optical axes, board poses as outlines.
cv::Mat plot_rig_view(const CalibrationResult& calibration, int board_cols, int board_rows, double square_mm,
                      bool from_above);

}  // namespace rigcal
