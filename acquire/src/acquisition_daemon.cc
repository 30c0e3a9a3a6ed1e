#include "rigcal/acquire/acquisition_daemon.h"

#include <arv.h>
#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <fstream>
#include <sstream>
#include <system_error>

#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/parallel_for.h>
#include <opencv2/imgproc.hpp>
#include <spdlog/spdlog.h>

#include "rigcal/acquire/aravis_camera.h"
#include "rigcal/acquire/live_guidance.h"
#include "rigcal/acquire/pixel_format.h"
#include "rigcal/calib/formats/atomic_file.h"
#include "rigcal/calib/formats/format_error.h"
#include "rigcal/calib/detect/rig_detector_options.h"

namespace rigcal {

using nlohmann::json;

namespace {

constexpr std::int64_t kNsPerS = 1'000'000'000;
constexpr std::int64_t kFpsWindowNs = 2 * kNsPerS;
constexpr std::size_t kMaxQueuedJobs = 16;

std::string seconds_text(double s) {
  std::ostringstream os;
  os.precision(1);
  os << std::fixed << s << " s";
  return os.str();
}

std::string iso_time(std::int64_t ns) {
  const std::time_t t = static_cast<std::time_t>(ns / kNsPerS);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof(buf), "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

// A full-resolution position on the preview, which has scale full pixels per preview pixel.
json point_json(const cv::Point2f& p, double scale) {
  // Pixel centres on both grids: x_full + 0.5 = (x_small + 0.5) * scale.
  const double x = (p.x + 0.5) / scale - 0.5;
  const double y = (p.y + 0.5) / scale - 0.5;
  return json::array({std::round(x * 100) / 100, std::round(y * 100) / 100});
}

const char* feature_name(const Camera& camera, Feature feature) {
  if (const auto* a = dynamic_cast<const AravisCamera*>(&camera)) {
    return feature == Feature::kExposureUs ? a->exposure_feature().c_str() : a->gain_feature().c_str();
  }
  return feature == Feature::kExposureUs ? "ExposureTime" : "Gain";
}

std::string number_text(double v) {
  std::ostringstream os;
  os.precision(10);
  os << v;
  return os.str();
}

void append_line_synced(const std::string& path, const std::string& line) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_APPEND | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) throw std::system_error(errno, std::generic_category(), "cannot open");
  std::size_t done = 0;
  while (done < line.size()) {
    const ssize_t n = ::write(fd, line.data() + done, line.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      const int err = errno;
      ::close(fd);
      throw std::system_error(err, std::generic_category(), "cannot append");
    }
    done += static_cast<std::size_t>(n);
  }
  const bool synced = ::fsync(fd) == 0;
  const int err = errno;
  ::close(fd);
  if (!synced) throw std::system_error(err, std::generic_category(), "cannot fsync");
}

ControlServerOptions server_options(const DaemonOptions& options) {
  ControlServerOptions o;
  o.idle_timeout = std::chrono::milliseconds(static_cast<std::int64_t>(options.idle_timeout_s * 1000));
  return o;
}

}  // namespace

std::string describe_aravis_devices() {
  arv_update_device_list();
  const unsigned n = arv_get_n_devices();
  if (n == 0) {
    return "Aravis sees no device (check cables, power, the camera's IP configuration and, for USB, "
           "the udev rules and group membership)";
  }
  std::string out = "Aravis sees: ";
  for (unsigned i = 0; i < n; ++i) {
    auto text = [](const char* s) { return std::string(s ? s : "?"); };
    if (i > 0) out += ", ";
    out += text(arv_get_device_id(i)) + " (serial " + text(arv_get_device_serial_nbr(i)) + ", model " +
           text(arv_get_device_model(i)) + ", " + text(arv_get_device_address(i)) + ")";
  }
  return out;
}

