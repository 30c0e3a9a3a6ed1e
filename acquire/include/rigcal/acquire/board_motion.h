#pragma once
// Motion at capture (docs/daemon.md, "Motion at capture"): how far each camera's board corners
// moved over its latest preview detections, so that a set taken by hand of a moving board is
// refused (or, forced, stored with its motion recorded) and a capture can wait for a still board.
//
// A camera's motion_px is the largest displacement of any corner between its last two preview
// detections that both found the whole board, full-resolution pixels, over the time between
// their frames. Only detections of frames taken after the camera's last set count (reset()):
// the board is moved between sets, and a replay of one recorded frame per set changes image
// exactly at a capture. "Still" is auto-capture's rule (auto_capture.h): no corner moved more
// than still_px between consecutive detections for still_s.
//
// The daemon's preview detector feeds it (any thread; the state is guarded).

#include <cstdint>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace rigcal {

struct CameraMotion {
  bool known = false;    // two whole-board detections since the last set, the latest recent
  double motion_px = 0;  // largest corner displacement between them
  double over_s = 0;     // time between their frames
  double still_s = 0;    // time over which no corner moved more than still_px (0: moving)
};

class BoardMotion {
 public:
  // corners: cols * rows; still_px: the stillness threshold of still_s.
  BoardMotion(std::size_t cameras, int corners, double still_px);

  // One preview detection of `camera` on a frame taken at time_ns (host clock): corners[id] when
  // the whole board was found, empty otherwise. Frames from before the camera's last reset() are
  // ignored (a detection still running when a set was taken).
  void observe(std::size_t camera, std::int64_t time_ns, bool found,
               const std::vector<Eigen::Vector2d>& corners);

  // A set of `camera` was triggered at time_ns: its motion starts again from the frames after it.
  void reset(std::size_t camera, std::int64_t time_ns);

  // What the detections say at now_ns; not known when the latest is older than max_age_ns.
  CameraMotion motion(std::size_t camera, std::int64_t now_ns, std::int64_t max_age_ns) const;
  double still_px() const { return still_px_; }

 private:
  struct Track {
    std::int64_t reset_ns = 0;
    bool whole = false;
    std::vector<Eigen::Vector2d> corners;
    std::int64_t time_ns = 0;
    std::optional<double> motion_px;  // from the previous whole detection to this one
    double over_s = 0;
    std::int64_t still_since_ns = 0;
  };
  mutable std::mutex mutex_;
  int corners_ = 0;
  double still_px_ = 0;
  std::vector<Track> tracks_;
};

// A set taken by hand: the cameras whose known motion exceeds max_motion_px, as the refusal names
// them ("cam2's corners moved 3.4 px over the last 0.2 s"); none when max_motion_px is 0.
// names and motion: parallel, the cameras concerned.
std::vector<std::string> moving_cameras(const std::vector<std::string>& names,
                                        const std::vector<CameraMotion>& motion, double max_motion_px);

// Why the board is not still for still_s in every camera concerned ("cam1 does not see the whole
// board", "cam2: a corner moved 3.4 px over the last 0.2 s", "board still for 0.3 s of 1.0 s");
// nullopt when it is.
std::optional<std::string> not_still(const std::vector<std::string>& names,
                                     const std::vector<CameraMotion>& motion, double still_s);

// The largest displacement of a corner between two detections of the whole board, the smaller of
// the two numberings the detector can give a board seen from either side (corner k, or the half
// turn's count - 1 - k): a renumbering is not motion.
double largest_corner_motion_px(const std::vector<Eigen::Vector2d>& a, const std::vector<Eigen::Vector2d>& b);

}  // namespace rigcal
