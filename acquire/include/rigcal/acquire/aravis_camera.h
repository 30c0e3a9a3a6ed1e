#pragma once
// Aravis backend (backend: aravis): GigE Vision and USB3 Vision cameras, and Aravis's GigE
// camera emulator. Stream buffers are allocated once in start(); a thin thread per camera pops
// them, copies the pixels into a Frame, pushes the buffer back and queues the Frame; it does no
// I/O (no feature access, no logging on the hot path).

#include <atomic>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <thread>

#include "rigcal/acquire/camera.h"

// Aravis types, kept out of rigcal's headers.
struct _ArvCamera;
struct _ArvStream;
struct _GError;

namespace rigcal {

// arv_update_device_list() rebuilds Aravis's global device list: whoever calls it holds this.
std::mutex& discovery_mutex();

class AravisCamera : public Camera {
 public:
  explicit AravisCamera(CameraConfig config, int n_buffers = 8);
  ~AravisCamera() override;

  void open() override;
  void close() override;
  bool is_open() const override;
  bool connected() const override;
  bool reconnect() override;
  std::uint64_t generation() const override;
  std::string serial() const override;
  std::string model() const override;
  std::string gige_address() const override;

  void configure(const TriggerConfig& trigger) override;
  void set_feature(const std::string& feature, const std::string& value) override;
  std::string get_feature(const std::string& feature) override;

  void start() override;
  void stop() override;
  void trigger(TriggerPurpose purpose) override;
  std::optional<Frame> pop_frame(std::chrono::milliseconds timeout) override;
  int drain() override;

  CameraCounters counters() const override;
  std::string last_error() const override;

  // The feature names this camera uses (probed at open: ace GigE vs ace USB3 naming).
  const std::string& exposure_feature() const { return exposure_feature_; }
  const std::string& gain_feature() const { return gain_feature_; }

  // Called from Aravis's heartbeat thread.
  void on_control_lost();

 private:
  void reader();
  void stop_locked();
  void apply_config_locked(const TriggerConfig& trigger);
  [[noreturn]] void fail(const std::string& what, ::_GError* err);

  mutable std::mutex mutex_;  // guards the Aravis objects and the configuration state (held across I/O)
  _ArvCamera* camera_ = nullptr;
  _ArvStream* stream_ = nullptr;
  int n_buffers_;
  std::thread reader_;
  std::atomic<bool> stop_reader_{false};
  std::atomic<bool> open_{false};
  std::atomic<bool> connected_{false};
  std::atomic<std::uint64_t> generation_{0};
  std::optional<TriggerConfig> trigger_;
  bool acquiring_ = false;
  bool rearm_ = false;                    // lost while armed: arm again once reconnected
  std::string serial_, model_, address_;  // written under queue_mutex_, read under either
  std::string exposure_feature_, gain_feature_;
  double exposure_us_ = 0, gain_ = 0;
  std::string pixel_format_;

  // Reader thread -> pop_frame, and everything status reads (never held across camera I/O).
  mutable std::mutex queue_mutex_;
  std::condition_variable queue_cv_;
  std::deque<Frame> queue_;
  std::uint64_t last_raw_id_ = 0;
  std::uint64_t unwrapped_id_ = 0;
  bool have_id_ = false;
  CameraCounters counters_;
  // From streams already destroyed, and the current stream's as the reader last read them.
  std::uint64_t base_underruns_ = 0, base_missing_ = 0, base_received_ = 0;
  std::uint64_t stream_underruns_ = 0, stream_missing_ = 0, stream_received_ = 0;
  std::string last_error_;
};

}  // namespace rigcal