cv::Mat shrink_to_gray8(const Frame& frame, int max_width, double* scale) {
  const cv::Mat gray = to_gray8(frame.image, pixel_format_info(frame.pixel_format).bayer_pattern);
  if (gray.cols <= max_width) {
    if (scale) *scale = 1;
    return gray;
  }
  const int height = std::max(1, static_cast<int>(std::lround(gray.rows * static_cast<double>(max_width) / gray.cols)));
  cv::Mat small;
  cv::resize(gray, small, cv::Size(max_width, height), 0, 0, cv::INTER_AREA);
  if (scale) *scale = static_cast<double>(gray.cols) / max_width;
  return small;
}

json sighting_quality(const Sighting& s, int expected) {
  return json{{"found", s.detection.found},
              {"reason", s.detection.reason},
              {"corners", s.detection.corners.size()},
              {"expected", expected},
              {"sharpness_px", s.detection.sharpness},
              {"tilt_deg", s.detection.tilt_deg}};
}

AcquisitionDaemon::AcquisitionDaemon(DaemonOptions options, std::vector<std::unique_ptr<Camera>> cameras)
    : options_(std::move(options)) {
  try {
    rig_ = load_rig_config(options_.config_path);
  } catch (const std::exception& e) {
    throw DaemonError(std::string("cannot load the rig file: ") + e.what(), 2);
  }
  for (const auto& c : rig_.cameras) names_.push_back(c.name);

  board_checks_.initialize(std::max(1, static_cast<int>(rig_.cameras.size())));
  capture_ = cameras.empty() ? std::make_unique<RigCapture>(rig_) : std::make_unique<RigCapture>(rig_, std::move(cameras));
  try {
    capture_->open();
  } catch (const CameraError& e) {
    const int index = rig_.camera_index(e.camera());
    std::string msg = std::string("cannot open the rig: ") + e.what();
    if (index >= 0) msg += " (device \"" + rig_.cameras[static_cast<std::size_t>(index)].device + "\")";
    if (index >= 0 && rig_.cameras[static_cast<std::size_t>(index)].backend == Backend::kAravis) {
      msg += "; " + describe_aravis_devices();
    }
    capture_->close();
    throw DaemonError(msg);
  }

  cameras_.resize(rig_.cameras.size());
  for (std::size_t i = 0; i < rig_.cameras.size(); ++i) {
    CameraState& s = cameras_[i];
    s.name = rig_.cameras[i].name;
    s.connected = true;
    s.exposure_us = rig_.cameras[i].exposure_us;
    s.gain_db = rig_.cameras[i].gain_db;
  }

  try {
    server_ = std::make_unique<ControlServer>(
        options_.socket_path.empty() ? rig_.daemon.socket : options_.socket_path, server_options(options_),
        [this](ClientId c, std::string_view line) { on_line(c, line); }, [this](ClientId c) { on_disconnect(c); });
  } catch (const std::exception& e) {
    capture_->close();
    throw DaemonError(std::string("cannot serve the control socket: ") + e.what());
  }
  // Last, so that a start that fails (a camera, the socket) leaves no empty session behind: under
  // Restart=on-failure that would be one more every few seconds.
  try {
    const std::string dir = options_.session_dir.empty() ? new_session_dir(rig_.storage.root) : options_.session_dir;
    store_ = std::make_unique<SessionStore>(dir, rig_);
  } catch (const std::exception& e) {
    server_.reset();
    capture_->close();
    throw DaemonError(std::string("cannot open the session: ") + e.what());
  }
  load_sets();

  LiveGuidanceOptions guidance_options;
  guidance_options.global_candidates = options_.guidance_global_candidates;
  guidance_options.intrinsic_candidates = options_.guidance_intrinsic_candidates;
  guidance_ = std::make_unique<LiveGuidance>(
      rig_, [this](const json& g) { broadcast_event({{"event", "guidance"}, {"guidance", g}}); }, guidance_options);
  auto_ = std::make_unique<AutoCapture>(rig_.auto_capture, names_, rig_.board.cols * rig_.board.rows);
  if (rig_.auto_capture.enabled) auto_->set_mode({true, false, -1});

  spdlog::info("rig {}: {} cameras open; session {} (next set {}); listening on {}", rig_.name, rig_.cameras.size(),
               store_->dir(), store_->next_set_id(), server_->path());
}

