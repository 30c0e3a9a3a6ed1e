#pragma once
// One point from its pixels in two or more calibrated cameras, with its covariance
// (docs/measurement.md, "Triangulation").
//
// The point X minimises its reprojection error sum_i |u_i - pi_i(X)|^2 (pi_i: rig_point_projection.h,
// through the glass plate for a back camera when one is given), not the rays' midpoint: only the
// reprojection error weighs each camera by what its pixels say. The start is linear (the point
// nearest every straight ray), then Levenberg-Marquardt on X.
//
// Covariance, to first order at the solution, with J = d pi / d X (2m x 3) and J_theta = d pi /
// d theta over the calibration parameters theta of the cameras used (and n, d for a plate of the
// calibration's glass):
//   pixel noise:  C_pixel = sigma^2 (J^T J)^-1,
//   calibration:  dX/dtheta = S = -(J^T J)^-1 J^T J_theta,  C_calibration = S Sigma_theta S^T,
// the two independent (the measurement's pixels are not the calibration's). S is kept: two points
// measured with the same cameras share their calibration error, so a length's uncertainty needs
// it (validation_3d.h).

#include <Eigen/Core>
#include <stdexcept>
#include <vector>

#include "rigcal/calib/measure/measurement_rig.h"
#include "rigcal/calib/measure/rig_point_projection.h"

namespace rigcal {

struct PointObservation {
  int camera = 0;  // index into MeasurementRig::cameras
  Eigen::Vector2d px = Eigen::Vector2d::Zero();
};

struct TriangulationOptions {
  double pixel_sigma_px = 0;            // <= 0: the rig's (MeasurementRig::pixel_sigma_px)
  bool calibration_uncertainty = true;  // false: the pixel term only
  // false: only the sensitivity S, not S Sigma S^T (for callers that combine points themselves).
  bool calibration_covariance = true;
  const GlassPlate* plate = nullptr;       // seen through by the back cameras
  const Eigen::Vector3d* start = nullptr;  // a start near the point; else the linear one
  int max_iterations = 50;
};

struct TriangulatedPoint {
  Eigen::Vector3d X_mm = Eigen::Vector3d::Zero();  // master frame
  Eigen::Matrix3d covariance_pixel = Eigen::Matrix3d::Zero();
  // false: no calibration term (not asked for, or the calibration carries no covariance).
  bool has_calibration_term = false;
  Eigen::Matrix3d covariance_calibration = Eigen::Matrix3d::Zero();
  double rms_px = 0;  // RMS of the reprojection residual norms
  int cameras = 0;    // distinct cameras used
  // S = dX/dtheta over `parameters` (rows of MeasurementRig::covariance), with the calibration term.
  Eigen::Matrix<double, 3, Eigen::Dynamic> sensitivity;
  std::vector<int> parameters;

  Eigen::Matrix3d covariance() const { return covariance_pixel + covariance_calibration; }
};

// Why a point cannot be triangulated; the message says what to look at.
class TriangulationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

TriangulatedPoint triangulate_point(const MeasurementRig& rig,
                                    const std::vector<PointObservation>& observations,
                                    const TriangulationOptions& options = {});

}  // namespace rigcal
