#include "rigcal/acquire/fake_camera.h"

#include <algorithm>
#include <cctype>
#include <filesystem>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "rigcal/acquire/pixel_format.h"
#include "rigcal/calib/formats/session.h"

namespace rigcal {

namespace fs = std::filesystem;

namespace {

// Decoded frames kept in memory; beyond this a replay decodes on every trigger.
constexpr std::size_t kCacheBytes = std::size_t{1} << 30;

bool is_image_file(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext == ".png" || ext == ".pgm" || ext == ".tif" || ext == ".tiff" || ext == ".jpg" ||
         ext == ".jpeg" || ext == ".bmp";
}

// The recorded image in the depth the configured pixel format delivers.
cv::Mat convert_for(const cv::Mat& raw, const PixelFormatInfo& format) {
  cv::Mat img = raw;
  if (img.channels() == 3)
    cv::cvtColor(img, img, cv::COLOR_BGR2GRAY);
  else if (img.channels() == 4)
    cv::cvtColor(img, img, cv::COLOR_BGRA2GRAY);
  if (format.bits <= 8 && img.depth() == CV_16U) {
    img.convertTo(img, CV_8U, 1.0 / 256);
  } else if (format.bits > 8 && img.depth() == CV_8U) {
    img.convertTo(img, CV_16U, double(1 << (format.bits - 8)));
  }
  return img;
}

}  // namespace

std::vector<std::string> fake_camera_sources(const std::string& source, const std::string& camera_name) {
  std::vector<std::string> out;
  const fs::path root(source);
  std::error_code ec;
  if (fs::is_regular_file(root, ec)) return {source};
  if (fs::is_directory(root / "sets", ec)) {
    for (int id : list_set_ids(source)) {
      const fs::path p = root / "sets" / set_dir_name(id) / (camera_name + ".png");
      if (fs::is_regular_file(p, ec)) out.push_back(p.string());
    }
    return out;
  }
  for (fs::directory_iterator it(root, ec), end; !ec && it != end; it.increment(ec))
    if (it->is_regular_file() && is_image_file(it->path())) out.push_back(it->path().string());
  std::sort(out.begin(), out.end());
  return out;
}

FakeCamera::FakeCamera(CameraConfig config)
    : Camera(std::move(config)), disconnect_after_(config_.fake.disconnect_after), rng_(config_.fake.seed) {
  features_["PixelFormat"] = config_.pixel_format;
  features_["ExposureTime"] = std::to_string(config_.exposure_us);
  features_["Gain"] = std::to_string(config_.gain_db);
  features_["TriggerSource"] = "Software";
}

FakeCamera::~FakeCamera() {
  hold_reconnects(false);
  close();
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_worker_ = true;
  }
  cv_.notify_all();
  if (worker_.joinable()) worker_.join();
}

void FakeCamera::open() {
  std::unique_lock<std::mutex> lock(mutex_);
  if (open_) return;
  if (!plugged_) throw CameraError(name(), "fake camera unplugged");
  const PixelFormatInfo format = pixel_format_info(config_.pixel_format);
  if (!format.supported()) throw CameraError(name(), "unsupported pixel format " + config_.pixel_format);
  if (sources_.empty()) {
    sources_ = fake_camera_sources(config_.device, name());
    if (sources_.empty())
      throw CameraError(
          name(), "nothing to replay in " + config_.device + " (no sets/*/" + name() + ".png, no images)");
    std::size_t bytes = 0;
    for (std::size_t i = 0; i < sources_.size() && bytes < kCacheBytes; ++i) {
      const cv::Mat& img = image_at(i);
      bytes += img.total() * img.elemSize();
    }
  }
  open_ = connected_ = true;
  ++generation_;
  delivered_since_open_ = 0;
  if (!worker_.joinable()) worker_ = std::thread([this] { worker(); });
}

void FakeCamera::close() {
  std::lock_guard<std::mutex> lock(mutex_);
  open_ = connected_ = acquiring_ = false;
  pending_.clear();
  ready_.clear();
  cv_.notify_all();
}

bool FakeCamera::is_open() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return open_;
}

bool FakeCamera::connected() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return connected_;
}

bool FakeCamera::reconnect() {
  std::unique_lock<std::mutex> lock(mutex_);
  {
    std::unique_lock<std::mutex> gate(gate_mutex_);
    ++reconnects_held_;
    gate_cv_.notify_all();
    gate_cv_.wait(gate, [&] { return !hold_reconnects_; });
    --reconnects_held_;
  }
  if (!plugged_) {
    if (unreachable_delay_.count() > 0) std::this_thread::sleep_for(unreachable_delay_);
    last_error_ = "fake camera unplugged";
    return false;
  }
  if (!configuration_failure_.empty()) {
    open_ = true;
    connected_ = false;
    last_error_ = configuration_failure_;
    configuration_failure_.clear();
    return false;
  }
  // A lost camera keeps its configuration and arming, as the Aravis backend restores them.
  pending_.clear();
  ready_.clear();
  open_ = connected_ = true;
  ++generation_;
  delivered_since_open_ = 0;
  last_error_.clear();
  return true;
}

