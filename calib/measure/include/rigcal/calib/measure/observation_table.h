#pragma once
// The files of rigcal-triangulate (docs/formats.md, "Observations and points"): OBS.csv in, one row
// per observation (header point,camera,u,v; a point's rows need not be adjacent), POINTS.csv out, one
// row per point in the master camera's frame.

#include <string>
#include <vector>

#include "rigcal/calib/measure/measurement_rig.h"
#include "rigcal/calib/measure/triangulation.h"

namespace rigcal {

struct ObservedPoint {
  std::string name;
  int line = 0;  // the file line of its first observation
  std::vector<PointObservation> observations;
};

// In file order of each point's first row. Throws MeasurementError "<path>:<line>: ..." for a
// missing column, a non-numeric or non-finite value, or a camera the calibration does not name.
std::vector<ObservedPoint> read_observations(const std::string& path, const MeasurementRig& rig);

// POINTS.csv: point,x_mm,y_mm,z_mm,sigma_x_mm,sigma_y_mm,sigma_z_mm,rms_px,cameras, and with
// full_covariance the six entries cov_xx_mm2, cov_xy_mm2, cov_xz_mm2, cov_yy_mm2, cov_yz_mm2,
// cov_zz_mm2 of the combined covariance. Numbers as the shortest text that reads back exact.
std::string points_csv(const std::vector<ObservedPoint>& points,
                       const std::vector<TriangulatedPoint>& results, bool full_covariance);

}  // namespace rigcal
