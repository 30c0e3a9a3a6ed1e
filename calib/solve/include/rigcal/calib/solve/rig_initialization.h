#pragma once
// Initial values for the rig's global bundle adjustment (the paper's section 3.2, eqs 12-13;
// docs/method.md, "Initialisation"), from any board poses, without hand-tuned starting values:
//   1. per view, PnP (IPPE) on undistorted corners, refraction ignored: board -> camera;
//   2. per camera pair seen in a common set, the relative pose of every such set (eq. 12; eq. 13
//      with R' = I, T' = 0, see below), robustly averaged;
//   3. cameras chained to the master along a spanning tree of the co-visibility graph (the
//      best-connected pairs first);
//   4. each set's board pose from the master if it saw the set, else from a camera that did.
//
// The paper's auxiliary frame (R', T' of eq. 13) maps the board frame a back camera's PnP
// returns into the front (master) board frame. Our corner ids are rig-wide: the detector numbers
// a back camera's corners by the same board-frame ids (board_detector.h), and the 3D corner used
// for PnP is the same (i s, j s, 0) for either side. PnP of a back camera therefore already
// returns the board -> camera transform of the one board frame, R' = I and T' = 0. (The glass
// shifts the apparent corners by about d (1 - 1/n) along the view; PnP absorbs it into the
// camera's position and the bundle adjustment removes it.)

#include <string>
#include <vector>

#include "rigcal/calib/solve/rig_calibration.h"

namespace rigcal {

struct ViewPose {
  int set = 0;
  int camera = 0;
  Pose camera_from_board;
  double rms_px = 0;  // PnP reprojection rms (pinhole, no refraction)
};

// Robust mean of rotations: chordal L2 mean (projected arithmetic mean of the matrices) of those
// within 3 MAD of the angular distance to a first chordal mean.
Eigen::Matrix3d robust_rotation_mean(const std::vector<Eigen::Matrix3d>& rotations);
// The median: the middle value, the mean of the middle two for an even count. Not for none.
double median(std::vector<double> values);
// Component-wise median.
Eigen::Vector3d component_median(std::vector<Eigen::Vector3d> vectors);

// Step 1 for every observation with at least 4 corners. Views whose PnP fails are omitted and
// listed in *warnings.
std::vector<ViewPose> pnp_views(const RigProblem& problem, std::vector<std::string>* warnings);

// Steps 1-4. Throws RigCalibrationError (validate_rig_problem's classes, kInitialisationFailed).
RigState initialize_rig(const RigProblem& problem, std::vector<std::string>* warnings = nullptr);

}  // namespace rigcal