std::uint64_t FakeCamera::generation() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return generation_;
}

std::string FakeCamera::serial() const { return "fake-" + name(); }

void FakeCamera::configure(const TriggerConfig& trigger) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!connected_) throw CameraError(name(), "not connected");
  switch (trigger.mode) {
    case TriggerMode::kSoftware:
      features_["TriggerSource"] = "Software";
      break;
    case TriggerMode::kAction:
      features_["ActionDeviceKey"] = std::to_string(trigger.action_device_key);
      features_["ActionGroupKey"] = std::to_string(trigger.action_group_key);
      features_["ActionGroupMask"] = std::to_string(trigger.action_group_mask);
      features_["TriggerSource"] = "Action1";
      break;
    case TriggerMode::kHardware:
      features_["TriggerSource"] = trigger.line;
      break;
  }
  features_["TriggerMode"] = "On";
}

void FakeCamera::set_feature(const std::string& feature, const std::string& value) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!connected_) throw CameraError(name(), "not connected");
  features_[feature] = value;
}

std::string FakeCamera::get_feature(const std::string& feature) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!connected_) throw CameraError(name(), "not connected");
  auto it = features_.find(feature);
  if (it == features_.end()) throw CameraError(name(), "no feature " + feature);
  return it->second;
}

void FakeCamera::start() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!connected_) throw CameraError(name(), "not connected");
  acquiring_ = true;
}

void FakeCamera::stop() {
  std::lock_guard<std::mutex> lock(mutex_);
  acquiring_ = false;
  pending_.clear();
}

void FakeCamera::trigger(TriggerPurpose purpose) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!connected_ || !acquiring_) return;  // an unarmed camera ignores triggers
  if (ignore_triggers_ > 0) {
    --ignore_triggers_;
    return;
  }
  const std::int64_t now = host_time_ns();
  const std::uint64_t id = ++frame_counter_;
  const std::size_t index = next_image_;
  if (purpose == TriggerPurpose::kCapture) next_image_ = (next_image_ + 1) % sources_.size();

  const FakeCameraOptions& opt = config_.fake;
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const bool dropped = unit(rng_) < opt.drop_probability;
  double latency_ms = opt.latency_ms + (opt.jitter_ms > 0 ? (2 * unit(rng_) - 1) * opt.jitter_ms : 0);
  if (next_latency_) {
    latency_ms = static_cast<double>(next_latency_->count());
    next_latency_.reset();
  }
  if (dropped) {
    next_status_.reset();
    return;
  }
  Frame f;
  f.camera = name();
  f.serial = "fake-" + name();
  f.pixel_format = config_.pixel_format;
  f.frame_id = id;
  f.device_timestamp_ns = now;
  f.exposure_us = config_.exposure_us;
  f.gain = config_.gain_db;
  if (next_status_) {
    f.status = *next_status_;
    next_status_.reset();
  } else if (!shown_.empty()) {
    f.image = shown_;
    f.width = f.image.cols;
    f.height = f.image.rows;
  } else if (replay_period_ns_ > 0) {
    const std::int64_t k = std::max<std::int64_t>(0, (now - replay_start_ns_) / replay_period_ns_);
    f.image = image_at(static_cast<std::size_t>(k) % sources_.size());
    f.width = f.image.cols;
    f.height = f.image.rows;
  } else {
    f.image = image_at(index);
    f.width = f.image.cols;
    f.height = f.image.rows;
  }
  const std::int64_t due = now + static_cast<std::int64_t>(std::max(0.0, latency_ms) * 1e6);
  pending_.push_back(Pending{due, std::move(f)});
  cv_.notify_all();
}

std::optional<Frame> FakeCamera::pop_frame(std::chrono::milliseconds timeout) {
  std::unique_lock<std::mutex> lock(mutex_);
  cv_.wait_for(lock, timeout, [&] { return !ready_.empty() || !connected_; });
  if (ready_.empty() || !connected_) return std::nullopt;
  Frame f = std::move(ready_.front());
  ready_.pop_front();
  return f;
}

int FakeCamera::drain() {
  std::lock_guard<std::mutex> lock(mutex_);
  const int n = static_cast<int>(ready_.size());
  ready_.clear();
  return n;
}

