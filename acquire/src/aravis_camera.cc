#include "rigcal/acquire/aravis_camera.h"

#include <arv.h>

#include <algorithm>
#include <cstring>
#include <unordered_map>

#include <spdlog/spdlog.h>

#include "rigcal/acquire/pixel_format.h"

namespace rigcal {

std::mutex& discovery_mutex() {
  static std::mutex m;
  return m;
}

namespace {

FrameStatus to_frame_status(ArvBufferStatus s) {
  switch (s) {
    case ARV_BUFFER_STATUS_SUCCESS:
      return FrameStatus::kSuccess;
    case ARV_BUFFER_STATUS_CLEARED:
      return FrameStatus::kCleared;
    case ARV_BUFFER_STATUS_TIMEOUT:
      return FrameStatus::kTimeout;
    case ARV_BUFFER_STATUS_MISSING_PACKETS:
      return FrameStatus::kMissingPackets;
    case ARV_BUFFER_STATUS_WRONG_PACKET_ID:
      return FrameStatus::kWrongPacketId;
    case ARV_BUFFER_STATUS_SIZE_MISMATCH:
      return FrameStatus::kSizeMismatch;
    case ARV_BUFFER_STATUS_FILLING:
      return FrameStatus::kFilling;
    case ARV_BUFFER_STATUS_ABORTED:
      return FrameStatus::kAborted;
    default:
      return FrameStatus::kUnknown;
  }
}

std::string take_message(GError*& err) {
  std::string msg = err && err->message ? err->message : "unknown Aravis error";
  g_clear_error(&err);
  return msg;
}

void on_control_lost_cb(ArvDevice*, gpointer self) { static_cast<AravisCamera*>(self)->on_control_lost(); }

// The first available of the candidate feature names (ace GigE and ace USB3 differ).
std::string probe(ArvCamera* cam, std::initializer_list<const char*> names) {
  for (const char* n : names) {
    GError* err = nullptr;
    const bool ok = arv_camera_is_feature_available(cam, n, &err);
    g_clear_error(&err);
    if (ok) return n;
  }
  return {};
}

}  // namespace

AravisCamera::AravisCamera(CameraConfig config, int n_buffers)
    : Camera(std::move(config)), n_buffers_(n_buffers) {}

AravisCamera::~AravisCamera() { close(); }

void AravisCamera::fail(const std::string& what, GError* err) {
  std::string msg = what;
  if (err) msg += ": " + take_message(err);
  {
    std::lock_guard<std::mutex> q(queue_mutex_);
    last_error_ = msg;
  }
  throw CameraError(name(), msg);
}

void AravisCamera::open() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (camera_) return;
  std::string id = config_.device;
  std::string serial;
  {
    std::lock_guard<std::mutex> d(discovery_mutex());
    arv_update_device_list();
    for (unsigned i = 0; i < arv_get_n_devices(); ++i) {
      const char* dev_id = arv_get_device_id(i);
      const char* dev_serial = arv_get_device_serial_nbr(i);
      const char* dev_address = arv_get_device_address(i);
      if ((dev_id && config_.device == dev_id) || (dev_serial && config_.device == dev_serial) ||
          (dev_address && config_.device == dev_address)) {
        id = dev_id ? dev_id : config_.device;
        serial = dev_serial ? dev_serial : "";
        break;
      }
    }
  }
  GError* err = nullptr;
  ArvCamera* cam = arv_camera_new(id.c_str(), &err);
  if (!cam) fail("cannot open device '" + config_.device + "'", err);
  camera_ = reinterpret_cast<_ArvCamera*>(cam);

  if (serial.empty()) {
    const char* s = arv_camera_get_device_serial_number(cam, &err);
    if (s) serial = s;
    g_clear_error(&err);
  }
  const char* model = arv_camera_get_model_name(cam, &err);
  const std::string model_name = model ? model : "";
  g_clear_error(&err);
  std::string address;
  if (arv_camera_is_gv_device(cam)) {
    GSocketAddress* sa = arv_gv_device_get_device_address(ARV_GV_DEVICE(arv_camera_get_device(cam)));
    if (sa && G_IS_INET_SOCKET_ADDRESS(sa)) {
      gchar* text = g_inet_address_to_string(g_inet_socket_address_get_address(G_INET_SOCKET_ADDRESS(sa)));
      address = text;
      g_free(text);
    }
  }
  {
    std::lock_guard<std::mutex> q(queue_mutex_);
    serial_ = serial.empty() ? config_.device : serial;
    model_ = model_name;
    address_ = address;
  }
  open_ = true;
  g_signal_connect(arv_camera_get_device(cam), "control-lost", G_CALLBACK(on_control_lost_cb), this);
  exposure_feature_ = probe(cam, {"ExposureTime", "ExposureTimeAbs", "ExposureTimeRaw"});
  gain_feature_ = probe(cam, {"Gain", "GainAbs", "GainRaw"});
  {
    std::lock_guard<std::mutex> q(queue_mutex_);
    have_id_ = false;
    queue_.clear();
  }
  // Not connected yet: that is streaming, which start() (or reconnect()) establishes. A camera
  // that opens but refuses its configuration must not be announced back.
  connected_ = false;
  ++generation_;
}

