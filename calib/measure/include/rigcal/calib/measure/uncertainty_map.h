#pragma once
// What the rig's uncertainty means where a user measures (docs/measurement.md, "Uncertainty
// maps"): per pair of cameras, the predicted 3D sigma of a point triangulated by the pair over
// planes through the volume the board swept; per camera, the projection's sigma over its image
// from the calibration's covariance alone (mrcal's uncertainty heat map). Points are in air: the
// board is gone when the rig measures.

#include <Eigen/Core>
#include <string>

#include "rigcal/calib/geometry/pose.h"
#include "rigcal/calib/measure/measurement_rig.h"

namespace rigcal {

// sigma_mm(row, col) belongs to the plane point of cell (col, row): x from x0 to x1, y from y0 to
// y1 in the plane's frame (z = 0); NaN where a camera does not see the point.
struct PlaneMap {
  Pose master_from_plane;
  double x0 = 0, x1 = 0, y0 = 0, y1 = 0;
  Eigen::MatrixXd sigma_mm;
};

// The 3D sigma (square root of the covariance's trace: pixel noise at the rig's sigma and the
// calibration's uncertainty) of points measured by cameras a and b on a cells x cells grid.
PlaneMap pair_uncertainty_map(const MeasurementRig& rig, int a, int b, const Pose& master_from_plane,
                              double x0, double x1, double y0, double y1, int cells);

// The projection's sigma in px (the larger axis of its 2x2 covariance) of points at distance_mm
// in front of camera k, on a cells_x x cells_y grid over the image, from the calibration's
// covariance of the camera's intrinsics and pose alone; empty without a covariance.
Eigen::MatrixXd projection_uncertainty(const MeasurementRig& rig, int camera, double distance_mm, int cells_x,
                                       int cells_y);

}  // namespace rigcal