AcquisitionDaemon::~AcquisitionDaemon() {
  request_stop();
  if (capture_thread_.joinable()) capture_thread_.join();
  if (pump_thread_.joinable()) pump_thread_.join();
  if (reconnect_thread_.joinable()) reconnect_thread_.join();
  detect_cv_.notify_all();
  if (detect_thread_.joinable()) detect_thread_.join();
  guidance_.reset();
  server_.reset();
  capture_->close();
}

void AcquisitionDaemon::run() {
  {
    std::vector<int> existing;
    {
      std::lock_guard<std::mutex> lock(state_mutex_);
      existing = store_->set_ids();
    }
    guidance_->start(store_->dir(), existing);
  }
  detect_slots_.resize(cameras_.size());
  detect_thread_ = std::thread([this] { detect_worker(); });
  pump_thread_ = std::thread([this] { pump(); });
  reconnect_thread_ = std::thread([this] { reconnect_worker(); });
  capture_thread_ = std::thread([this] { capture_worker(); });
  server_->run();
  capture_thread_.join();
  pump_thread_.join();
  reconnect_thread_.join();
  detect_cv_.notify_all();
  detect_thread_.join();
  guidance_->stop();
  spdlog::info("stopped; session {} has {} sets, next set {}", store_->dir(), store_->set_ids().size(),
               store_->next_set_id());
}

void AcquisitionDaemon::request_stop() {
  stopping_ = true;
  {
    std::lock_guard<std::mutex> lock(job_mutex_);
    job_cv_.notify_all();
  }
  pump_cv_.notify_all();
  {
    std::lock_guard<std::mutex> lock(detect_mutex_);
    detect_cv_.notify_all();
  }
}

void AcquisitionDaemon::request_reload() {
  std::lock_guard<std::mutex> lock(job_mutex_);
  reload_requested_ = true;
  job_cv_.notify_all();
}

// ---- requests -------------------------------------------------------------------------------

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

// ---- camera work ----------------------------------------------------------------------------

void AcquisitionDaemon::apply_feature(std::size_t index, Feature feature, double value, double* read_back) {
  Camera& cam = capture_->camera(index);
  const std::string name = feature_name(cam, feature);
  std::string text = number_text(value);
  if (name == "GainRaw") text = std::to_string(std::lround(value));  // ace GigE: integer raw gain
  cam.set_feature(name, text);
  if (read_back) {
    try {
      *read_back = std::stod(cam.get_feature(name));
    } catch (const std::invalid_argument&) {
      *read_back = value;
    }
  }
}

json AcquisitionDaemon::set_feature(const Request& req) {
  const std::size_t index = static_cast<std::size_t>(rig_.camera_index(req.camera));
  {
    std::lock_guard<std::mutex> lock(state_mutex_);
    if (!cameras_[index].connected) {
      return error_reply(req.id, "refused: camera " + req.camera + " is disconnected (" + cameras_[index].last_error +
                                     "); the value is applied when it comes back only through reload");
    }
  }
  double applied = req.value;
  try {
    ++captures_waiting_;
    std::lock_guard<std::mutex> rig_lock(rig_mutex_);
    --captures_waiting_;
    apply_feature(index, req.feature, req.value, &applied);
  } catch (const std::exception& e) {
    return error_reply(req.id, std::string("camera ") + req.camera + " refused " + to_string(req.feature) + " " +
                                   number_text(req.value) + ": " + e.what());
  }
  {
    std::lock_guard<std::mutex> lock(state_mutex_);
    (req.feature == Feature::kExposureUs ? cameras_[index].exposure_us : cameras_[index].gain_db) = applied;
  }
  spdlog::info("{}: {} = {}", req.camera, to_string(req.feature), applied);
  return ok_reply(req.id, {{"camera", req.camera}, {"feature", to_string(req.feature)}, {"value", applied}});
}

