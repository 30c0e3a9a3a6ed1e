#include "rigcal/calib/pipeline/calibration_difference.h"

#include <cmath>
#include <stdexcept>

#include "rigcal/calib/formats/camera_centre.h"
#include "rigcal/calib/geometry/pose.h"
#include "rigcal/calib/pipeline/camera_matching.h"

namespace rigcal {

namespace {

// Adds the components with a 1 sigma to the chi2.
void add_chi2(const Eigen::Vector3d& diff, const Eigen::Vector3d& sigma, double* chi2, int* dof) {
  for (int i = 0; i < 3; ++i) {
    if (!(sigma(i) > 0)) continue;
    *chi2 += (diff(i) / sigma(i)) * (diff(i) / sigma(i));
    ++*dof;
  }
}

}  // namespace

CalibrationDifference calibration_difference(const CalibrationResult& a, const CalibrationResult& b) {
  CalibrationDifference out;
  for (const MatchedCamera& m : match_cameras(a, b, "the other calibration")) {
    const CameraCalibration& ca = *m.a;
    const CameraCalibration* cb = m.b;
    CameraDifference d;
    d.name = ca.name;
    d.rotation_deg = (rotation_to_angle_axis(ca.R) - rotation_to_angle_axis(cb->R)) * 180 / M_PI;
    d.rotation_sigma_deg =
        (ca.sigma.rotation_deg.array().square() + cb->sigma.rotation_deg.array().square()).sqrt();
    d.t_mm = ca.t_mm - cb->t_mm;
    d.t_sigma_mm = (ca.sigma.t_mm.array().square() + cb->sigma.t_mm.array().square()).sqrt();
    d.angle_deg = rotation_distance_deg(ca.R, cb->R);
    d.distance_mm = d.t_mm.norm();
    d.centre_distance_mm = (camera_centre_mm(*cb) - camera_centre_mm(ca)).norm();
    add_chi2(d.rotation_deg, d.rotation_sigma_deg, &d.chi2, &d.dof);
    add_chi2(d.t_mm, d.t_sigma_mm, &d.chi2, &d.dof);
    out.chi2 += d.chi2;
    out.dof += d.dof;
    out.cameras.push_back(d);
  }
  out.index = a.refractive_index.value - b.refractive_index.value;
  out.index_sigma = std::hypot(a.refractive_index.sigma, b.refractive_index.sigma);
  if (out.index_sigma > 0) {
    out.chi2 += (out.index / out.index_sigma) * (out.index / out.index_sigma);
    ++out.dof;
  }
  return out;
}

}  // namespace rigcal
