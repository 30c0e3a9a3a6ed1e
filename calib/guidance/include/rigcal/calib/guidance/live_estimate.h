#pragma once
// The live estimate behind the operator's guidance (docs/guidance.md): after every committed set
// the joint problem (rig_calibration.h, every camera's intrinsics with the rig) is re-solved from
// the last solution, and what the operator needs is published: the 1 sigma of every camera's pose
// and intrinsics and of the glass, against the rig file's quality.target_sigma_* targets, whether
// they are all met ("enough"), which parameter holds the session back, and the board pose to show
// next, chosen by the covariance predicted after adding it (predicted_covariance.h), without
// rendering an image or solving again.
//
// Typical use (the daemon, after every committed set):
//   LiveEstimator live(rig);
//   live.add(set);                         // the corners its board check found
//   const LiveUncertainty& u = live.update();
//   PoseSuggestion next = live.suggest_global(64, seed);

#include <Eigen/Core>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "rigcal/calib/formats/rig_config.h"
#include "rigcal/calib/geometry/pose.h"
#include "rigcal/calib/sim/board_pose_sampler.h"
#include "rigcal/calib/solve/rig_calibration.h"

namespace rigcal {

// The corners of one committed set, as the daemon's board check found them.
struct LiveSet {
  int set = 0;                        // the set id (session numbering)
  bool intrinsic = false;             // an intrinsic set of `camera`
  int camera = -1;                    // intrinsic sets: index into the rig's cameras
  std::vector<RigObservation> views;  // global: one per camera that found the board (set = set id);
                                      // intrinsic: exactly one
};

struct LiveCameraSigma {
  std::string name;
  bool master = false;
  double position_mm = 0;      // largest 1 sigma of tx, ty, tz (0 for the master)
  double orientation_deg = 0;  // largest 1 sigma of rx, ry, rz in degrees (0 for the master)
  double focal_px = 0;         // largest 1 sigma of fx, fy (0 when the intrinsics are fixed)
  double principal_px = 0;     // largest 1 sigma of cx, cy
  bool met = true;             // every target that applies to this camera is met
};

// kRejected: a solution exists but fails the quality gate (quality_gate.h, the same as
// rigcal-run's): its figures are not to be trusted, and `message` with `suspect_sets` says why.
enum class LiveState { kWaiting, kSolved, kFailed, kRejected };
const char* to_string(LiveState state);  // "waiting", "solved", "failed", "rejected"

struct LiveUncertainty {
  LiveState state = LiveState::kWaiting;
  std::string
      message;  // waiting/failed/rejected: why, naming the camera ("cam3 has 2 usable views; it needs 3")
  // rejected: the sets to look at (and delete or retake), ascending, and the cameras concerned;
  // solved: the views the solve took out as inconsistent (the solution stands without them).
  std::vector<int> suspect_sets;
  std::vector<std::string> suspect_cameras;
  int global_sets = 0;  // sets the figures are computed from
  int intrinsic_sets = 0;
  double rms_px = 0;
  double solve_ms = 0;  // wall time of the update (solve + covariance)
  bool index_estimated = false;
  double index = 0, index_sigma = 0;
  bool thickness_estimated = false;
  double thickness_mm = 0, thickness_sigma_mm = 0;
  std::vector<LiveCameraSigma> cameras;  // parallel to the rig's cameras
  bool has_targets = false;              // the rig file sets at least one quality.target_sigma_*
  bool enough = false;                   // has_targets and every target met
  std::string limiting;                  // the parameter furthest above its target, e.g.
                                         // "cam3 position 0.031 mm (target 0.020 mm)"; empty when enough
};

// A board pose to show next, with what it is predicted to give.
struct PoseSuggestion {
  bool valid = false;
  bool intrinsic = false;
  int camera = -1;            // intrinsic suggestions: the camera
  Pose board_pose;            // global: master_from_board; intrinsic: camera_from_board of that camera
  LiveUncertainty predicted;  // the uncertainty predicted after adding this pose
  // Per camera (parallel to the rig's cameras): the outline of the board's checker area (its 4
  // outer corners of the inner-corner grid, in order) in full-resolution pixels, through the glass
  // for a back camera; empty for a camera that would not see it.
  std::vector<std::vector<Eigen::Vector2d>> outline;
  double score = 0;  // the candidate's score (lower is better; docs/guidance.md, "Scoring")
};

// The candidates' ranges: wider than the simulator's defaults (tilt up to 40 deg, shifts up to
// 40 mm in the plane and 50 mm along the normal), as long as every camera sees the whole print: the
// poses an operator would not think of are the ones a suggestion can add.
BoardPoseSamplerOptions suggestion_sampler_options();

// Guards the last solution so that every update starts from it (warm start).
class LiveEstimator {
 public:
  explicit LiveEstimator(const RigConfig& rig);
  void add(LiveSet set);     // replaces a set with the same (set, intrinsic)
  void remove(int set);      // a deleted set
  LiveUncertainty update();  // re-solve from the last solution; never throws
  const LiveUncertainty& last() const;
  // Candidates from the simulator's pose sampler about the current solution; the best by the
  // predicted covariance (information added to the current normal equations). !valid before a
  // first solution exists.
  PoseSuggestion suggest_global(int candidates, std::uint64_t seed) const;
  PoseSuggestion suggest_intrinsic(int camera, int candidates, std::uint64_t seed) const;
  // The board's pose in the master frame from the corners some cameras see now (PnP with the
  // current estimate); nullopt before a first solution or when no camera gives a pose. And the
  // board poses of the global sets of the current solution, for near-duplicate checks.
  std::optional<Pose> locate_board(const std::vector<RigObservation>& views) const;
  std::vector<std::pair<int, Pose>> global_set_poses() const;

  // Beyond the daemon's needs (tests, bench): the covariance predicted after adding a global set
  // with the board at `master_from_board` (every camera that would see the whole board), or an
  // intrinsic set of `camera` with the board at `camera_from_board`, in the layout of the
  // solution's RigCovariance (invalid before a first solution). And the current solution itself.
  RigCovariance predicted_global_covariance(const Pose& master_from_board) const;
  RigCovariance predicted_intrinsic_covariance(int camera, const Pose& camera_from_board) const;
  const std::optional<RigSolution>& solution() const { return solution_; }
  const RigProblem& problem() const { return problem_; }

 private:
  RigProblem build_problem() const;
  RigState warm_start(const RigProblem& problem) const;

  RigConfig rig_;
  RigSolveOptions options_;
  BoardPoseSamplerOptions sampler_;  // the candidates' ranges: suggestion_sampler_options()
  std::map<std::pair<int, bool>, LiveSet> sets_;
  RigProblem problem_;  // of the last solution
  std::optional<RigSolution> solution_;
  LiveUncertainty last_;
};

}  // namespace rigcal
