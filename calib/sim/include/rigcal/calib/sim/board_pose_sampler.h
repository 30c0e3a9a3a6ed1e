#pragma once
// Board poses for simulated sets (docs/simulator.md, "Board poses").
//
// Global sets: the board moves about its rest pose (rig_generator.h), tilted about an in-plane
// axis whose direction is stratified over the sets (set k of N gets a direction in the k-th
// sector) by an angle drawn from [min_tilt_deg, max_tilt_deg], spun about its normal and
// shifted; a pose is kept only when every camera sees the whole print (checker and white margin)
// inside its image with margin_px to spare, from its own side of the glass. Attempts are bounded:
// when a set cannot be placed, the error names the camera that failed most often, and a camera
// that saw the board in no attempt at all is reported as pointing away.
//
// Intrinsic sets: the print faces the one camera (even a back camera, which then sees it
// directly), at the camera's rest distance scaled by [0.8, 1.1], its centre on the ray of a
// pixel drawn in the central part of the image, tilted by up to max_intrinsic_tilt_deg in a
// stratified direction.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "rigcal/calib/geometry/pose.h"
#include "rigcal/calib/sim/rig_generator.h"
#include "rigcal/calib/sim/sim_random.h"

namespace rigcal {

struct BoardPoseSamplerOptions {
  double min_tilt_deg = 5;
  double max_tilt_deg = 25;
  double max_spin_deg = 10;
  double max_shift_mm = 20;        // in the board plane
  double max_depth_shift_mm = 30;  // along the normal
  double margin_px = 10;           // the whole print stays this far inside every image
  double max_view_angle_deg = 65;  // between a camera's view of the board centre and the normal
  double max_intrinsic_tilt_deg = 35;
  int max_attempts = 400;  // per set
};

// Image of a point on the print (board coordinates, z = 0), through the glass when the camera is
// beyond it; false when it does not project into the camera. Exact refraction in the plane of
// incidence, solved by bisection (independent of the renderer's inverse path).
bool project_print_point(const CameraIntrinsics& intrinsics, const Pose& camera_from_board,
                         double thickness_mm, double refractive_index, const Eigen::Vector2d& board_xy,
                         Eigen::Vector2d* px);

// Whether the camera sees the whole print with margin_px to spare; when `required_side` is given
// the camera must also be on that side of the glass. On false, *why says what failed.
bool print_fully_visible(const SimRig& rig, int camera, const Pose& camera_from_board, double margin_px,
                         double max_view_angle_deg, const Side* required_side, std::string* why = nullptr);

// Board-to-master poses of `count` global sets. Throws std::invalid_argument naming the camera
// when a set cannot be placed within max_attempts.
std::vector<Pose> sample_global_board_poses(const SimRig& rig, int count, SimRng& rng,
                                            const BoardPoseSamplerOptions& options = {});

// Board-to-master poses of `count` intrinsic sets of one camera (print facing it).
std::vector<Pose> sample_intrinsic_board_poses(const SimRig& rig, int camera, int count, SimRng& rng,
                                               const BoardPoseSamplerOptions& options = {});

}  // namespace rigcal
