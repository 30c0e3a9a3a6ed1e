// The control loop's side of the daemon: each request line parsed, quick commands answered from
// published state, camera work handed to the capture worker.

#include "rigcal/acquire/acquisition_daemon.h"

#include <spdlog/spdlog.h>

#include "daemon_time.h"
#include "rigcal/acquire/live_guidance.h"

namespace rigcal {

using nlohmann::json;

void AcquisitionDaemon::on_line(ClientId client, std::string_view line) {
  if (options_.before_request) options_.before_request();
  ParsedRequest parsed = parse_request(line, names_);
  if (!parsed.request) {
    server_->send(client, to_line(parsed.error_reply));
    return;
  }
  const Request& req = *parsed.request;
  const bool slow = req.cmd == Command::kCaptureGlobal || req.cmd == Command::kCaptureIntrinsic ||
                    req.cmd == Command::kSetFeature || req.cmd == Command::kReload ||
                    req.cmd == Command::kDoctor;
  if (!slow) {
    json reply;
    try {
      reply = handle(client, req);
    } catch (const std::exception& e) {
      reply = error_reply(req.id, std::string("internal error: ") + e.what());
    }
    server_->send(client, to_line(reply));
    return;
  }
  // Camera work goes to the worker so that this loop never waits for a camera.
  std::string refusal;
  {
    std::lock_guard<std::mutex> lock(job_mutex_);
    const bool is_capture = req.cmd == Command::kCaptureGlobal || req.cmd == Command::kCaptureIntrinsic;
    if (stopping_) {
      refusal = "refused: the daemon is shutting down";
    } else if (is_capture && (job_running_ || job_.has_value())) {
      refusal = "busy: set " + std::to_string(capturing_set_) + " is being captured; retry when it completes";
    } else if (job_.has_value()) {
      refusal = "busy: a camera command is in progress; retry in a moment";
    } else {
      job_ = CaptureJob{client, req};
      if (is_capture) capturing_set_ = store_->next_set_id();
      job_cv_.notify_all();
    }
  }
  if (!refusal.empty()) server_->send(client, to_line(error_reply(req.id, refusal)));
}

void AcquisitionDaemon::on_disconnect(ClientId client) {
  std::lock_guard<std::mutex> lock(subs_mutex_);
  subs_.erase(client);
}

json AcquisitionDaemon::handle(ClientId client, const Request& req) {
  switch (req.cmd) {
    case Command::kStatus:
      return ok_reply(req.id, status_reply());
    case Command::kCameras:
      return ok_reply(req.id, cameras_reply());
    case Command::kListSets:
      return ok_reply(req.id, list_sets_reply(req.offset, req.limit));
    case Command::kDeleteSet:
      return delete_set(req);
    case Command::kPreview: {
      std::lock_guard<std::mutex> lock(subs_mutex_);
      if (req.stop) {
        subs_.erase(client);
        server_->set_listening(client, false);
        return ok_reply(req.id, {{"stopped", true}});
      }
      server_->set_listening(client, true);
      Subscription& s = subs_[client];
      s.preview = true;
      s.events = true;
      s.cameras = std::set<std::string>(req.cameras.begin(), req.cameras.end());
      s.max_fps = req.max_fps;
      s.max_width = req.max_width;
      s.last_sent_ns.clear();
      pump_cv_.notify_all();
      return ok_reply(req.id, protocol::PreviewSubscription{req.cameras.empty() ? names_ : req.cameras,
                                                            req.max_fps, req.max_width});
    }
    case Command::kWatch: {
      std::lock_guard<std::mutex> lock(subs_mutex_);
      if (req.stop) {
        if (auto it = subs_.find(client); it != subs_.end()) {
          it->second.events = false;
          server_->set_listening(client, it->second.preview);
        }
        return ok_reply(req.id, {{"stopped", true}});
      }
      subs_[client].events = true;
      server_->set_listening(client, true);
      return ok_reply(req.id);
    }
    case Command::kAutoCapture: {
      AutoCaptureMode mode;
      mode.enabled = req.enabled;
      mode.intrinsic = req.intrinsic;
      mode.camera = req.intrinsic ? rig_.camera_index(req.camera) : -1;
      auto_->set_mode(mode);
      spdlog::info("auto-capture {}{}", req.enabled ? "on for " : "off",
                   req.enabled
                       ? (req.intrinsic ? "intrinsic sets of " + req.camera : std::string("global sets"))
                       : std::string());
      pump_cv_.notify_all();
      return ok_reply(req.id, {{"auto_capture", auto_capture_state()}});
    }
    default:
      return error_reply(req.id,
                         std::string("internal error: ") + to_string(req.cmd) + " is not a quick command");
  }
}

protocol::AutoCaptureState AcquisitionDaemon::auto_capture_state() const {
  const AutoCaptureStatus a = auto_->status();
  const bool has_camera =
      a.mode.intrinsic && a.mode.camera >= 0 && a.mode.camera < static_cast<int>(names_.size());
  protocol::AutoCaptureState m;
  m.enabled = a.mode.enabled;
  m.kind = a.mode.intrinsic ? "intrinsic" : "global";
  if (has_camera) m.camera = names_[static_cast<std::size_t>(a.mode.camera)];
  m.still_s = a.config.still_s;
  m.still_px = a.config.still_px;
  m.min_distance_mm = a.config.min_distance_mm;
  m.min_distance_deg = a.config.min_distance_deg;
  m.state = to_string(a.state);
  m.message = a.message;
  return m;
}

std::uint64_t AcquisitionDaemon::guidance_updates() const { return guidance_->updates(); }

protocol::Status AcquisitionDaemon::status_reply() {
  const std::vector<CameraStatus> statuses = capture_->status();
  const std::int64_t now = host_time_ns();
  protocol::Status m;
  m.rig_complete = true;
  std::lock_guard<std::mutex> lock(state_mutex_);
  for (std::size_t i = 0; i < cameras_.size(); ++i) {
    const CameraState& s = cameras_[i];
    const CameraCounters counters = i < statuses.size() ? statuses[i].counters : CameraCounters{};
    std::size_t recent = 0;
    for (std::int64_t t : s.arrivals) recent += now - t <= kFpsWindowNs;
    m.rig_complete = m.rig_complete && s.connected;
    protocol::CameraStatus& c = m.cameras.emplace_back();
    c.name = s.name;
    c.side = to_string(rig_.cameras[i].side);
    c.connected = s.connected;
    c.fps = std::round(10.0 * static_cast<double>(recent) * kNsPerS / kFpsWindowNs) / 10;
    c.exposure_us = s.exposure_us;
    c.gain_db = s.gain_db;
    c.counters = {
        counters.completed, counters.failed,          counters.underruns,
        s.missing,          counters.missing_packets, counters.received_packets,
        counters.overflows, counters.disconnects,     i < statuses.size() ? statuses[i].resyncs : 0};
    c.last_error = s.connected ? "" : s.last_error;
  }
  {
    std::lock_guard<std::mutex> job_lock(job_mutex_);
    m.capturing = job_running_ && capturing_set_ > 0;
  }
  m.protocol = kProtocolVersion;
  m.rig = rig_.name;
  m.trigger_mode = to_string(rig_.trigger.mode);
  m.session = store_->dir();
  m.next_set_id = store_->next_set_id();
  m.sets = sets_.size();
  m.board = {rig_.board.cols, rig_.board.rows, rig_.board.square_mm};
  m.guidance = guidance_->guidance();
  m.auto_capture = auto_capture_state();
  return m;
}

protocol::Cameras AcquisitionDaemon::cameras_reply() {
  const std::vector<CameraStatus> statuses = capture_->status();
  protocol::Cameras m;
  std::lock_guard<std::mutex> lock(state_mutex_);
  for (std::size_t i = 0; i < rig_.cameras.size(); ++i) {
    const CameraConfig& c = rig_.cameras[i];
    m.cameras.push_back({c.name, to_string(c.side), to_string(c.backend), c.device,
                         i < statuses.size() ? statuses[i].serial : "", c.width, c.height, c.pixel_format,
                         cameras_[i].connected, c.name == rig_.master});
  }
  return m;
}

protocol::ListSetsPage AcquisitionDaemon::list_sets_reply(int offset, int limit) {
  std::lock_guard<std::mutex> lock(state_mutex_);
  return protocol::ListSetsPage{
      store_->next_set_id(), sets_.size(), offset,
      sets_.page(static_cast<std::size_t>(offset), static_cast<std::size_t>(limit))};
}

json AcquisitionDaemon::delete_set(const Request& req) {
  protocol::SetInfo set;
  {
    std::lock_guard<std::mutex> lock(state_mutex_);
    if (!sets_.contains(req.set_id)) {
      std::string range = sets_.empty() ? "the session has no sets"
                                        : "ids are " + std::to_string(sets_.first_id()) + ".." +
                                              std::to_string(sets_.last_id());
      return error_reply(req.id, "no set " + std::to_string(req.set_id) + " in this session (" + range +
                                     "; deleted sets are in trash/)");
    }
    set = *sets_.entry(req.set_id);
  }
  try {
    store_->delete_set(req.set_id);
  } catch (const std::exception& e) {
    return error_reply(req.id, "cannot delete set " + std::to_string(req.set_id) + ": " + e.what());
  }
  std::size_t count = 0;
  {
    std::lock_guard<std::mutex> lock(state_mutex_);
    sets_.erase(req.set_id);
    count = sets_.size();
  }
  guidance_->remove(req.set_id);
  spdlog::info("set {} moved to trash/", req.set_id);
  broadcast_event(
      protocol::SetsEvent{"deleted", req.set_id, set.kind, set.camera, store_->next_set_id(), count});
  return ok_reply(req.id, protocol::DeleteSetResult{req.set_id, "trash/" + set_dir_name(req.set_id)});
}

}  // namespace rigcal
