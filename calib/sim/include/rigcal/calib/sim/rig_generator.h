#pragma once
// The simulator's ground-truth rig (docs/simulator.md, "Generator"): every camera's intrinsics
// and pose, the glass, and the board's rest pose the cameras are aimed at. Either generated from
// the rig file or taken from a calibration.yaml-shaped truth file.
//
// Generator. The board rests in its own frame (print z = 0, glass 0 <= z <= d). Front cameras
// sit on the print side (z < 0), back cameras beyond the glass (z > d), each at a distance drawn
// from [min_distance_mm, max_distance_mm] from the board centre, off the board normal by an angle
// from [min_off_axis_deg, max_off_axis_deg] (a lone camera on its side: [0, max_single_off_axis_deg]),
// the cameras of one side spread evenly in azimuth round the normal (with jitter), each looking at
// the board centre with its image y axis along the board's +y (front cameras see the board
// right-handed, back cameras mirrored) rolled by up to max_roll_deg: the paper's section 4.1
// geometry (300-400 mm, angles within +-15 deg of the nominal view and spread between cameras).
// A board too large for that range (some camera does not see it at rest with rest_headroom of
// its size to spare on every side) moves every camera of the rig out by the same factor, in 5 %
// steps, so that the board can still tilt and shift in view (the shipped opaque stereo rig's 9x6
// board of 25 mm squares, and the 28x17 board of the 20-camera array).
// Intrinsics scale the paper's camera (f = 2604 px at 2592 px width) to the image size, with
// focal length, principal point and a small barrel distortion drawn per camera.

#include <cstdint>
#include <string>
#include <vector>

#include "rigcal/calib/formats/calibration_file.h"
#include "rigcal/calib/formats/rig_config.h"
#include "rigcal/calib/geometry/camera_model.h"
#include "rigcal/calib/geometry/pose.h"

namespace rigcal {

struct SimCamera {
  std::string name;
  Side side = Side::kFront;
  CameraIntrinsics intrinsics;
  Pose camera_from_master;  // X_camera = R X_master + t (calibration.yaml's R, t_mm)
};

struct SimRig {
  std::vector<SimCamera> cameras;  // in the rig file's order
  int master = 0;
  int cols = 0;  // inner corners
  int rows = 0;
  double square_mm = 0;
  double margin_mm = 0;  // white margin round the checker pattern
  double thickness_mm = 0;
  double refractive_index = 1.5;
  Pose rest_master_from_board;  // X_master = R X_board + t with the board at rest

  // The centre of the inner-corner grid, in board coordinates.
  Eigen::Vector3d board_centre() const;
};

struct RigGeneratorOptions {
  double min_distance_mm = 300;
  double max_distance_mm = 400;
  double min_off_axis_deg = 12;
  double max_off_axis_deg = 25;
  double max_single_off_axis_deg = 10;
  double azimuth_jitter_deg = 10;
  double max_roll_deg = 10;
  double reference_width_px = 2592;  // the paper's camera
  double reference_focal_px = 2604;
  double focal_spread = 0.02;      // relative, uniform +-
  double principal_spread = 0.01;  // of the image size, uniform +-
  double margin_squares = 1.0;     // white margin, in squares
  double rest_headroom = 0.05;     // of the board's larger side, round the print at rest
};

// Intrinsics of one camera drawn for its image size (see the header comment).
CameraIntrinsics generate_intrinsics(int width, int height, std::uint64_t seed,
                                     const RigGeneratorOptions& options = {});

// Throws std::invalid_argument when the rig has no cameras or no valid master.
SimRig generate_sim_rig(const RigConfig& rig, std::uint64_t seed, const RigGeneratorOptions& options = {});

// The cameras of `truth` (matched by name to the rig's, which must all be there with the rig's
// image size), its glass (thickness and index values), and a rest pose for the board: the first
// set's board pose when the file has sets, else where the optical axes meet. Throws std::invalid_argument
// naming the camera on a mismatch.
SimRig sim_rig_from_truth(const RigConfig& rig, const CalibrationResult& truth,
                          const RigGeneratorOptions& options = {});

// Camera centre in board coordinates for a board pose in master coordinates.
Eigen::Vector3d camera_centre_in_board(const SimCamera& camera, const Pose& master_from_board);

// The calibration.yaml-shaped truth of a rig and the board poses of its sets (ids and poses in
// the same order); n and d marked as not estimated.
CalibrationResult sim_rig_to_calibration(const SimRig& rig, const std::vector<int>& set_ids,
                                         const std::vector<Pose>& master_from_board);

}  // namespace rigcal
