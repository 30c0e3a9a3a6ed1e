#include "rigcal/acquire/acquisition_daemon.h"

#include <arv.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "rigcal/acquire/live_guidance.h"
#include "rigcal/acquire/pixel_format.h"
#include "rigcal/calib/formats/string_join.h"

namespace rigcal {

using nlohmann::json;

namespace {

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
  auto text = [](const char* s) { return std::string(s ? s : "?"); };
  std::vector<std::string> devices;
  for (unsigned i = 0; i < n; ++i) {
    devices.push_back(text(arv_get_device_id(i)) + " (serial " + text(arv_get_device_serial_nbr(i)) +
                      ", model " + text(arv_get_device_model(i)) + ", " + text(arv_get_device_address(i)) +
                      ")");
  }
  return "Aravis sees: " + join(devices);
}

cv::Mat shrink_to_gray8(const Frame& frame, int max_width, double* scale) {
  const cv::Mat gray = to_gray8(frame.image, pixel_format_info(frame.pixel_format).bayer_pattern);
  if (gray.cols <= max_width) {
    if (scale) *scale = 1;
    return gray;
  }
  const int height =
      std::max(1, static_cast<int>(std::lround(gray.rows * static_cast<double>(max_width) / gray.cols)));
  cv::Mat small;
  cv::resize(gray, small, cv::Size(max_width, height), 0, 0, cv::INTER_AREA);
  if (scale) *scale = static_cast<double>(gray.cols) / max_width;
  return small;
}

protocol::FrameQuality sighting_quality(const Sighting& s, int expected) {
  return {s.detection.found, s.detection.reason,    s.detection.corners.size(),
          expected,          s.detection.sharpness, s.detection.tilt_deg};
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
  capture_ = cameras.empty() ? std::make_unique<RigCapture>(rig_)
                             : std::make_unique<RigCapture>(rig_, std::move(cameras));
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
        [this](ClientId c, std::string_view line) { on_line(c, line); },
        [this](ClientId c) { on_disconnect(c); });
  } catch (const std::exception& e) {
    capture_->close();
    throw DaemonError(std::string("cannot serve the control socket: ") + e.what());
  }
  // Last, so that a start that fails (a camera, the socket) leaves no empty session behind: under
  // Restart=on-failure that would be one more every few seconds.
  try {
    const std::string dir =
        options_.session_dir.empty() ? new_session_dir(rig_.storage.root) : options_.session_dir;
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
  guidance_options.review = options_.review_estimate;
  guidance_ = std::make_unique<LiveGuidance>(
      rig_, [this](const protocol::Guidance& g) { broadcast_event(protocol::GuidanceEvent{g}); },
      guidance_options);
  auto_ = std::make_unique<AutoCapture>(rig_.auto_capture, names_, rig_.board.cols * rig_.board.rows);
  if (rig_.auto_capture.enabled) auto_->set_mode({true, false, -1});
  // Still, for a capture that waits, is also within quality.max_motion_px: the capture it
  // releases must not be refused.
  double still_px = rig_.auto_capture.still_px;
  if (rig_.quality.max_motion_px > 0) still_px = std::min(still_px, rig_.quality.max_motion_px);
  motion_ = std::make_unique<BoardMotion>(names_.size(), rig_.board.cols * rig_.board.rows, still_px);

  spdlog::info("rig {}: {} cameras open; session {} (next set {}); listening on {}", rig_.name,
               rig_.cameras.size(), store_->dir(), store_->next_set_id(), server_->path());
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

}  // namespace rigcal