json AcquisitionDaemon::reload() {
  RigConfig fresh;
  try {
    fresh = load_rig_config(options_.config_path);
  } catch (const std::exception& e) {
    return json{{"error", std::string("rig file not reloaded, nothing changed: ") + e.what()}};
  }
  json applied = json::array();
  json not_applied = json::array();
  json errors = json::array();
  bool same_cameras = fresh.cameras.size() == rig_.cameras.size();
  for (std::size_t i = 0; same_cameras && i < fresh.cameras.size(); ++i) {
    same_cameras = fresh.cameras[i].name == rig_.cameras[i].name && fresh.cameras[i].device == rig_.cameras[i].device &&
                   fresh.cameras[i].backend == rig_.cameras[i].backend;
  }
  if (!same_cameras) not_applied.push_back("cameras added, removed or changed need a restart");
  if (fresh.trigger.mode != rig_.trigger.mode) not_applied.push_back("trigger.mode needs a restart");
  if (fresh.daemon.socket != rig_.daemon.socket) not_applied.push_back("daemon.socket needs a restart");
  for (const CameraConfig& c : fresh.cameras) {
    const int index = rig_.camera_index(c.name);
    if (index < 0) continue;
    const std::size_t i = static_cast<std::size_t>(index);
    {
      std::lock_guard<std::mutex> lock(state_mutex_);
      cameras_[i].exposure_us = c.exposure_us;
      cameras_[i].gain_db = c.gain_db;
      if (!cameras_[i].connected) {
        errors.push_back("camera " + c.name + " is disconnected; it gets these values when it reconnects");
        continue;
      }
    }
    double exposure = c.exposure_us;
    double gain = c.gain_db;
    try {
      ++captures_waiting_;
      std::lock_guard<std::mutex> rig_lock(rig_mutex_);
      --captures_waiting_;
      apply_feature(i, Feature::kExposureUs, c.exposure_us, &exposure);
      apply_feature(i, Feature::kGainDb, c.gain_db, &gain);
      applied.push_back({{"camera", c.name}, {"exposure_us", exposure}, {"gain_db", gain}});
      std::lock_guard<std::mutex> lock(state_mutex_);
      cameras_[i].exposure_us = exposure;
      cameras_[i].gain_db = gain;
    } catch (const std::exception& e) {
      errors.push_back("camera " + c.name + ": " + e.what());
    }
  }
  spdlog::info("reloaded exposure/gain from {}: {} cameras applied, {} errors", options_.config_path, applied.size(),
               errors.size());
  return json{{"applied", applied}, {"not_applied", not_applied}, {"errors", errors}};
}

Sighting AcquisitionDaemon::detect(const Frame& frame, bool global) const {
  // rigcal-run's decision on the full-resolution frame (docs/detection.md, "One decision
  // everywhere"): shrinking it first would refuse boards of small squares and scale the blur gate.
  Sighting s;
  const DetectorOptions opts =
      rig_detector_options(rig_, rig_.camera_index(frame.camera), global ? SetKind::kGlobal : SetKind::kIntrinsic);
  try {
    s.detection = detect_board(frame.image, opts, pixel_format_info(frame.pixel_format).bayer_pattern);
  } catch (const std::exception& e) {
    s.detection.found = false;
    s.detection.reason = std::string("detector failed: ") + e.what();
  }
  return s;
}

