#pragma once
// A few views of one global set re-fitted on their own, every parameter but the board's pose (and
// optionally one camera's pose relative to the master) held at a state: what a single view says
// the board's pose was, and what a single set says a camera's pose is. Both are questions the
// rig solve asks of its own views (view_consistency.h, camera_move_detection.h), so the error term
// is the solve's own (closed_form_reprojection_cost.h), refraction included.
//
// With V the views, the fit minimises eq. (14) restricted to them,
//   sum_v sum_k || x_vk - pi_v(P_v B X_k) ||^2   over B (and P_c of the free camera c),
// from the state's B and P_c. Its Gauss-Newton information J^T J at the minimum, at 1 px of noise,
// gives the free camera's 6x6 covariance with the board pose eliminated:
//   Sigma_c = (H_cc - H_cb H_bb^-1 H_bc)^-1,
// and the views' error fields (view_error_field.h) add tau^2 [H^-1 M H^-1]_cc to it.

#include <Eigen/Core>
#include <vector>

#include "rigcal/calib/geometry/pose.h"
#include "rigcal/calib/solve/rig_problem.h"

namespace rigcal {

struct SetPoseFit {
  bool ok = false;  // false: the views do not determine the free poses, or the fit failed
  Pose master_from_board;
  Pose camera_from_master;  // of the free camera; its state value when there is none
  double rms_px = 0;        // over the fitted views' corners
  int corners = 0;
  // Of the free camera's [rx, ry, rz, tx, ty, tz] (pose_to_params of camera_from_master), at 1 px
  // of pixel noise; zero without a free camera.
  Eigen::Matrix<double, 6, 6> camera_covariance = Eigen::Matrix<double, 6, 6>::Zero();
  // The same at 1 px of each view's error field coefficients (tau) and no corner noise.
  Eigen::Matrix<double, 6, 6> camera_covariance_field = Eigen::Matrix<double, 6, 6>::Zero();
};

// `views`: indices into problem.observations, all of one set present in `state`; `free_camera`:
// a non-master camera among them whose pose is fitted too, or -1. Corners that `skip` marks
// (parallel to problem.observations, per corner; may be empty) are left out.
SetPoseFit fit_set_pose(const RigProblem& problem, const RigState& state, bool model_refraction,
                        const std::vector<int>& views, int free_camera,
                        const std::vector<std::vector<bool>>& skip = {});

}  // namespace rigcal
