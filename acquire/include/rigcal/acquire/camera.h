#pragma once
// One camera behind one interface, whatever delivers its frames: Aravis (GigE Vision, USB3
// Vision) or the in-process fake that replays recorded images. RigCapture drives a rig of them.

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include <opencv2/core.hpp>

#include "rigcal/calib/formats/rig_config.h"

namespace rigcal {

// Aravis's buffer statuses; to_string gives the lower-case name stored in set.yaml.
enum class FrameStatus {
  kSuccess,
  kCleared,
  kTimeout,
  kMissingPackets,
  kWrongPacketId,
  kSizeMismatch,
  kFilling,
  kAborted,
  kUnsupportedFormat,  // delivered, but in a pixel format rigcal cannot store
  kUnknown
};
const char* to_string(FrameStatus status);

struct Frame {
  std::string camera;  // rig name
  std::string serial;
  // CV_8UC1 for 8-bit formats, CV_16UC1 (LSB-aligned) for 10/12/16-bit ones; Bayer stays raw
  // (one channel, pattern from pixel_format). Empty when status is not kSuccess.
  cv::Mat image;
  int width = 0;
  int height = 0;
  std::string pixel_format;              // GenICam name: Mono8, Mono12, BayerRG8, ...
  std::uint64_t frame_id = 0;            // camera frame counter, unwrapped to 64 bits (GigE ids are 16-bit)
  std::int64_t device_timestamp_ns = 0;  // camera clock
  std::int64_t system_timestamp_ns = 0;  // host CLOCK_REALTIME when the frame began arriving
  FrameStatus status = FrameStatus::kSuccess;
  double exposure_us = 0;
  double gain = 0;  // dB, or raw units on cameras that only have GainRaw
};

// Monotonic per camera; read from any thread.
struct CameraCounters {
  std::uint64_t completed = 0;         // frames delivered with status success
  std::uint64_t failed = 0;            // frames delivered with any other status
  std::uint64_t underruns = 0;         // frames lost because no stream buffer was free
  std::uint64_t missing_packets = 0;   // GigE packets never received
  std::uint64_t received_packets = 0;  // GigE packets received (0 for other transports)
  std::uint64_t overflows = 0;         // frames dropped because nobody popped the queue in time
  std::uint64_t disconnects = 0;
};

// A camera-level failure (cannot open, feature refused, control lost); names the camera.
// Why a frame is triggered: to be stored in a set, or only to be looked at.
enum class TriggerPurpose { kCapture, kPreview };

class CameraError : public std::runtime_error {
 public:
  CameraError(const std::string& camera, const std::string& what)
      : std::runtime_error("camera " + camera + ": " + what), camera_(camera) {}
  const std::string& camera() const { return camera_; }

 private:
  std::string camera_;
};

class Camera {
 public:
  explicit Camera(CameraConfig config) : config_(std::move(config)) {}
  virtual ~Camera() = default;
  Camera(const Camera&) = delete;
  Camera& operator=(const Camera&) = delete;

  const CameraConfig& config() const { return config_; }
  const std::string& name() const { return config_.name; }

  // Connects to config().device (aravis: serial number or device id; fake: the directory to
  // replay). Throws CameraError.
  virtual void open() = 0;
  virtual void close() = 0;  // idempotent; stops acquisition first
  virtual bool is_open() const = 0;
  // True once the camera streams (opened, configured, armed by start() or reconnect()); false
  // once the control channel is lost (cable pulled, emulator stopped) and after a reconnect()
  // that could not configure or arm it. Thread-safe.
  virtual bool connected() const = 0;
  // Closes and opens again, re-applying the last configure() and arming; false (with
  // last_error()) if the camera is still not reachable or refuses its configuration.
  virtual bool reconnect() = 0;
  // Increments on every successful open: frame ids restart after a reconnect.
  virtual std::uint64_t generation() const = 0;

  virtual std::string serial() const = 0;  // as the device reports it; empty before open()
  virtual std::string model() const = 0;
  // IPv4 address of a GigE Vision camera (for action commands); empty for other transports.
  virtual std::string gige_address() const { return {}; }
  // True for the in-process fake, which stands in for trigger hardware too (see trigger()).
  virtual bool is_simulated() const { return false; }

  // Applies config(): pixel format, ROI (image_size), exposure, gain, GigE packet size and delay,
  // and the rig's trigger mode (software: TriggerSource=Software; action: ActionDeviceKey/
  // GroupKey/GroupMask, TriggerSource=Action1; hardware: TriggerSource=trigger.line). Throws
  // CameraError naming the feature.
  virtual void configure(const TriggerConfig& trigger) = 0;
  // Any GenICam feature, value given as text and converted by the feature's type.
  virtual void set_feature(const std::string& feature, const std::string& value) = 0;
  virtual std::string get_feature(const std::string& feature) = 0;

  // Arms the camera: stream buffers queued, acquisition started, waiting for triggers.
  virtual void start() = 0;
  virtual void stop() = 0;
  // Fires one frame by software (TriggerSoftware). The fake camera also accepts it in action
  // and hardware mode, where it stands in for the action command or the trigger line.
  // A preview frame shows what the next capture would take: a fake camera replaying a recording
  // serves that frame without moving on, so previews never shift a replay against its sets.
  virtual void trigger(TriggerPurpose purpose) = 0;
  // The next delivered frame, waiting at most timeout; nullopt on timeout or when disconnected.
  virtual std::optional<Frame> pop_frame(std::chrono::milliseconds timeout) = 0;
  // Discards every frame already delivered; returns how many.
  virtual int drain() = 0;

  virtual CameraCounters counters() const = 0;
  virtual std::string last_error() const = 0;

 protected:
  CameraConfig config_;
};

// A camera of config.backend (not yet opened).
std::unique_ptr<Camera> make_camera(const CameraConfig& config);

// Host CLOCK_REALTIME in ns, the clock of Frame::system_timestamp_ns.
std::int64_t host_time_ns();

}  // namespace rigcal