json AcquisitionDaemon::capture(const Request& req) {
  const bool global = req.cmd == Command::kCaptureGlobal;
  {
    std::lock_guard<std::mutex> lock(state_mutex_);
    std::vector<std::string> refused;
    for (const CameraState& s : cameras_) {
      if ((global || s.name == req.camera) && !s.connected) {
        refused.push_back("camera " + s.name + " is disconnected (" + s.last_error + ")");
      }
    }
    if (!refused.empty()) {
      std::string msg = "refused: ";
      for (std::size_t k = 0; k < refused.size(); ++k) msg += (k ? "; " : "") + refused[k];
      return error_reply(req.id, msg);
    }
  }

  using Clock = std::chrono::steady_clock;
  const auto t_start = Clock::now();
  CapturedSet set;
  {
    ++captures_waiting_;
    std::lock_guard<std::mutex> rig_lock(rig_mutex_);
    --captures_waiting_;
    set = capture_->capture(global ? std::string() : req.camera);
  }
  const auto t_captured = Clock::now();
  {
    std::lock_guard<std::mutex> lock(state_mutex_);
    for (const Frame& f : set.frames) {
      const int i = rig_.camera_index(f.camera);
      if (i < 0) continue;
      CameraState& s = cameras_[static_cast<std::size_t>(i)];
      s.arrivals.push_back(set.received_time_ns);
      s.seq++;
    }
    for (const CameraProblem& p : set.problems) {
      const int i = rig_.camera_index(p.camera);
      if (i >= 0 && p.cause == RejectCause::kMissing) cameras_[static_cast<std::size_t>(i)].missing++;
    }
  }
  if (!set.complete) {
    for (const CameraProblem& p : set.problems) {
      const int i = rig_.camera_index(p.camera);
      if (i >= 0 && p.cause == RejectCause::kDisconnected) note_connection(static_cast<std::size_t>(i), false, p.message);
    }
    for (const CameraProblem& p : set.problems) {
      if (p.cause == RejectCause::kDisconnected) {
        return error_reply(req.id, "refused: camera " + p.camera + " is disconnected (" + p.message + "); nothing stored");
      }
    }
    return error_reply(req.id, "capture failed: " + set.reason + "; nothing stored");
  }

  // The board check: rigcal-run's detection of each captured frame, all frames at once.
  std::vector<Sighting> sightings(set.frames.size());
  board_checks_.execute([&] {
    oneapi::tbb::parallel_for(
        oneapi::tbb::blocked_range<std::size_t>(0, set.frames.size(), 1),
        [&](const oneapi::tbb::blocked_range<std::size_t>& r) {
          for (std::size_t k = r.begin(); k != r.end(); ++k) sightings[k] = detect(set.frames[k], global);
        },
        oneapi::tbb::simple_partitioner());
  });
  json frame_quality = json::object();
  std::vector<std::string> blind;
  const int expected = rig_.board.cols * rig_.board.rows;
  for (std::size_t k = 0; k < set.frames.size(); ++k) {
    const Sighting& s = sightings[k];
    frame_quality[set.frames[k].camera] = sighting_quality(s, expected);
    if (!s.detection.found) {
      blind.push_back("camera " + set.frames[k].camera + " does not see the whole board: " +
                      (s.detection.reason.empty() ? std::string("no board found") : s.detection.reason));
    }
  }
  if (req.check_board && !blind.empty()) {
    std::string msg = "refused: ";
    for (std::size_t k = 0; k < blind.size(); ++k) msg += (k ? "; " : "") + blind[k];
    return error_reply(req.id, msg + " (nothing stored; check_board:false stores it anyway)");
  }

  const auto t_checked = Clock::now();
  int id = 0;
  std::string not_durable;
  try {
    id = store_->commit(set);
  } catch (const SetNotDurable& e) {
    // Visible in sets/ and in list_sets: say so, never "nothing stored".
    id = e.id();
    not_durable = e.what();
    spdlog::error("{}", not_durable);
  } catch (const std::exception& e) {
    return error_reply(req.id, std::string("capture failed: cannot write set: ") + e.what() + "; nothing stored");
  }
  SetRecord rec;
  try {
    rec = load_set_record(store_->dir() + "/sets/" + set_dir_name(id));
  } catch (const std::exception&) {
    rec = to_set_record(set);
    if (rec.created.empty()) rec.created = now_iso8601();
  }
  rec.id = id;
  std::size_t count = 0;
  json entry;
  {
    std::lock_guard<std::mutex> lock(state_mutex_);
    sets_.put(rec, frame_quality);
    entry = sets_.entry(id);
    count = sets_.size();
  }
  record_quality(id, frame_quality);
  {
    LiveSet live;
    live.set = id;
    live.intrinsic = !global;
    live.camera = global ? -1 : rig_.camera_index(req.camera);
    const std::size_t corners = static_cast<std::size_t>(rig_.board.cols * rig_.board.rows);
    for (std::size_t k = 0; k < set.frames.size(); ++k) {
      const BoardDetection& d = sightings[k].detection;
      const int camera = rig_.camera_index(set.frames[k].camera);
      if (!d.found || d.corners.size() != corners || camera < 0) continue;
      RigObservation v;
      v.set = id;
      v.camera = camera;
      for (std::size_t c = 0; c < corners; ++c) {
        v.ids.push_back(static_cast<int>(c));
        v.pixels.emplace_back(d.corners[c].x, d.corners[c].y);
      }
      live.views.push_back(std::move(v));
    }
    guidance_->add(std::move(live));
  }
  auto ms = [](Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); };
  spdlog::info("set {} ({}{}) committed, spread {:.2f} ms; capture {:.0f} ms, board check {:.0f} ms, write {:.0f} ms", id,
               to_string(rec.kind), rec.camera.empty() ? "" : " " + rec.camera, set.spread_ms, ms(t_captured - t_start),
               ms(t_checked - t_captured), ms(Clock::now() - t_checked));
  broadcast_event({{"event", "sets"},
                   {"action", "added"},
                   {"set", id},
                   {"kind", to_string(rec.kind)},
                   {"camera", rec.camera},
                   {"next_set_id", store_->next_set_id()},
                   {"sets", count}});
  // The set as list_sets shows it.
  json reply = {{"set", std::move(entry)}, {"durable", not_durable.empty()}};
  if (!not_durable.empty()) reply["warning"] = not_durable + " (it may be lost if the host loses power now)";
  return ok_reply(req.id, std::move(reply));
}

