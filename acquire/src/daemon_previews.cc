// Previews, preview detection and lost cameras: the pump, the detector and the reconnect worker.

#include <spdlog/spdlog.h>

#include <array>
#include <chrono>
#include <cmath>
#include <map>
#include <thread>

#include "daemon_time.h"
#include "rigcal/acquire/acquisition_daemon.h"
#include "rigcal/acquire/base64.h"

namespace rigcal {

using nlohmann::json;

namespace {

// A lost camera's last_error (docs/protocol.md, status): when, why, and that it is being retried.
std::string lost_text(std::int64_t lost_at_ns, const std::string& reason, double reconnect_period_s) {
  return "lost at " + iso_time(lost_at_ns) + ": " + (reason.empty() ? "no answer" : reason) +
         "; reconnecting every " + seconds_text(reconnect_period_s);
}

// A full-resolution position on the preview, which has scale full pixels per preview pixel.
std::array<double, 2> preview_point(const cv::Point2f& p, double scale) {
  // Pixel centres on both grids: x_full + 0.5 = (x_small + 0.5) * scale.
  const double x = (p.x + 0.5) / scale - 0.5;
  const double y = (p.y + 0.5) / scale - 0.5;
  return {std::round(x * 100) / 100, std::round(y * 100) / 100};
}

}  // namespace

void AcquisitionDaemon::note_connection(std::size_t index, bool connected, const std::string& reason) {
  std::string name;
  std::string text;
  {
    std::lock_guard<std::mutex> lock(state_mutex_);
    CameraState& s = cameras_[index];
    if (s.connected == connected) {
      // A later reason for the same loss (the backend's after the capture's) replaces the reason,
      // not the time and the retrying.
      if (!connected && !reason.empty())
        s.last_error = lost_text(s.lost_at_ns, reason, options_.reconnect_period_s);
      return;
    }
    s.connected = connected;
    name = s.name;
    const std::int64_t now = host_time_ns();
    if (connected) {
      text = "reconnected after " + seconds_text(static_cast<double>(now - s.lost_at_ns) / kNsPerS);
      s.last_error.clear();
    } else {
      s.lost_at_ns = now;
      s.last_reconnect_try_ns = now;
      s.last_error = lost_text(now, reason, options_.reconnect_period_s);
      text = s.last_error;
      s.sighting.reset();
    }
  }
  if (connected) {
    spdlog::info("camera {} {}", name, text);
  } else {
    spdlog::warn("camera {} {}", name, text);
  }
  broadcast_event(protocol::CameraEvent{name, connected, text});
}

void AcquisitionDaemon::broadcast_event(const json& event) {
  const std::string line = to_line(event);
  std::vector<ClientId> targets;
  {
    std::lock_guard<std::mutex> lock(subs_mutex_);
    for (const auto& [id, s] : subs_) {
      if (s.events) targets.push_back(id);
    }
  }
  for (ClientId id : targets) server_->send(id, line);
}

void AcquisitionDaemon::publish_preview(std::size_t index, const Frame& frame,
                                        const std::optional<Sighting>& sighting) {
  const std::string& name = rig_.cameras[index].name;
  const std::int64_t now = host_time_ns();
  std::vector<std::pair<ClientId, int>> targets;
  {
    std::lock_guard<std::mutex> lock(subs_mutex_);
    for (auto& [id, s] : subs_) {
      if (!s.preview || (!s.cameras.empty() && !s.cameras.count(name))) continue;
      std::int64_t& last = s.last_sent_ns[name];
      if (last != 0 && now - last < static_cast<std::int64_t>(kNsPerS / s.max_fps)) continue;
      last = now;
      targets.emplace_back(id, s.max_width);
    }
  }
  if (targets.empty()) return;
  std::uint64_t seq = 0;
  {
    std::lock_guard<std::mutex> lock(state_mutex_);
    seq = cameras_[index].seq;
  }
  const int expected = rig_.board.cols * rig_.board.rows;
  std::map<int, std::string> lines;  // by width
  for (const auto& [client, width] : targets) {
    auto it = lines.find(width);
    if (it == lines.end()) {
      double scale = 1;
      cv::Mat small = shrink_to_gray8(frame, width, &scale);
      if (!small.isContinuous()) small = small.clone();
      protocol::PreviewEvent event;
      event.camera = name;
      event.seq = seq;
      event.width = small.cols;
      event.height = small.rows;
      event.scale = scale;
      event.timestamp_ns = frame.system_timestamp_ns;
      event.data = base64_encode(small.data, small.total());
      if (sighting) {
        const BoardDetection& d = sighting->detection;
        protocol::PreviewDetection& detection = event.detection.emplace();
        detection.found = d.found;
        detection.reason = d.reason;
        detection.seq = sighting->seq;
        if (d.found) {
          detection.corners.reserve(d.corners.size());
          for (const cv::Point2f& p : d.corners) detection.corners.push_back(preview_point(p, scale));
        }
        if (d.found && static_cast<int>(d.corners.size()) == expected) {
          detection.origin = detection.corners[0];
          detection.x_end = detection.corners[static_cast<std::size_t>(rig_.board.cols - 1)];
        }
        detection.expected = expected;
      }
      it = lines.emplace(width, to_line(event)).first;
    }
    server_->send(client, it->second, /*droppable=*/true);
  }
}

void AcquisitionDaemon::pump_camera(std::size_t index, std::int64_t now) {
  Camera& cam = capture_->camera(index);
  const std::string& name = rig_.cameras[index].name;
  bool known_connected = false;
  {
    std::lock_guard<std::mutex> lock(state_mutex_);
    known_connected = cameras_[index].connected;
  }
  // A lost camera is the reconnect worker's: it is not touched here, so that previews of the
  // others go on while it is retried.
  if (!known_connected) return;
  if (!cam.connected()) {
    note_connection(index, false, cam.last_error());
    return;
  }

  bool want_preview = false;
  {
    std::lock_guard<std::mutex> lock(subs_mutex_);
    for (const auto& [id, s] : subs_) {
      if (!s.preview || (!s.cameras.empty() && !s.cameras.count(name))) continue;
      auto it = s.last_sent_ns.find(name);
      if (it == s.last_sent_ns.end() || now - it->second >= static_cast<std::int64_t>(kNsPerS / s.max_fps)) {
        want_preview = true;
      }
    }
  }
  std::int64_t last_detect = 0;
  {
    std::lock_guard<std::mutex> lock(state_mutex_);
    last_detect = cameras_[index].last_detect_ns;
  }
  bool want_detect = now - last_detect >= static_cast<std::int64_t>(kNsPerS / detect_hz());
  if (want_detect) {
    std::lock_guard<std::mutex> lock(detect_mutex_);
    want_detect = !detect_slots_[index].busy && !detect_slots_[index].frame;
  }
  if (!want_preview && !want_detect) return;

  CapturedSet set;
  {
    std::lock_guard<std::mutex> rig_lock(rig_mutex_);
    set = capture_->capture(name, TriggerPurpose::kPreview);
  }
  if (!set.complete || set.frames.empty()) {
    for (const CameraProblem& p : set.problems) {
      if (p.cause == RejectCause::kDisconnected) {
        note_connection(index, false, p.message);
      } else if (p.cause == RejectCause::kMissing) {
        std::lock_guard<std::mutex> lock(state_mutex_);
        cameras_[index].missing++;
      }
    }
    if (!cam.connected()) note_connection(index, false, cam.last_error());
    return;
  }
  const Frame& frame = set.frames.front();
  std::optional<Sighting> sighting;
  std::uint64_t seq = 0;
  {
    std::lock_guard<std::mutex> lock(state_mutex_);
    CameraState& s = cameras_[index];
    s.seq++;
    seq = s.seq;
    s.arrivals.push_back(set.received_time_ns);
    while (!s.arrivals.empty() && set.received_time_ns - s.arrivals.front() > kFpsWindowNs)
      s.arrivals.pop_front();
    s.last_frame_ns = set.received_time_ns;
    if (want_detect) s.last_detect_ns = now;
  }
  if (want_detect) {
    std::lock_guard<std::mutex> lock(detect_mutex_);
    detect_slots_[index].frame = frame;
    detect_slots_[index].seq = seq;
    detect_cv_.notify_all();
  }
  {
    std::lock_guard<std::mutex> lock(state_mutex_);
    sighting = cameras_[index].sighting;
  }
  publish_preview(index, frame, sighting);
}

double AcquisitionDaemon::detect_hz() const {
  // Auto-capture and a capture waiting for a still board judge the motion: at auto-capture's rate.
  return auto_->status().mode.enabled || waiting_still_
             ? std::max(options_.detect_hz, options_.auto_capture_detect_hz)
             : options_.detect_hz;
}

void AcquisitionDaemon::reconnect_camera(std::size_t index) {
  // No rig-wide lock: nothing else uses a camera known to be disconnected (captures of it are
  // refused, the pump skips it), and the attempt may take seconds (discovery, a close that waits
  // for the heartbeat thread).
  const bool back = capture_->reconnect(index);
  if (back) {
    double exposure = 0, gain = 0;
    {
      std::lock_guard<std::mutex> lock(state_mutex_);
      exposure = cameras_[index].exposure_us;
      gain = cameras_[index].gain_db;
    }
    try {
      apply_feature(index, Feature::kExposureUs, exposure, nullptr);
      apply_feature(index, Feature::kGainDb, gain, nullptr);
    } catch (const std::exception& e) {
      spdlog::warn("camera {}: reapplying exposure/gain after reconnect: {}", rig_.cameras[index].name,
                   e.what());
    }
  }
  const std::string error = capture_->status()[index].last_error;
  {
    std::lock_guard<std::mutex> lock(state_mutex_);
    cameras_[index].last_reconnect_try_ns = host_time_ns();
    if (!back && !error.empty()) {
      cameras_[index].last_error = lost_text(cameras_[index].lost_at_ns, error, options_.reconnect_period_s);
    }
  }
  if (back) note_connection(index, true, "");
}

void AcquisitionDaemon::reconnect_worker() {
  const auto period = static_cast<std::int64_t>(options_.reconnect_period_s * kNsPerS);
  while (!stopping_) {
    progress_.reconnect.beat();
    for (std::size_t i = 0; i < cameras_.size() && !stopping_; ++i) {
      bool due = false;
      {
        std::lock_guard<std::mutex> lock(state_mutex_);
        due = !cameras_[i].connected && host_time_ns() - cameras_[i].last_reconnect_try_ns >= period;
      }
      if (!due) continue;
      try {
        reconnect_camera(i);
      } catch (const std::exception& e) {
        spdlog::warn("reconnecting {}: {}", rig_.cameras[i].name, e.what());
      }
    }
    std::unique_lock<std::mutex> lock(pump_mutex_);
    pump_cv_.wait_for(lock, std::chrono::milliseconds(50), [&] { return stopping_.load(); });
  }
}

void AcquisitionDaemon::detect_worker() {
  std::size_t next = 0;
  for (;;) {
    std::size_t index = 0;
    Frame frame;
    std::uint64_t seq = 0;
    {
      std::unique_lock<std::mutex> lock(detect_mutex_);
      auto pending = [&] {
        for (const DetectSlot& slot : detect_slots_) {
          if (slot.frame) return true;
        }
        return false;
      };
      detect_cv_.wait(lock, [&] { return stopping_ || pending(); });
      if (stopping_) return;
      // Round robin, so that one camera's slow detections cannot starve the others.
      while (!detect_slots_[next % detect_slots_.size()].frame) ++next;
      index = next++ % detect_slots_.size();
      DetectSlot& slot = detect_slots_[index];
      frame = std::move(*slot.frame);
      slot.frame.reset();
      seq = slot.seq;
      slot.busy = true;
    }
    // Auto-capture of global sets needs the ids in the board frame (its pose check), as the set's
    // board check will number them.
    const AutoCaptureMode mode = auto_->status().mode;
    Sighting fresh = detect(frame, mode.enabled && !mode.intrinsic);
    fresh.seq = seq;
    on_sighting(index, frame.system_timestamp_ns, fresh);
    {
      std::lock_guard<std::mutex> lock(state_mutex_);
      if (cameras_[index].connected) cameras_[index].sighting = std::move(fresh);
    }
    std::lock_guard<std::mutex> lock(detect_mutex_);
    detect_slots_[index].busy = false;
  }
}

void AcquisitionDaemon::pump() {
  while (!stopping_) {
    progress_.pump.beat();
    for (std::size_t i = 0; i < cameras_.size() && !stopping_; ++i) {
      while (captures_waiting_ > 0 && !stopping_) std::this_thread::sleep_for(std::chrono::milliseconds(2));
      try {
        pump_camera(i, host_time_ns());
      } catch (const std::exception& e) {
        spdlog::warn("preview of {}: {}", rig_.cameras[i].name, e.what());
      }
    }
    std::unique_lock<std::mutex> lock(pump_mutex_);
    pump_cv_.wait_for(lock, std::chrono::milliseconds(10), [&] { return stopping_.load(); });
  }
}

}  // namespace rigcal