void AravisCamera::stop_locked() {
  if (!acquiring_) return;
  stop_reader_ = true;
  if (reader_.joinable()) reader_.join();
  GError* err = nullptr;
  ArvCamera* cam = reinterpret_cast<ArvCamera*>(camera_);
  if (connected_) arv_camera_stop_acquisition(cam, &err);
  g_clear_error(&err);
  if (stream_) {
    ArvStream* stream = reinterpret_cast<ArvStream*>(stream_);
    guint64 completed = 0, failures = 0, underruns = 0;
    arv_stream_get_statistics(stream, &completed, &failures, &underruns);
    std::lock_guard<std::mutex> q(queue_mutex_);
    base_underruns_ += underruns;
    if (ARV_IS_GV_STREAM(stream)) {
      base_missing_ += arv_stream_get_info_uint64_by_name(stream, "n_missing_packets");
      base_received_ += arv_stream_get_info_uint64_by_name(stream, "n_received_packets");
    }
    stream_underruns_ = stream_missing_ = stream_received_ = 0;
    g_object_unref(stream);
    stream_ = nullptr;
  }
  acquiring_ = false;
}

void AravisCamera::close() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!camera_) return;
  stop_locked();
  ArvCamera* cam = reinterpret_cast<ArvCamera*>(camera_);
  ArvDevice* device = arv_camera_get_device(cam);
  // A control-lost emission in the heartbeat thread holds a reference to the device; if that
  // one were the last, the device would be finalized in its own heartbeat thread, which then
  // joins itself and aborts. So hold our own, wait for the emission to let go, release ours last.
  g_object_ref(device);
  g_signal_handlers_disconnect_by_data(device, this);
  g_object_unref(cam);
  for (int i = 0; i < 500 && g_atomic_int_get(&G_OBJECT(device)->ref_count) > 1; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  g_object_unref(device);
  camera_ = nullptr;
  open_ = false;
  connected_ = false;
  queue_cv_.notify_all();
}

bool AravisCamera::is_open() const { return open_; }

bool AravisCamera::connected() const { return connected_; }

std::uint64_t AravisCamera::generation() const { return generation_; }

bool AravisCamera::reconnect() {
  bool was_acquiring;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    was_acquiring = acquiring_ || rearm_;
  }
  close();
  try {
    open();
    std::lock_guard<std::mutex> lock(mutex_);
    if (trigger_) apply_config_locked(*trigger_);
    rearm_ = false;
  } catch (const CameraError& e) {
    std::lock_guard<std::mutex> lock(mutex_);
    rearm_ = was_acquiring;
    return false;
  }
  if (was_acquiring) {
    try {
      start();
    } catch (const CameraError&) {
      std::lock_guard<std::mutex> lock(mutex_);
      rearm_ = true;
      return false;
    }
  } else {
    connected_ = true;
  }
  return true;
}

std::string AravisCamera::serial() const {
  std::lock_guard<std::mutex> q(queue_mutex_);
  return serial_;
}

std::string AravisCamera::model() const {
  std::lock_guard<std::mutex> q(queue_mutex_);
  return model_;
}

std::string AravisCamera::gige_address() const {
  std::lock_guard<std::mutex> q(queue_mutex_);
  return address_;
}

void AravisCamera::configure(const TriggerConfig& trigger) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!camera_) throw CameraError(name(), "configure before open");
  apply_config_locked(trigger);
  trigger_ = trigger;
}