void AcquisitionDaemon::capture_worker() {
  for (;;) {
    std::optional<CaptureJob> job;
    bool reload_now = false;
    {
      std::unique_lock<std::mutex> lock(job_mutex_);
      job_cv_.wait(lock, [&] { return stopping_ || job_.has_value() || reload_requested_; });
      if (job_.has_value()) {
        job = std::move(job_);
        job_.reset();
        job_running_ = true;
      } else if (reload_requested_) {
        reload_requested_ = false;
        reload_now = true;
        job_running_ = true;
      } else {
        break;  // stopping and nothing in flight
      }
    }
    if (reload_now) {
      const json result = reload();
      if (result.contains("error")) spdlog::error("SIGHUP: {}", result["error"].get<std::string>());
    } else {
      json reply;
      try {
        switch (job->request.cmd) {
          case Command::kCaptureGlobal:
          case Command::kCaptureIntrinsic:
            reply = capture(job->request);
            break;
          case Command::kSetFeature:
            reply = set_feature(job->request);
            break;
          case Command::kDoctor:
            reply = doctor(job->request);
            break;
          default: {
            json body = reload();
            reply = body.contains("error") ? error_reply(job->request.id, body["error"].get<std::string>())
                                           : ok_reply(job->request.id, std::move(body));
          }
        }
      } catch (const std::exception& e) {
        reply = error_reply(job->request.id, std::string("internal error: ") + e.what());
      }
      // Free before replying: a client that sends its next capture on the reply must not be busy.
      {
        std::lock_guard<std::mutex> lock(job_mutex_);
        job_running_ = false;
        capturing_set_ = 0;
      }
      if (job->automatic) {
        announce_auto_capture(*job, reply);
      } else {
        server_->send(job->client, to_line(reply));
      }
      continue;
    }
    std::lock_guard<std::mutex> lock(job_mutex_);
    job_running_ = false;
    capturing_set_ = 0;
  }
  // Let the last replies reach their clients, then end the server loop.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(1);
  while (server_->pending_bytes() > 0 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  server_->stop();
}

// ---- previews, detection, reconnects --------------------------------------------------------

void AcquisitionDaemon::note_connection(std::size_t index, bool connected, const std::string& reason) {
  std::string name;
  std::string text;
  {
    std::lock_guard<std::mutex> lock(state_mutex_);
    CameraState& s = cameras_[index];
    if (s.connected == connected) {
      if (!connected && !reason.empty()) s.last_error = reason;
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
      s.last_error = "lost at " + iso_time(now) + ": " + (reason.empty() ? "no answer" : reason) + "; reconnecting every " +
                     seconds_text(options_.reconnect_period_s);
      text = s.last_error;
      s.sighting.reset();
    }
  }
  if (connected) {
    spdlog::info("camera {} {}", name, text);
  } else {
    spdlog::warn("camera {} {}", name, text);
  }
  broadcast_event({{"event", "camera"}, {"camera", name}, {"connected", connected}, {"reason", text}});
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

void AcquisitionDaemon::publish_preview(std::size_t index, const Frame& frame, const std::optional<Sighting>& sighting) {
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
      json detection = nullptr;
      if (sighting) {
        const BoardDetection& d = sighting->detection;
        json corners = json::array();
        if (d.found) {
          for (const cv::Point2f& p : d.corners) corners.push_back(point_json(p, scale));
        }
        const bool have = d.found && static_cast<int>(d.corners.size()) == expected;
        detection = {{"found", d.found},
                     {"reason", d.reason},
                     {"seq", sighting->seq},
                     {"corners", corners},
                     {"origin", have ? corners[0] : json(nullptr)},
                     {"x_end", have ? corners[static_cast<std::size_t>(rig_.board.cols - 1)] : json(nullptr)},
                     {"expected", expected}};
      }
      json event = {{"event", "preview"},
                    {"camera", name},
                    {"seq", seq},
                    {"width", small.cols},
                    {"height", small.rows},
                    {"scale", scale},
                    {"format", "mono8"},
                    {"timestamp_ns", frame.system_timestamp_ns},
                    {"data", base64_encode(small.data, small.total())},
                    {"detection", detection}};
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
  const double detect_hz =
      auto_->status().mode.enabled ? std::max(options_.detect_hz, options_.auto_capture_detect_hz) : options_.detect_hz;
  bool want_detect = now - last_detect >= static_cast<std::int64_t>(kNsPerS / detect_hz);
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
    while (!s.arrivals.empty() && set.received_time_ns - s.arrivals.front() > kFpsWindowNs) s.arrivals.pop_front();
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
      spdlog::warn("camera {}: reapplying exposure/gain after reconnect: {}", rig_.cameras[index].name, e.what());
    }
  }
  const std::string error = capture_->status()[index].last_error;
  {
    std::lock_guard<std::mutex> lock(state_mutex_);
    cameras_[index].last_reconnect_try_ns = host_time_ns();
    if (!back && !error.empty()) {
      cameras_[index].last_error = "lost at " + iso_time(cameras_[index].lost_at_ns) + ": " + error +
                                   "; reconnecting every " + seconds_text(options_.reconnect_period_s);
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

// ---- auto-capture ---------------------------------------------------------------------------

void AcquisitionDaemon::on_sighting(std::size_t index, std::int64_t time_ns, const Sighting& sighting) {
  std::vector<Eigen::Vector2d> corners;
  const BoardDetection& d = sighting.detection;
  if (d.found) {
    corners.reserve(d.corners.size());
    for (const cv::Point2f& p : d.corners) corners.emplace_back(p.x, p.y);
  }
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
  broadcast_event({{"event", "auto_capture"},
                   {"set", id},
                   {"kind", intrinsic ? "intrinsic" : "global"},
                   {"camera", intrinsic ? json(job.request.camera) : json(nullptr)},
                   {"message", message}});
}

// ---- the sets' index ------------------------------------------------------------------------

// SESSION/quality.jsonl: one line per set ({"set":ID,"frames":{...}}), appended and synced, so
// that the cost per set does not grow with the session. The last line for an id wins.
void AcquisitionDaemon::record_quality(int id, const json& frames) {
  const std::string path = store_->dir() + "/quality.jsonl";
  try {
    append_line_synced(path, to_line(json{{"set", id}, {"frames", frames}}));
  } catch (const std::exception& e) {
    spdlog::warn("{}: quality of set {} not recorded: {}", path, id, e.what());
  }
}

// Every set.yaml of the session, then the board checks the daemons that captured them recorded.
void AcquisitionDaemon::load_sets() {
  std::lock_guard<std::mutex> lock(state_mutex_);
  for (int id : store_->set_ids()) {
    SetRecord rec;
    try {
      rec = load_set_record(store_->dir() + "/sets/" + set_dir_name(id));
    } catch (const std::exception& e) {
      spdlog::warn("set {}: {}", id, e.what());
    }
    rec.id = id;
    sets_.put(rec);
  }
  // Sessions of older daemons kept one object rewritten whole: read it first, the log overrides.
  try {
    const json q = json::parse(read_file(store_->dir() + "/quality.json"));
    if (q.is_object()) {
      for (const auto& [key, frames] : q.items()) {
        int id = 0;
        const auto [end, error] = std::from_chars(key.data(), key.data() + key.size(), id);
        if (error == std::errc() && end == key.data() + key.size()) sets_.set_quality(id, frames);
      }
    }
  } catch (const std::exception&) {
    // none: a session of this daemon, or a new one
  }
  std::ifstream log(store_->dir() + "/quality.jsonl");
  for (std::string line; std::getline(log, line);) {
    // A line cut by a crash mid-append is not JSON: that set's quality is simply unknown.
    const json entry = json::parse(line, nullptr, false);
    if (entry.is_object() && entry.contains("set") && entry["set"].is_number_integer() && entry.contains("frames")) {
      sets_.set_quality(entry["set"].get<int>(), entry["frames"]);
    }
  }
}

// ---- signals --------------------------------------------------------------------------------

namespace {
sigset_t daemon_signals() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGTERM);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGHUP);
  return set;
}
}  // namespace

void block_daemon_signals() {
  const sigset_t set = daemon_signals();
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
  signal(SIGPIPE, SIG_IGN);
}

void run_with_signals(AcquisitionDaemon& daemon) {
  std::atomic<bool> done{false};
  std::thread watcher([&] {
    const sigset_t set = daemon_signals();
    const timespec tick{0, 200'000'000};
    while (!done) {
      const int sig = sigtimedwait(&set, nullptr, &tick);
      if (sig == SIGHUP) {
        spdlog::info("SIGHUP: reloading exposure/gain");
        daemon.request_reload();
      } else if (sig == SIGTERM || sig == SIGINT) {
        spdlog::info("{}: finishing the set in flight, then exiting", sig == SIGTERM ? "SIGTERM" : "SIGINT");
        daemon.request_stop();
      }
    }
  });
  try {
    daemon.run();
  } catch (...) {
    done = true;
    watcher.join();
    throw;
  }
  done = true;
  watcher.join();
}

}  // namespace rigcal
