#pragma once
// The 3D acceptance test of a calibrated rig (docs/measurement.md, "The 3D acceptance test"), after
// VDI/VDE 2634 Part 1 and the paper's Fig. 13: every pair of cameras that saw a global set
// triangulates the board's corners (a back camera through the board's own glass), and the result
// is compared with the board's nominal geometry:
//   length error  L_ij - L0_ij over every corner pair on a row, a column or a diagonal, from one
//                 square to the whole board;
//   shape error   |X_i - (R p_i + t)| after the rigid best fit (R, t) of the nominal corners p_i.
// Beside each, what the rig's uncertainty predicts for it (triangulation.h's covariance, pixel noise
// and calibration): for a length with direction g,
//   sigma_L^2 = g^T (C_i + C_j) g + |g^T (S_i - S_j) L|^2,   Sigma_theta = L L^T,
// the calibration part shared by the two corners (the same cameras measured both); for the shape,
// E sum |r_i|^2 = tr((I - H) Sigma) with H the projection onto the six rigid motions G_i = [I, -[p_i]x].

#include <Eigen/Core>
#include <vector>

#include "rigcal/calib/formats/calibration_file.h"
#include "rigcal/calib/geometry/pose.h"
#include "rigcal/calib/measure/measurement_rig.h"

namespace rigcal {

struct BoardGrid {
  int cols = 0;  // inner corners along x; corner id j*cols + i sits at (i s, j s, 0)
  int rows = 0;
  double square_mm = 0;
};

struct CameraCorners {
  int camera = 0;  // index into MeasurementRig::cameras
  std::vector<int> ids;
  std::vector<Eigen::Vector2d> pixels;
};

// One global set: the board's pose (its glass is the plate the back cameras look through) and what
// each camera saw of it.
struct BoardSet {
  int set = 0;
  Pose master_from_board;
  std::vector<CameraCorners> views;
  // Measured with this rig instead of validate_3d's (held-out sets: the rig fitted without them).
  const MeasurementRig* rig = nullptr;
};

struct Validation3dOptions {
  double pixel_sigma_px = 0;            // <= 0: the rig's
  bool calibration_uncertainty = true;  // false: predict from pixel noise only
  int min_common_corners = 6;           // a pair's view of a set needs this many corners in common
};

// RMS of the length error per nominal length, one square wide bins: what the report plots.
struct LengthErrorCurve {
  std::vector<double> nominal_mm;  // bin centres
  std::vector<double> rms_mm;
  std::vector<double> predicted_rms_mm;
};

struct Validation3dResult {
  Validation3d figures;                  // calibration.yaml's validation_3d (without held_out)
  std::vector<LengthErrorCurve> curves;  // parallel to figures.pairs
  LengthErrorCurve all;
  int failed_points = 0;  // corners that would not triangulate (left out of the figures)
};

// Runs in parallel on the calling TBB arena (rigcal-run's threads); the figures do not depend on
// the thread count.
Validation3dResult validate_3d(const MeasurementRig& rig, const BoardGrid& board,
                               const std::vector<BoardSet>& sets, const Validation3dOptions& options = {});

}  // namespace rigcal
