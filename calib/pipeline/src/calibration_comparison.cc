#include "rigcal/calib/pipeline/calibration_comparison.h"

#include <cmath>
#include <iomanip>
#include <sstream>
#include <stdexcept>

#include "rigcal/calib/geometry/pose.h"
#include "rigcal/calib/pipeline/camera_matching.h"

namespace rigcal {

CalibrationComparison compare_calibrations(const CalibrationResult& estimate,
                                           const CalibrationResult& truth) {
  CalibrationComparison out;
  for (const MatchedCamera& m : match_cameras(estimate, truth, "the truth")) {
    const CameraCalibration& e = *m.a;
    const CameraCalibration* t = m.b;
    CameraError err;
    err.name = e.name;
    err.side = e.side;
    err.rotation_deg = rotation_distance_deg(t->R, e.R);
    const Eigen::Vector3d dt = e.t_mm - t->t_mm;
    err.translation_mm = dt.norm();
    if (dt.norm() > 0) {
      const Eigen::Vector3d u = dt / dt.norm();
      err.translation_sigma_mm = std::sqrt((u.array().square() * e.sigma.t_mm.array().square()).sum());
    }
    err.focal_rel =
        0.5 * (std::abs(e.K(0, 0) - t->K(0, 0)) / t->K(0, 0) + std::abs(e.K(1, 1) - t->K(1, 1)) / t->K(1, 1));
    out.cameras.push_back(err);
  }
  out.index_error = estimate.refractive_index.value - truth.refractive_index.value;
  out.index_sigma = estimate.refractive_index.sigma;
  return out;
}

std::string comparison_table(const CalibrationComparison& comparison) {
  std::ostringstream s;
  s << std::left << std::setw(12) << "camera" << std::setw(7) << "side" << std::right << std::setw(14)
    << "rot err deg" << std::setw(14) << "trans err mm" << std::setw(12) << "1 sigma mm" << std::setw(12)
    << "focal rel"
    << "\n";
  for (const CameraError& c : comparison.cameras) {
    s << std::left << std::setw(12) << c.name << std::setw(7) << to_string(c.side) << std::right
      << std::scientific << std::setprecision(2) << std::setw(14) << c.rotation_deg << std::setw(14)
      << c.translation_mm << std::setw(12) << c.translation_sigma_mm << std::setw(12) << c.focal_rel
      << std::defaultfloat << "\n";
  }
  s << "refractive index error " << std::scientific << std::setprecision(2) << comparison.index_error
    << " (1 sigma " << comparison.index_sigma << ")\n";
  return s.str();
}

}  // namespace rigcal
