#pragma once
// Renders a complete recorded session of the glass board (docs/simulator.md): the session
// directory in the layout the daemon writes (session.h, via SessionWriter) and the ground truth
// in the calibration.yaml shape (calibration_file.h).

#include <Eigen/Core>
#include <cstdint>
#include <string>

#include "rigcal/calib/formats/calibration_file.h"
#include "rigcal/calib/formats/session.h"
#include "rigcal/calib/geometry/pose.h"
#include "rigcal/calib/sim/rig_generator.h"

namespace rigcal {

struct SimSessionOptions {
  std::string rig_path;        // rig.yaml
  std::string out_dir;         // the session directory to create
  std::string truth_out;       // where truth.yaml goes; empty: <out_dir>/truth.yaml
  std::string truth_in;        // optional calibration.yaml-shaped file giving the cameras' truth
  std::string replay_rig_out;  // optional: a rig.yaml whose fake cameras replay the session
  int global_sets = 20;        // sets seen by every camera
  int intrinsic_sets = 15;     // per camera, the print facing that camera
  std::uint64_t seed = 1;
  double noise_sigma = 1.0;    // read noise, DN (8-bit scale); shot noise comes on top
  double blur_sigma_px = 0.7;  // optics blur
  double vignetting = 0;       // relative fall-off at the image corners
  int threads = 0;             // 0: all cores
  bool bayer = false;          // BayerRG8 (RGGB) frames instead of Mono8
  bool reflections = false;    // specular blobs, the outliers of real glass
  // Glass wedge (board_renderer.h, BoardAppearance::wedge_deg): the far face tilted by this angle,
  // a model error the calibration does not know of. 0: parallel faces.
  double wedge_deg = 0;
  // A camera knocked mid-session: from global set index after_sets on (0-based, in render order),
  // `camera`'s centre is displaced by centre_mm (master frame) and it turns by rotation_deg (an
  // angle-axis vector in degrees, master frame, about its centre). Its truth after the move goes to
  // moved_truth_out (default <out_dir>/truth-after-move.yaml). Intrinsic sets are not affected.
  std::string move_camera;
  int move_after_sets = 0;
  Eigen::Vector3d move_centre_mm = Eigen::Vector3d::Zero();
  Eigen::Vector3d move_rotation_deg = Eigen::Vector3d::Zero();
  std::string moved_truth_out;
  // A scenario of sim_scenario.h instead of the generator ("" : the generator): its rig and its
  // sets (global_sets board positions; it has no intrinsic sets).
  std::string scenario;
};

// One set of a session: its kind, the camera of an intrinsic set, the board's pose.
struct PlannedSet {
  SetKind kind = SetKind::kGlobal;
  int camera = -1;  // intrinsic sets
  Pose master_from_board;
};

// Every set's board pose, in the order render_session renders them (global sets, then each
// camera's intrinsic sets), from the seed alone: the poses do not depend on the image effects.
// Throws std::invalid_argument naming the camera when a set cannot be placed.
std::vector<PlannedSet> plan_session(const SimRig& sim, int global_sets, int intrinsic_sets,
                                     std::uint64_t seed);

// Throws std::invalid_argument for input that cannot be rendered (a camera that never sees the
// board, a camera inside the glass) and FormatError for a bad rig or truth file.
CalibrationResult render_session(const SimSessionOptions& options);

}  // namespace rigcal
