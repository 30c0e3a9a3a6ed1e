#pragma once
// Auto-capture (docs/daemon.md, "Auto-capture"): decides from the preview detections when a set
// takes itself. It fires when every camera concerned (every camera for a global set, the one
// camera for an intrinsic set) sees the whole board, no corner of any of them moved more than
// still_px between two consecutive detections for still_s, and the pose is not a near-duplicate
// of a set already taken. It fires once per still period: after a capture (or a near-duplicate
// verdict) the board must move (a corner more than still_px, or the board out of view) before it
// can fire again.
//
// The class only decides: the daemon feeds it detections (any thread; the state is guarded),
// asks the near-duplicate question through the callback it passes, and runs the capture.

#include <cstdint>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "rigcal/calib/formats/rig_config.h"
#include "rigcal/calib/solve/rig_calibration.h"

namespace rigcal {

enum class AutoCaptureState { kOff, kNoBoard, kMoving, kStill, kDuplicate, kCaptured };
const char* to_string(AutoCaptureState state);

struct AutoCaptureMode {
  bool enabled = false;
  bool intrinsic = false;
  int camera = -1;  // intrinsic: index into the rig's cameras
};

struct AutoCaptureStatus {
  AutoCaptureMode mode;
  AutoCaptureConfig config;
  AutoCaptureState state = AutoCaptureState::kOff;
  std::string message;
};

// The near-duplicate question about a still board: the views of every camera concerned (set = 0,
// pixels full resolution, ids 0..cols*rows-1). kDeferred: cannot be answered now (the live
// estimate is being updated); asked again at the next detection.
struct DuplicateVerdict {
  enum Kind { kNew, kDuplicate, kDeferred } kind = kNew;
  std::string message;  // kDuplicate: of what ("near-duplicate of set 12 (3.1 mm, 1.2 deg)")
};
using DuplicateCheck = std::function<DuplicateVerdict(const std::vector<RigObservation>& views)>;

// A decision to capture: the views that made it.
struct AutoCaptureFire {
  AutoCaptureMode mode;
  std::vector<RigObservation> views;
  double still_s = 0;  // how long the board had been still
};

class AutoCapture {
 public:
  // camera_names: the rig's cameras (for messages); corners: cols * rows.
  AutoCapture(const AutoCaptureConfig& config, std::vector<std::string> camera_names, int corners);

  // Switches on (global or one camera's intrinsic) or off; forgets the board's motion so far.
  AutoCaptureStatus set_mode(const AutoCaptureMode& mode);

  // One preview detection of `camera` on a frame taken at time_ns (host clock): corners[id] when
  // found (the whole board), empty otherwise. Returns a fire when it completes a still period of
  // an armed board whose pose `check` finds new; the caller then captures and reports the
  // outcome with captured() or failed().
  std::optional<AutoCaptureFire> observe(int camera, std::int64_t time_ns, bool found,
                                         const std::vector<Eigen::Vector2d>& corners,
                                         const DuplicateCheck& check);

  // The outcome of a fire: the set committed, or why no set was taken. Either way the board
  // must move before the next fire.
  void captured(const std::string& message);
  void failed(const std::string& why);

  AutoCaptureStatus status() const;

 private:
  struct Track {
    bool whole = false;
    std::vector<Eigen::Vector2d> corners;
    std::int64_t time_ns = 0;
    std::int64_t still_since_ns = 0;
    double last_motion_px = 0;
  };
  bool concerns(int camera) const;
  void reset_locked();

  mutable std::mutex mutex_;
  AutoCaptureConfig config_;
  std::vector<std::string> names_;
  int corners_ = 0;
  AutoCaptureMode mode_;
  std::vector<Track> tracks_;
  bool armed_ = true;  // false after a fire or a duplicate verdict, until the board moves
  AutoCaptureState state_ = AutoCaptureState::kOff;
  std::string message_;
};

// The image-space near-duplicate rule, used before the live estimate has a first solution (and
// for intrinsic sets, whose board poses are not in the master frame): the still board is a
// near-duplicate of a set taken when, in every camera concerned, its corners lie within the image
// of min_distance_mm of that set's corners in the same camera (RMS over the corners), the image of
// a length being min_distance_mm / square_mm times the view's mean square side in pixels.
// taken: each set's views (set = its id). Returns the id of the first such set, or -1.
int image_space_duplicate(const std::vector<RigObservation>& views,
                          const std::vector<std::vector<RigObservation>>& taken, int cols, int rows,
                          double square_mm, double min_distance_mm, double* rms_px = nullptr);

}  // namespace rigcal