void AravisCamera::apply_config_locked(const TriggerConfig& trigger) {
  ArvCamera* cam = reinterpret_cast<ArvCamera*>(camera_);
  GError* err = nullptr;
  const PixelFormatInfo format = pixel_format_info(config_.pixel_format);
  if (!format.supported())
    fail("pixel format " + config_.pixel_format + " cannot be stored (use an unpacked Mono or Bayer format)",
         nullptr);
  arv_camera_set_pixel_format_from_string(cam, config_.pixel_format.c_str(), &err);
  if (err) fail("PixelFormat=" + config_.pixel_format, err);
  pixel_format_ = config_.pixel_format;
  if (config_.width > 0 && config_.height > 0) {
    arv_camera_set_region(cam, 0, 0, config_.width, config_.height, &err);
    if (err) fail("region " + std::to_string(config_.width) + "x" + std::to_string(config_.height), err);
  }
  if (exposure_feature_ == "ExposureTimeRaw")
    arv_camera_set_integer(cam, "ExposureTimeRaw", static_cast<gint64>(config_.exposure_us + 0.5), &err);
  else if (!exposure_feature_.empty())
    arv_camera_set_float(cam, exposure_feature_.c_str(), config_.exposure_us, &err);
  if (err) fail(exposure_feature_ + "=" + std::to_string(config_.exposure_us), err);
  if (gain_feature_ == "GainRaw") {
    // ace GigE: raw gain units, not dB; the rig file's value is taken as raw units.
    spdlog::warn("camera {}: only GainRaw exists, setting {} raw units", name(), config_.gain_db);
    arv_camera_set_integer(cam, "GainRaw", static_cast<gint64>(config_.gain_db + 0.5), &err);
  } else if (!gain_feature_.empty()) {
    arv_camera_set_float(cam, gain_feature_.c_str(), config_.gain_db, &err);
  }
  if (err) fail(gain_feature_ + "=" + std::to_string(config_.gain_db), err);
  exposure_us_ = config_.exposure_us;
  gain_ = config_.gain_db;
  if (exposure_feature_ == "ExposureTimeRaw")
    exposure_us_ = double(arv_camera_get_integer(cam, "ExposureTimeRaw", &err));
  else if (!exposure_feature_.empty())
    exposure_us_ = arv_camera_get_float(cam, exposure_feature_.c_str(), &err);
  g_clear_error(&err);
  if (gain_feature_ == "GainRaw")
    gain_ = double(arv_camera_get_integer(cam, "GainRaw", &err));
  else if (!gain_feature_.empty())
    gain_ = arv_camera_get_float(cam, gain_feature_.c_str(), &err);
  g_clear_error(&err);

  if (arv_camera_is_gv_device(cam)) {
    if (config_.packet_size > 0)
      arv_camera_gv_set_packet_size(cam, config_.packet_size, &err);
    else
      arv_camera_gv_auto_packet_size(cam, &err);
    if (err) fail("GigE packet size", err);
    if (config_.packet_delay_ns > 0) {
      arv_camera_gv_set_packet_delay(cam, config_.packet_delay_ns, &err);
      if (err) fail("GigE packet delay (GevSCPD)", err);
    }
  }

  arv_camera_set_acquisition_mode(cam, ARV_ACQUISITION_MODE_CONTINUOUS, &err);
  if (err) fail("AcquisitionMode=Continuous", err);
  std::string source;
  switch (trigger.mode) {
    case TriggerMode::kSoftware:
      source = "Software";
      break;
    case TriggerMode::kHardware:
      source = trigger.line;
      break;
    case TriggerMode::kAction:
      source = "Action1";
      if (probe(cam, {"ActionSelector"}) == "ActionSelector") {
        arv_camera_set_integer(cam, "ActionSelector", 1, &err);
        if (err) fail("ActionSelector=1", err);
      }
      arv_camera_set_integer(cam, "ActionDeviceKey", trigger.action_device_key, &err);
      if (err) fail("ActionDeviceKey", err);
      arv_camera_set_integer(cam, "ActionGroupKey", trigger.action_group_key, &err);
      if (err) fail("ActionGroupKey", err);
      arv_camera_set_integer(cam, "ActionGroupMask", trigger.action_group_mask, &err);
      if (err) fail("ActionGroupMask", err);
      break;
  }
  arv_camera_set_trigger(cam, source.c_str(), &err);
  if (err) fail("TriggerSource=" + source, err);
}

void AravisCamera::set_feature(const std::string& feature, const std::string& value) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!camera_) throw CameraError(name(), "not open");
  ArvGcNode* node =
      arv_device_get_feature(arv_camera_get_device(reinterpret_cast<ArvCamera*>(camera_)), feature.c_str());
  if (!node || !ARV_IS_GC_FEATURE_NODE(node)) fail("no feature " + feature, nullptr);
  GError* err = nullptr;
  if (ARV_IS_GC_COMMAND(node))
    arv_gc_command_execute(ARV_GC_COMMAND(node), &err);
  else
    arv_gc_feature_node_set_value_from_string(ARV_GC_FEATURE_NODE(node), value.c_str(), &err);
  if (err) fail(feature + "=" + value, err);
}

