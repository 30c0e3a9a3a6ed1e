#pragma once
// A camera that moved during the session (knocked, a loose mount, a lens creeping with heat): a
// step, in set order, of its pose relative to the master.
//
// Every global set that camera c and another camera saw is its own small measurement of c's pose
// relative to the master: the set's views (c's, the master's and those with the most corners, at
// most four) re-fitted alone (set_pose_fit.h) over the board's pose and c's pose P_c, every other
// parameter at the solution, give x_s (6) with covariance C_s, of the corners' noise and of the
// views' error fields (view_error_field.h): one view fixes c's pose so tightly that a field of a
// few thousandths of a pixel, which independent noise cannot describe, is its largest error. In
// the tangent space of the solution's pose P_c^0,
//   x_s = [log(R_s R_0^T), t_s - t_0],
// so that a camera turned by 180 deg (a back camera) does not wrap. Without a move the x_s scatter
// about one mean; after a move at set m they scatter about another. For every split m, with W_s =
// C_s^-1, the weighted means x_L, x_R of the two sides and
//   T_m = (x_R - x_L)^T (W_L^-1 + W_R^-1)^-1 (x_R - x_L) / v,   W_L = sum_{s<m} W_s, ...
// is chi-square with 6 degrees of freedom when nothing moved. v >= 1 is the sets' own scatter
// about their side's mean, median(chi2_s) / 5.348 (the median of chi-square 6), so that a
// covariance that underrates the real scatter (model errors, a real lens) raises the bar instead of
// the alarm rate. A split counts only when two thirds of each side's sets lie nearer their own
// side's mean than the other's: a bias that depends on the board's pose, shared by a few sets
// captured one after the other, otherwise passes for a step (a rendered session, seed 19 of the
// quarter-size paper rig: cam3 "moved" by 0.035 mm after set 4, where sets 1-2 sided with 5-20). A set whose
// chi2_s / v exceeds the threshold on its own (a bad view, which view_consistency.h names) is left out of
// both means. The move is the split of the largest T; it is reported when T exceeds the threshold (40: 5e-7
// per split for chi-square 6), with at least min_sets sets on either side.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "rigcal/calib/solve/rig_problem.h"
#include "rigcal/calib/solve/view_error_field.h"

namespace rigcal {

struct CameraMove {
  int camera = 0;
  int last_set_before = 0;  // set ids
  int first_set_after = 0;
  int sets_before = 0;  // the sets each side's mean is taken over
  int sets_after = 0;
  double translation_mm = 0;  // of the camera's centre in the master frame
  double rotation_deg = 0;
  double statistic = 0;  // T of the split
};

struct CameraMoveOptions {
  double threshold = 40;
  int min_sets = 3;
  // The share of each side's sets that must lie nearer their own side's mean than the other's:
  // a step the sets themselves take (test_split).
  double own_side_fraction = 2.0 / 3;
};

// One set's measurement of a camera's pose, in the tangent space described above.
struct SetCameraPose {
  int set = 0;
  Eigen::Matrix<double, 6, 1> x = Eigen::Matrix<double, 6, 1>::Zero();
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Identity();
};

// The step of largest T in a sequence (in set order); statistic 0 and no sets when there is none
// to test (fewer than 2 min_sets measurements). `reference` is P_c^0, for the move in mm and deg.
CameraMove find_camera_step(const std::vector<SetCameraPose>& sequence, const Pose& reference,
                            const CameraMoveOptions& options);

// Every non-master camera's per-set measurements, at the solution `state` with the pixel errors
// `errors`; views that `skip_view` marks (parallel to problem.observations) are left out, except
// the camera's own, which the step test's own outlier rule judges.
std::vector<SetCameraPose> set_camera_poses(const RigProblem& problem, const RigState& state,
                                            bool model_refraction, int camera, const PixelErrorModel& errors,
                                            const std::vector<bool>& skip_view);

// The cameras whose step passes the threshold, by camera. One at a time, the most significant
// first: a moved camera's views shift the board poses the other cameras' per-set measurements lean
// on, so once it is found its views leave their fits (and a moved master shows as every camera
// moving at the same set).
std::vector<CameraMove> detect_camera_moves(const RigProblem& problem, const RigState& state,
                                            bool model_refraction, const PixelErrorModel& errors,
                                            const std::vector<bool>& skip_view,
                                            const CameraMoveOptions& options);

// "cam3 moved between sets 10 and 11: 0.30 mm, 0.04 deg (T = 812; 10 sets before, 10 after)".
std::string describe_camera_move(const RigProblem& problem, const CameraMove& move);

}  // namespace rigcal
