// Motion at capture (docs/daemon.md): the board's motion in the previews of a set's cameras just
// before a set is taken by hand, the wait for a still board and the refusal of a moving one.

#include <chrono>
#include <cmath>
#include <sstream>
#include <thread>

#include "daemon_time.h"
#include "rigcal/acquire/acquisition_daemon.h"
#include "rigcal/calib/formats/string_join.h"

namespace rigcal {

namespace {

// 0.5, 1, 0.25: as the rig file has it.
std::string plain_number(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

}  // namespace

std::vector<std::size_t> AcquisitionDaemon::set_cameras(const Request& req) const {
  std::vector<std::size_t> out;
  for (std::size_t c = 0; c < names_.size(); ++c) {
    if (req.cmd == Command::kCaptureGlobal || names_[c] == req.camera) out.push_back(c);
  }
  return out;
}

std::vector<CameraMotion> AcquisitionDaemon::motion_now(const std::vector<std::size_t>& cameras) const {
  // A detection older than three detection periods (and a second) says nothing of the board now.
  const auto max_age_ns = static_cast<std::int64_t>(std::max(1.0, 3.0 / detect_hz()) * kNsPerS);
  const std::int64_t now = host_time_ns();
  std::vector<CameraMotion> out;
  for (std::size_t c : cameras) out.push_back(motion_->motion(c, now, max_age_ns));
  return out;
}

std::optional<std::string> AcquisitionDaemon::wait_still(const Request& req,
                                                         const std::vector<std::size_t>& cameras) {
  std::vector<std::string> names;
  for (std::size_t c : cameras) names.push_back(names_[c]);
  const double still_s = rig_.auto_capture.still_s;
  waiting_still_ = true;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(req.wait_still_s);
  std::optional<std::string> why;
  while (!stopping_) {
    why = not_still(names, motion_now(cameras), still_s);
    if (!why || std::chrono::steady_clock::now() >= deadline) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  waiting_still_ = false;
  if (stopping_) return std::string("refused: the daemon is shutting down; nothing stored");
  if (!why) return std::nullopt;
  return "refused: the board was not still within " + seconds_text(req.wait_still_s) + " (" + *why +
         "; still means no corner moving more than " + plain_number(motion_->still_px()) +
         " px between detections for " + seconds_text(still_s) + "); nothing stored";
}

std::optional<std::string> AcquisitionDaemon::refuse_moving(const std::vector<std::size_t>& cameras,
                                                            const std::vector<CameraMotion>& motion) const {
  std::vector<std::string> names;
  for (std::size_t c : cameras) names.push_back(names_[c]);
  const std::vector<std::string> moving = moving_cameras(names, motion, rig_.quality.max_motion_px);
  if (moving.empty()) return std::nullopt;
  return "refused: " + join(moving, ", ") + "; quality.max_motion_px is " +
         plain_number(rig_.quality.max_motion_px) +
         ": hold the board still (nothing stored; force:true stores it anyway)";
}

}  // namespace rigcal
