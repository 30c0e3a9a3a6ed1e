#pragma once
// The rig problem's data: the cameras, the board, the glass, what every camera saw in every set,
// and a state of every unknown (rig_calibration.h solves it; view_consistency.h and
// camera_move_detection.h question its views).

#include <Eigen/Core>
#include <string>
#include <vector>

#include "rigcal/calib/formats/rig_config.h"
#include "rigcal/calib/geometry/camera_model.h"
#include "rigcal/calib/geometry/pose.h"

namespace rigcal {

struct RigCamera {
  std::string name;
  Side side = Side::kFront;
  CameraIntrinsics intrinsics;  // width/height bound the valid corner positions
};

struct RigBoard {
  int cols = 0;  // inner corners along x; corner id = j*cols + i sits at (i s, j s, 0)
  int rows = 0;
  double square_mm = 0;
  Eigen::Vector3d corner(int id) const { return {(id % cols) * square_mm, (id / cols) * square_mm, 0.0}; }
  int num_corners() const { return cols * rows; }
};

struct RigGlass {
  double thickness_mm = 0;  // d; 0: an opaque board (every camera projects directly)
  double index = 1.5;       // n: starting value when estimated, the value used otherwise
  bool estimate_index = true;
  bool estimate_thickness = false;
};

// The corners one camera saw in one global set. ids are board-frame corner ids (the rig-wide
// numbering of board_detector.h, so front and back cameras agree); pixels[k] belongs to ids[k].
struct RigObservation {
  int set = 0;     // global set id (any integers; they need not be contiguous)
  int camera = 0;  // index into RigProblem::cameras
  std::vector<int> ids;
  std::vector<Eigen::Vector2d> pixels;
};

struct RigProblem {
  std::vector<RigCamera> cameras;
  int master = 0;
  RigBoard board;
  RigGlass glass;
  std::vector<RigObservation> observations;
  // Direct views of the print by one camera in its intrinsic sets (the print facing it, so even a
  // back camera sees it unrefracted); `set` is the intrinsic set's id. Each has a board pose of
  // its own relative to its camera. They inform only the intrinsics, so the solve uses them only
  // when it estimates the intrinsics (RigSolveOptions::refine_intrinsics).
  std::vector<RigObservation> intrinsic_observations;
};

// A state of every unknown: what the initialisation produces and the solver refines.
struct RigState {
  std::vector<Pose> camera_from_master;  // per camera; the master's is the identity
  std::vector<int> set_ids;              // ascending
  std::vector<Pose> master_from_board;   // per set, parallel to set_ids
  double index = 1.5;
  double thickness_mm = 0;
  std::vector<CameraIntrinsics> intrinsics;  // per camera
  // Board -> camera per intrinsic observation, parallel to RigProblem::intrinsic_observations;
  // a non-finite t marks a view without a pose (its PnP failed), which the solve leaves out.
  std::vector<Pose> intrinsic_camera_from_board;

  int set_position(int set_id) const;  // index into set_ids, -1 when absent
};

// The camera sees the print through glass of thickness > 0 (and the solve models refraction).
inline bool sees_through_glass(const RigProblem& problem, int camera, bool model_refraction) {
  return model_refraction && problem.cameras[camera].side == Side::kBack && problem.glass.thickness_mm > 0;
}

}  // namespace rigcal