CameraCounters FakeCamera::counters() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return counters_;
}

std::string FakeCamera::last_error() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return last_error_;
}

void FakeCamera::set_plugged(bool plugged) {
  std::lock_guard<std::mutex> lock(mutex_);
  plugged_ = plugged;
  if (!plugged) {
    if (connected_) lose_connection_locked();
  } else {
    disconnect_after_ = -1;
  }
}

void FakeCamera::delay_next_frame(std::chrono::milliseconds latency) {
  std::lock_guard<std::mutex> lock(mutex_);
  next_latency_ = latency;
}

void FakeCamera::fail_next_frame(FrameStatus status) {
  std::lock_guard<std::mutex> lock(mutex_);
  next_status_ = status;
}

void FakeCamera::ignore_next_triggers(int n) {
  std::lock_guard<std::mutex> lock(mutex_);
  ignore_triggers_ = n;
}

void FakeCamera::fail_next_configuration(const std::string& message) {
  std::lock_guard<std::mutex> lock(mutex_);
  configuration_failure_ = message;
}

void FakeCamera::set_unreachable_delay(std::chrono::milliseconds delay) {
  std::lock_guard<std::mutex> lock(mutex_);
  unreachable_delay_ = delay;
}

void FakeCamera::hold_reconnects(bool hold) {
  std::lock_guard<std::mutex> gate(gate_mutex_);
  hold_reconnects_ = hold;
  gate_cv_.notify_all();
}

bool FakeCamera::wait_reconnect_held(std::chrono::milliseconds timeout) const {
  std::unique_lock<std::mutex> gate(gate_mutex_);
  return gate_cv_.wait_for(gate, timeout, [&] { return hold_reconnects_ && reconnects_held_ > 0; });
}

std::size_t FakeCamera::next_image_index() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return next_image_;
}

void FakeCamera::replay_by_time(std::int64_t start_ns, std::chrono::nanoseconds period) {
  std::lock_guard<std::mutex> lock(mutex_);
  replay_start_ns_ = start_ns;
  replay_period_ns_ = period.count();
}

void FakeCamera::show(const cv::Mat& image) {
  cv::Mat converted = image.empty() ? cv::Mat() : convert_for(image, pixel_format_info(config_.pixel_format));
  if (converted.data == image.data) converted = image.clone();  // the caller may reuse its buffer
  std::lock_guard<std::mutex> lock(mutex_);
  shown_ = std::move(converted);
}

void FakeCamera::lose_connection_locked() {
  connected_ = false;
  plugged_ = false;
  pending_.clear();
  ready_.clear();
  ++counters_.disconnects;
  last_error_ = "connection lost";
  cv_.notify_all();
}

void FakeCamera::worker() {
  std::unique_lock<std::mutex> lock(mutex_);
  while (!stop_worker_) {
    if (pending_.empty()) {
      cv_.wait(lock, [&] { return stop_worker_ || !pending_.empty(); });
      continue;
    }
    auto next = std::min_element(pending_.begin(), pending_.end(),
                                 [](const Pending& a, const Pending& b) { return a.due_ns < b.due_ns; });
    const std::int64_t now = host_time_ns();
    if (next->due_ns > now) {
      cv_.wait_for(lock, std::chrono::nanoseconds(next->due_ns - now));
      continue;
    }
    if (disconnect_after_ >= 0 && delivered_since_open_ >= static_cast<std::uint64_t>(disconnect_after_)) {
      lose_connection_locked();
      continue;
    }
    Frame f = std::move(next->frame);
    const std::int64_t due = next->due_ns;
    pending_.erase(next);
    // The simulated arrival time, not the moment this thread got to run: a loaded host must not
    // widen the spread of frames that were due together.
    f.system_timestamp_ns = due;
    ++delivered_since_open_;
    if (f.status == FrameStatus::kSuccess)
      ++counters_.completed;
    else
      ++counters_.failed;
    ready_.push_back(std::move(f));
    cv_.notify_all();
  }
}

const cv::Mat& FakeCamera::image_at(std::size_t index) {
  auto it = cache_.find(index);
  if (it != cache_.end()) return it->second;
  const cv::Mat raw = cv::imread(sources_[index], cv::IMREAD_UNCHANGED);
  if (raw.empty()) throw CameraError(name(), "cannot read recorded frame " + sources_[index]);
  cv::Mat img = convert_for(raw, pixel_format_info(config_.pixel_format));
  std::size_t bytes = 0;
  for (const auto& [k, m] : cache_) bytes += m.total() * m.elemSize();
  if (bytes >= kCacheBytes) cache_.clear();
  return cache_.emplace(index, std::move(img)).first->second;
}

}  // namespace rigcal
