#pragma once
// calibration.yaml: what rigcal-run writes and the simulator's truth.yaml (docs/formats.md).

#include <Eigen/Core>
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "rigcal/calib/formats/rig_config.h"

namespace rigcal {

struct Estimate {
  double value = 0;
  double sigma = 0;  // 1 sigma from the covariance; 0 when not estimated
  bool estimated = false;
};

struct ResidualStats {
  double rms_px = 0;
  double mean_px = 0;  // eq. (15) over the residual norms
  double std_px = 0;   // eq. (16)
  int count = 0;
  int outliers = 0;
};

// 1 sigma of each camera parameter; zero for what was held fixed.
struct CameraSigma {
  std::array<double, 10> intrinsics{};                     // fx, fy, cx, cy, skew, k1, k2, p1, p2, k3
  Eigen::Vector3d rotation_deg = Eigen::Vector3d::Zero();  // of the angle-axis vector
  Eigen::Vector3d t_mm = Eigen::Vector3d::Zero();
};

struct CameraCalibration {
  std::string name;
  Side side = Side::kFront;
  int width = 0;
  int height = 0;
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
  std::array<double, 5> dist{};  // k1, k2, p1, p2, k3
  // X_camera = R X_master + t_mm
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t_mm = Eigen::Vector3d::Zero();
  CameraSigma sigma;
  ResidualStats residuals;
  double intrinsic_rms_px = 0;  // of the Zhang calibration that gave K and dist
};

struct SetResult {
  int id = 0;
  // X_master = board_R X_board + board_t_mm
  Eigen::Matrix3d board_R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d board_t_mm = Eigen::Vector3d::Zero();
  double rms_px = 0;
  int count = 0;
};

struct Correlation {
  std::string a;
  std::string b;
  double value = 0;
};

// A view (one camera in one set) that the solve took out whole as inconsistent with the rest, before
// the corner outliers were looked for (docs/method.md, "Inconsistent views").
struct RejectedViewRecord {
  int set = 0;
  std::string camera;
  bool intrinsic = false;  // `kind: intrinsic` (else global)
  double rms_px = 0;       // its corners' RMS at the robust solution
  std::string reason;      // figures and the likely cause
};

// A camera whose pose relative to the master stepped between two global sets (docs/method.md,
// "A camera that moved").
struct CameraMoveRecord {
  std::string camera;
  int last_set_before = 0;
  int first_set_after = 0;
  double translation_mm = 0;  // of its centre
  double rotation_deg = 0;
};

// The joint covariance of the parameters a measurement depends on (docs/formats.md, "covariance"):
// every non-master camera's pose relative to the master, n and d when estimated, every camera's
// intrinsics, each named: "cam2.rx" ... "cam2.tz" (angle-axis rad and mm of camera_from_master),
// "n", "d", "cam0.fx" ... "cam0.k3" (the intrinsic block's order, camera_model.h). A parameter
// that is not listed was held fixed: zero variance.
struct ParameterCovariance {
  double noise_px = 0;               // the pixel sigma it is scaled to
  double view_field_px = 0;          // and the views' error field it carries (0: none, older files)
  bool includes_intrinsics = false;  // false: the intrinsics were taken as exact (rigcal-run --intrinsics)
  std::vector<std::string> parameters;
  Eigen::MatrixXd matrix;  // symmetric, parameters.size() square
};

// The 3D acceptance test (docs/measurement.md, "The 3D acceptance test"): the board's corners
// triangulated by a pair of cameras, against the board's nominal geometry. Figures in mm.
struct ErrorFigures {
  double rms = 0;
  double max = 0;
  double predicted_rms = 0;  // what the calibration's covariance and the pixel noise predict
};

struct Validation3dFigures {
  int sets = 0;                  // global sets the figures come from
  int lengths = 0;               // corner pairs measured
  ErrorFigures length_error_mm;  // measured length - nominal (VDI/VDE 2634-1)
  ErrorFigures shape_error_mm;   // distance to the rigid best fit of the nominal board
};

struct Validation3dPair {
  std::string a;
  std::string b;
  Validation3dFigures figures;
};

struct Validation3d {
  std::vector<Validation3dPair> pairs;
  Validation3dFigures all;                      // over every pair
  std::optional<Validation3dFigures> held_out;  // rigcal-run --validate: sets left out of the fit
};

struct CalibrationInputs {
  std::string session;
  std::vector<int> set_ids;
  std::string session_yaml_sha256;
  std::string rigcal_version;
  // The calibration.yaml whose intrinsics were used (rigcal-run --intrinsics); empty when they were
  // calibrated from the session's intrinsic sets. Intrinsics from a file are taken as exact (unless
  // refined in the solve), Zhang's are carried into every sigma.
  std::string intrinsics_file;
  // The corners.vnl the detections were taken from (rigcal-run --corners); empty when rigcal
  // detected them.
  std::string corners_file;
};

struct CalibrationResult {
  std::string master;
  Estimate thickness_mm;
  Estimate refractive_index;
  std::vector<CameraCalibration> cameras;
  ResidualStats residuals;
  std::vector<SetResult> sets;
  std::vector<Correlation> correlations;  // the largest, |value| descending
  std::vector<RejectedViewRecord> rejected_views;
  std::vector<CameraMoveRecord> camera_moves;
  std::optional<ParameterCovariance> covariance;  // absent in files written before it
  std::optional<Validation3d> validation_3d;
  CalibrationInputs inputs;
};

std::string calibration_to_yaml(const CalibrationResult& result);
CalibrationResult parse_calibration(const std::string& yaml_text, const std::string& source_name);
CalibrationResult load_calibration(const std::string& path);
void save_calibration(const std::string& path, const CalibrationResult& result);  // atomic

}  // namespace rigcal
