#include "rigcal/calib/measure/measurement_rig.h"

#include <cmath>
#include <map>

#include "rigcal/calib/geometry/pose.h"

namespace rigcal {

namespace {

// Row of a covariance parameter's name in the measurement layout, -1 when it names nothing here.
int layout_row(const std::string& name, const MeasurementRig& rig) {
  if (name == "n") return rig.index_parameter();
  if (name == "d") return rig.thickness_parameter();
  const std::size_t dot = name.rfind('.');
  if (dot == std::string::npos) return -1;
  const int camera = rig.camera_index(name.substr(0, dot));
  if (camera < 0) return -1;
  static const std::map<std::string, int> offsets = {
      {"rx", 0}, {"ry", 1}, {"rz", 2},    {"tx", 3},  {"ty", 4},  {"tz", 5},  {"fx", 6},  {"fy", 7},
      {"cx", 8}, {"cy", 9}, {"skew", 10}, {"k1", 11}, {"k2", 12}, {"p1", 13}, {"p2", 14}, {"k3", 15}};
  const auto it = offsets.find(name.substr(dot + 1));
  return it == offsets.end() ? -1 : kCameraParameters * camera + it->second;
}

}  // namespace

int MeasurementRig::camera_index(const std::string& name) const {
  for (std::size_t k = 0; k < cameras.size(); ++k) {
    if (cameras[k].name == name) return static_cast<int>(k);
  }
  return -1;
}

MeasurementRig measurement_rig(const CalibrationResult& calibration, const std::string& source) {
  MeasurementRig rig;
  for (const CameraCalibration& c : calibration.cameras) {
    MeasurementCamera m;
    m.name = c.name;
    m.side = c.side;
    m.width = c.width;
    m.height = c.height;
    m.intrinsics = CameraIntrinsics::from_K_dist(c.K, c.dist, c.width, c.height).p;
    m.camera_from_master = pose_to_params(Pose{c.R, c.t_mm});
    rig.cameras.push_back(m);
  }
  rig.master = rig.camera_index(calibration.master);
  if (rig.master < 0) throw MeasurementError(source + ": master " + calibration.master + " is not a camera");
  rig.index = calibration.refractive_index.value;
  rig.thickness_mm = calibration.thickness_mm.value;
  // Residual norms' RMS over two coordinates: sigma per coordinate is rms / sqrt(2).
  rig.pixel_sigma_px = calibration.residuals.rms_px / std::sqrt(2.0);
  if (!calibration.covariance) return rig;
  const ParameterCovariance& cov = *calibration.covariance;
  if (cov.noise_px > 0) rig.pixel_sigma_px = cov.noise_px;
  rig.has_covariance = true;
  rig.covariance_includes_intrinsics = cov.includes_intrinsics;
  std::vector<int> rows;
  for (const std::string& name : cov.parameters) {
    const int row = layout_row(name, rig);
    if (row < 0)
      throw MeasurementError(source + ": covariance parameter " + name + " names no camera parameter");
    rows.push_back(row);
  }
  rig.covariance = Eigen::MatrixXd::Zero(rig.num_parameters(), rig.num_parameters());
  for (std::size_t i = 0; i < rows.size(); ++i) {
    for (std::size_t j = 0; j < rows.size(); ++j) {
      rig.covariance(rows[i], rows[j]) =
          cov.matrix(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j));
    }
  }
  return rig;
}

MeasurementRig load_measurement_rig(const std::string& path) {
  return measurement_rig(load_calibration(path), path);
}

}  // namespace rigcal
