// Auto-capture's side of the daemon: each preview detection fed to AutoCapture, the set it fires
// queued as a capture job, its result announced.

#include "rigcal/acquire/acquisition_daemon.h"

#include <spdlog/spdlog.h>

#include "daemon_time.h"
#include "rigcal/acquire/live_guidance.h"

namespace rigcal {

using nlohmann::json;

void AcquisitionDaemon::on_sighting(std::size_t index, std::int64_t time_ns, const Sighting& sighting) {
  std::vector<Eigen::Vector2d> corners;
  const BoardDetection& d = sighting.detection;
  if (d.found) {
    corners.reserve(d.corners.size());
    for (const cv::Point2f& p : d.corners) corners.emplace_back(p.x, p.y);
  }
  motion_->observe(index, time_ns, d.found, corners);
  std::optional<AutoCaptureFire> fire =
      auto_->observe(static_cast<int>(index), time_ns, d.found, corners,
                     [this, mode = auto_->status().mode](const std::vector<RigObservation>& views) {
                       return guidance_->check_duplicate(views, mode);
                     });
  if (!fire) return;
  CaptureJob job;
  job.automatic = true;
  job.still_s = fire->still_s;
  job.request.cmd = fire->mode.intrinsic ? Command::kCaptureIntrinsic : Command::kCaptureGlobal;
  job.request.force = true;  // auto-capture's own stillness rule took it
  if (fire->mode.intrinsic) job.request.camera = names_[static_cast<std::size_t>(fire->mode.camera)];
  std::string refusal;
  {
    std::lock_guard<std::mutex> lock(job_mutex_);
    if (stopping_) {
      refusal = "the daemon is shutting down";
    } else if (job_running_ || job_.has_value()) {
      refusal = "busy: another capture or camera command was in progress";
    } else {
      job_ = std::move(job);
      capturing_set_ = store_->next_set_id();
      job_cv_.notify_all();
    }
  }
  if (!refusal.empty()) auto_->failed(refusal);
}

void AcquisitionDaemon::announce_auto_capture(const CaptureJob& job, const json& reply) {
  const bool intrinsic = job.request.cmd == Command::kCaptureIntrinsic;
  if (!reply.value("ok", false)) {
    const std::string why = reply.value("error", std::string("capture failed"));
    spdlog::warn("auto-capture: {}", why);
    auto_->failed(why);
    return;
  }
  const int id = reply["set"].value("id", 0);
  const std::string message = "auto-captured " + std::string(intrinsic ? "intrinsic" : "global") + " set " +
                              std::to_string(id) + (intrinsic ? " of " + job.request.camera : std::string()) +
                              " (board still for " + seconds_text(job.still_s) + ")";
  spdlog::info("{}", message);
  auto_->captured(message);
  broadcast_event(protocol::AutoCaptureEvent{
      id, intrinsic ? "intrinsic" : "global",
      intrinsic ? std::optional<std::string>(job.request.camera) : std::nullopt, message});
}

}  // namespace rigcal
