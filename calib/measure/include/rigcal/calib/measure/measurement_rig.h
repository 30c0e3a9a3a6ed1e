#pragma once
// A calibration.yaml as a measuring instrument: every camera's intrinsics and pose relative to the
// master as parameter blocks, and the joint covariance of those blocks (and of n and d) in one
// fixed layout, so that a measurement can carry the calibration's uncertainty (docs/measurement.md).
//
// Layout of `covariance`: camera k's block starts at kCameraParameters * k and holds
//   [rx, ry, rz, tx, ty, tz]   its camera_from_master (angle-axis rad, mm), zero for the master,
//   [fx, fy, cx, cy, skew, k1, k2, p1, p2, k3]   its intrinsics (camera_model.h's order),
// then n and d. Parameters the calibration held fixed have zero rows.

#include <Eigen/Core>
#include <array>
#include <stdexcept>
#include <string>
#include <vector>

#include "rigcal/calib/formats/calibration_file.h"
#include "rigcal/calib/geometry/camera_model.h"

namespace rigcal {

constexpr int kPoseParameters = 6;
constexpr int kCameraParameters = kPoseParameters + kNumIntrinsics;

struct MeasurementCamera {
  std::string name;
  Side side = Side::kFront;
  int width = 0;
  int height = 0;
  std::array<double, kNumIntrinsics> intrinsics{};
  std::array<double, kPoseParameters> camera_from_master{};  // [angle-axis, t_mm]
};

struct MeasurementRig {
  std::vector<MeasurementCamera> cameras;
  int master = 0;
  double index = 1;
  double thickness_mm = 0;
  // The pixel sigma the calibration's residuals show (per coordinate): the default noise of a
  // measurement's pixel term.
  double pixel_sigma_px = 0;
  // false: the file carries no covariance (written before rigcal had one): a measurement then
  // reports the calibration term absent, never zero.
  bool has_covariance = false;
  bool covariance_includes_intrinsics = false;
  Eigen::MatrixXd covariance;  // the layout above

  int camera_index(const std::string& name) const;  // -1 when not a camera of the rig
  int index_parameter() const { return kCameraParameters * static_cast<int>(cameras.size()); }
  int thickness_parameter() const { return index_parameter() + 1; }
  int num_parameters() const { return index_parameter() + 2; }
};

class MeasurementError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// From a parsed calibration; throws MeasurementError naming the covariance parameter it cannot
// place. source names the file in messages.
MeasurementRig measurement_rig(const CalibrationResult& calibration, const std::string& source);
// load_calibration, then measurement_rig (a FormatError names the file, line and key).
MeasurementRig load_measurement_rig(const std::string& path);

}  // namespace rigcal