std::string AravisCamera::get_feature(const std::string& feature) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!camera_) throw CameraError(name(), "not open");
  ArvGcNode* node =
      arv_device_get_feature(arv_camera_get_device(reinterpret_cast<ArvCamera*>(camera_)), feature.c_str());
  if (!node || !ARV_IS_GC_FEATURE_NODE(node)) fail("no feature " + feature, nullptr);
  GError* err = nullptr;
  const char* v = arv_gc_feature_node_get_value_as_string(ARV_GC_FEATURE_NODE(node), &err);
  if (err) fail("reading " + feature, err);
  return v ? v : "";
}

void AravisCamera::start() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!camera_) throw CameraError(name(), "start before open");
  if (acquiring_) return;
  ArvCamera* cam = reinterpret_cast<ArvCamera*>(camera_);
  GError* err = nullptr;
  const guint payload = arv_camera_get_payload(cam, &err);
  if (err) fail("reading PayloadSize", err);
  ArvStream* stream = arv_camera_create_stream(cam, nullptr, nullptr, &err);
  if (!stream) fail("cannot create stream", err);
  if (ARV_IS_GV_STREAM(stream)) {
    // Aravis fails a frame after 100 ms without packets by default, too soon for 5 MP frames on a
    // busy host. Waiting half the trigger timeout for resends still closes a frame whose packets
    // were lost before the deadline, so the set says "incomplete", not "no frame".
    const guint retention_us =
        static_cast<guint>(std::max(100, (trigger_ ? trigger_->timeout_ms : 1000) / 2)) * 1000u;
    g_object_set(stream, "socket-buffer", ARV_GV_STREAM_SOCKET_BUFFER_AUTO, "packet-resend",
                 ARV_GV_STREAM_PACKET_RESEND_ALWAYS, "frame-retention", retention_us, nullptr);
  }
  for (int i = 0; i < n_buffers_; ++i) arv_stream_push_buffer(stream, arv_buffer_new_allocate(payload));
  stream_ = reinterpret_cast<_ArvStream*>(stream);
  arv_camera_start_acquisition(cam, &err);
  if (err) {
    g_object_unref(stream);
    stream_ = nullptr;
    fail("AcquisitionStart", err);
  }
  stop_reader_ = false;
  acquiring_ = true;
  reader_ = std::thread([this] { reader(); });
  connected_ = true;
}

void AravisCamera::stop() {
  std::lock_guard<std::mutex> lock(mutex_);
  stop_locked();
}

void AravisCamera::trigger(TriggerPurpose) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!camera_ || !connected_) throw CameraError(name(), "not connected");
  GError* err = nullptr;
  arv_camera_software_trigger(reinterpret_cast<ArvCamera*>(camera_), &err);
  if (err) fail("TriggerSoftware", err);
}

