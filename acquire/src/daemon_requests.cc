// The control loop's side of the daemon: each request line parsed, quick commands answered from
// published state, camera work handed to the capture worker.

#include "rigcal/acquire/acquisition_daemon.h"

#include <spdlog/spdlog.h>

#include "rigcal/acquire/live_guidance.h"
#include "daemon_time.h"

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
                    req.cmd == Command::kSetFeature || req.cmd == Command::kReload || req.cmd == Command::kDoctor;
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
      return ok_reply(req.id, {{"cameras", req.cameras.empty() ? names_ : req.cameras},
                               {"max_fps", req.max_fps},
                               {"max_width", req.max_width}});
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
      spdlog::info("auto-capture {}{}", req.enabled ? "on for " : "off", req.enabled ? (req.intrinsic ? "intrinsic sets of " + req.camera : std::string("global sets")) : std::string());
      pump_cv_.notify_all();
      return ok_reply(req.id, {{"auto_capture", auto_capture_json()}});
    }
    default:
      return error_reply(req.id, std::string("internal error: ") + to_string(req.cmd) + " is not a quick command");
  }
}

json AcquisitionDaemon::auto_capture_json() const {
  const AutoCaptureStatus a = auto_->status();
  const bool has_camera = a.mode.intrinsic && a.mode.camera >= 0 && a.mode.camera < static_cast<int>(names_.size());
  return {{"enabled", a.mode.enabled},
          {"kind", a.mode.intrinsic ? "intrinsic" : "global"},
          {"camera", has_camera ? json(names_[static_cast<std::size_t>(a.mode.camera)]) : json(nullptr)},
          {"still_s", a.config.still_s},
          {"still_px", a.config.still_px},
          {"min_distance_mm", a.config.min_distance_mm},
          {"min_distance_deg", a.config.min_distance_deg},
          {"state", to_string(a.state)},
          {"message", a.message}};
}

std::uint64_t AcquisitionDaemon::guidance_updates() const { return guidance_->updates(); }

json AcquisitionDaemon::status_reply() {
  const std::vector<CameraStatus> statuses = capture_->status();
  const std::int64_t now = host_time_ns();
  json cams = json::array();
  bool complete = true;
  std::lock_guard<std::mutex> lock(state_mutex_);
  for (std::size_t i = 0; i < cameras_.size(); ++i) {
    const CameraState& s = cameras_[i];
    const CameraCounters counters = i < statuses.size() ? statuses[i].counters : CameraCounters{};
    std::size_t recent = 0;
    for (std::int64_t t : s.arrivals) recent += now - t <= kFpsWindowNs;
    complete = complete && s.connected;
    cams.push_back({{"name", s.name},
                    {"side", to_string(rig_.cameras[i].side)},
                    {"connected", s.connected},
                    {"fps", std::round(10.0 * static_cast<double>(recent) * kNsPerS / kFpsWindowNs) / 10},
                    {"exposure_us", s.exposure_us},
                    {"gain_db", s.gain_db},
                    {"counters",
                     {{"completed", counters.completed},
                      {"failed", counters.failed},
                      {"underruns", counters.underruns},
                      {"missing", s.missing},
                      {"missing_packets", counters.missing_packets},
                      {"overflows", counters.overflows},
                      {"disconnects", counters.disconnects},
                      {"resyncs", i < statuses.size() ? statuses[i].resyncs : 0}}},
                    {"last_error", s.connected ? "" : s.last_error}});
  }
  bool busy = false;
  {
    std::lock_guard<std::mutex> job_lock(job_mutex_);
    busy = job_running_ && capturing_set_ > 0;
  }
  return json{{"protocol", kProtocolVersion},
              {"rig", rig_.name},
              {"trigger_mode", to_string(rig_.trigger.mode)},
              {"session", store_->dir()},
              {"next_set_id", store_->next_set_id()},
              {"sets", sets_.size()},
              {"capturing", busy},
              {"rig_complete", complete},
              {"board", {{"cols", rig_.board.cols}, {"rows", rig_.board.rows}, {"square_mm", rig_.board.square_mm}}},
              {"cameras", cams},
              {"guidance", guidance_->guidance()},
              {"auto_capture", auto_capture_json()}};
}

json AcquisitionDaemon::cameras_reply() {
  const std::vector<CameraStatus> statuses = capture_->status();
  json cams = json::array();
  std::lock_guard<std::mutex> lock(state_mutex_);
  for (std::size_t i = 0; i < rig_.cameras.size(); ++i) {
    const CameraConfig& c = rig_.cameras[i];
    cams.push_back({{"name", c.name},
                    {"side", to_string(c.side)},
                    {"backend", to_string(c.backend)},
                    {"device", c.device},
                    {"serial", i < statuses.size() ? statuses[i].serial : ""},
                    {"width", c.width},
                    {"height", c.height},
                    {"pixel_format", c.pixel_format},
                    {"connected", cameras_[i].connected},
                    {"master", c.name == rig_.master}});
  }
  return json{{"cameras", cams}};
}

json AcquisitionDaemon::list_sets_reply(int offset, int limit) {
  std::lock_guard<std::mutex> lock(state_mutex_);
  return json{{"next_set_id", store_->next_set_id()},
              {"total", sets_.size()},
              {"offset", offset},
              {"sets", sets_.page(static_cast<std::size_t>(offset), static_cast<std::size_t>(limit))}};
}

json AcquisitionDaemon::delete_set(const Request& req) {
  json set;
  {
    std::lock_guard<std::mutex> lock(state_mutex_);
    if (!sets_.contains(req.set_id)) {
      std::string range = sets_.empty() ? "the session has no sets"
                                        : "ids are " + std::to_string(sets_.first_id()) + ".." +
                                              std::to_string(sets_.last_id());
      return error_reply(req.id, "no set " + std::to_string(req.set_id) + " in this session (" + range +
                                     "; deleted sets are in trash/)");
    }
    set = sets_.entry(req.set_id);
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
  broadcast_event({{"event", "sets"},
                   {"action", "deleted"},
                   {"set", req.set_id},
                   {"kind", set["kind"]},
                   {"camera", set["camera"]},
                   {"next_set_id", store_->next_set_id()},
                   {"sets", count}});
  return ok_reply(req.id, {{"set", req.set_id}, {"moved_to", "trash/" + set_dir_name(req.set_id)}});
}

}  // namespace rigcal