void AravisCamera::reader() {
  ArvStream* stream = reinterpret_cast<ArvStream*>(stream_);
  const PixelFormatInfo format = pixel_format_info(pixel_format_);
  const std::size_t max_queue = static_cast<std::size_t>(2 * n_buffers_);
  // Aravis dates a frame, and gives it its id, from the frame's leader packet. When the leader is
  // lost the buffer keeps its previous frame's date and id (none, if never used), and the frame
  // would be taken for an earlier trigger's: "no frame" instead of "incomplete".
  std::unordered_map<const ArvBuffer*, std::int64_t> last_date;
  while (!stop_reader_) {
    ArvBuffer* buffer = arv_stream_timeout_pop_buffer(stream, 100000);
    {
      guint64 completed = 0, failures = 0, underruns = 0;
      arv_stream_get_statistics(stream, &completed, &failures, &underruns);
      const bool gv = ARV_IS_GV_STREAM(stream);
      const guint64 missing = gv ? arv_stream_get_info_uint64_by_name(stream, "n_missing_packets") : 0;
      const guint64 received = gv ? arv_stream_get_info_uint64_by_name(stream, "n_received_packets") : 0;
      std::lock_guard<std::mutex> q(queue_mutex_);
      stream_underruns_ = underruns;
      stream_missing_ = missing;
      stream_received_ = received;
    }
    if (!buffer) continue;
    Frame f;
    f.camera = config_.name;
    f.serial = serial_;
    f.pixel_format = pixel_format_;
    f.exposure_us = exposure_us_;
    f.gain = gain_;
    f.status = to_frame_status(arv_buffer_get_status(buffer));
    f.device_timestamp_ns = static_cast<std::int64_t>(arv_buffer_get_timestamp(buffer));
    f.system_timestamp_ns = static_cast<std::int64_t>(arv_buffer_get_system_timestamp(buffer));
    const std::uint64_t raw_id = arv_buffer_get_frame_id(buffer);
    std::int64_t& previous_date = last_date[buffer];
    const bool undated = f.status != FrameStatus::kSuccess &&
                         (f.system_timestamp_ns == 0 || f.system_timestamp_ns == previous_date);
    previous_date = f.system_timestamp_ns;
    if (undated) {
      // Dated when Aravis gave up on it, with no camera time.
      f.system_timestamp_ns = host_time_ns();
      f.device_timestamp_ns = 0;
    }
    if (f.status == FrameStatus::kSuccess) {
      f.width = arv_buffer_get_image_width(buffer);
      f.height = arv_buffer_get_image_height(buffer);
      size_t size = 0;
      const void* data = arv_buffer_get_image_data(buffer, &size);
      const int type = format.bytes_per_pixel() == 2 ? CV_16UC1 : CV_8UC1;
      const std::size_t need = std::size_t(f.width) * f.height * format.bytes_per_pixel();
      if (!data || size < need || f.width <= 0 || f.height <= 0) {
        f.status = FrameStatus::kSizeMismatch;
      } else {
        f.image.create(f.height, f.width, type);
        std::memcpy(f.image.data, data, need);
      }
    }
    arv_stream_push_buffer(stream, buffer);

    std::lock_guard<std::mutex> q(queue_mutex_);
    if (undated) {
      // Its id is lost with the leader: provisionally the next one, leaving the unwrapping be.
      f.frame_id = unwrapped_id_ + 1;
    } else {
      // GigE Vision 1.x block ids are 16-bit, skip 0 and wrap: unwrap into a 64-bit counter.
      if (!have_id_) {
        unwrapped_id_ = raw_id;
        have_id_ = true;
      } else if (raw_id >= last_raw_id_) {
        unwrapped_id_ += raw_id - last_raw_id_;
      } else if (last_raw_id_ <= 0xffff) {
        unwrapped_id_ += raw_id + 0xffff - last_raw_id_;
      } else {
        unwrapped_id_ = raw_id;
      }
      last_raw_id_ = raw_id;
      f.frame_id = unwrapped_id_;
    }
    if (f.status == FrameStatus::kSuccess)
      ++counters_.completed;
    else
      ++counters_.failed;
    if (queue_.size() >= max_queue) {
      queue_.pop_front();
      ++counters_.overflows;
    }
    queue_.push_back(std::move(f));
    queue_cv_.notify_all();
  }
}

std::optional<Frame> AravisCamera::pop_frame(std::chrono::milliseconds timeout) {
  std::unique_lock<std::mutex> q(queue_mutex_);
  queue_cv_.wait_for(q, timeout, [&] { return !queue_.empty() || !connected_; });
  if (queue_.empty()) return std::nullopt;
  Frame f = std::move(queue_.front());
  queue_.pop_front();
  return f;
}

int AravisCamera::drain() {
  std::lock_guard<std::mutex> q(queue_mutex_);
  const int n = static_cast<int>(queue_.size());
  queue_.clear();
  return n;
}

CameraCounters AravisCamera::counters() const {
  // From what the reader thread published: never waits on the camera (mutex_ is held across
  // discovery and close, seconds when the camera is unreachable).
  std::lock_guard<std::mutex> q(queue_mutex_);
  CameraCounters c = counters_;
  c.underruns = base_underruns_ + stream_underruns_;
  c.missing_packets = base_missing_ + stream_missing_;
  c.received_packets = base_received_ + stream_received_;
  return c;
}

std::string AravisCamera::last_error() const {
  std::lock_guard<std::mutex> q(queue_mutex_);
  return last_error_;
}

void AravisCamera::on_control_lost() {
  connected_ = false;
  std::lock_guard<std::mutex> q(queue_mutex_);
  ++counters_.disconnects;
  last_error_ = "control of the camera lost (heartbeat failed)";
  queue_cv_.notify_all();
}

}  // namespace rigcal
