#pragma once
// The in-process fake camera (backend: fake): replays recorded images with the timing and the
// faults of config.fake (FakeCameraOptions), no Aravis involved.
//
// config.device is a session directory (camera `name` serves, in set-id order, the frames
// sets/NNNNNN/<name>.png of every set that has one) or a folder of images (*.png, *.pgm,
// *.tif, *.jpg in name order). Frames cycle when the recording runs out.

#include <condition_variable>
#include <deque>
#include <map>
#include <mutex>
#include <random>
#include <thread>
#include <vector>

#include "rigcal/acquire/camera.h"

namespace rigcal {

// The images the fake camera `camera_name` would replay from `source`, in order.
std::vector<std::string> fake_camera_sources(const std::string& source, const std::string& camera_name);

class FakeCamera : public Camera {
 public:
  explicit FakeCamera(CameraConfig config);
  ~FakeCamera() override;

  void open() override;
  void close() override;
  bool is_open() const override;
  bool connected() const override;
  bool reconnect() override;
  std::uint64_t generation() const override;
  std::string serial() const override;  // "fake-<name>"
  std::string model() const override { return "rigcal fake camera"; }
  bool is_simulated() const override { return true; }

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

  // Test hooks. Unplugging loses the camera at once (as disconnect_after does when its count is
  // reached); while unplugged reconnect() fails. Plugging it back lets reconnect() succeed and
  // clears disconnect_after.
  void set_plugged(bool plugged);
  // Latency of the next triggered frame only (a "late frame"), overriding latency and jitter.
  void delay_next_frame(std::chrono::milliseconds latency);
  // The next triggered frame arrives with this status and no image.
  void fail_next_frame(FrameStatus status);
  // The next n triggers are ignored without spending a frame id (a trigger arriving while the
  // camera is busy, a lost action packet).
  void ignore_next_triggers(int n);
  // The next reconnect() reaches the camera but its configuration is refused (as a real camera
  // may refuse a feature right after a power cycle): it stays disconnected, reconnect() is false.
  void fail_next_configuration(const std::string& message);
  // reconnect() takes this long while the camera is unplugged, holding the camera as Aravis's
  // discovery and close do (a camera that is unreachable is slow to give up on).
  void set_unreachable_delay(std::chrono::milliseconds delay);
  // While held, reconnect() waits inside, holding the camera, until released: an attempt stuck
  // for as long as a test needs. wait_reconnect_held() is true once an attempt waits there.
  void hold_reconnects(bool hold);
  bool wait_reconnect_held(std::chrono::milliseconds timeout) const;
  // Index (into fake_camera_sources) of the image the next trigger will serve.
  std::size_t next_image_index() const;
  // A live scene instead of one recorded frame per set. replay_by_time: every trigger (preview
  // or capture) serves the recorded image due at that host time, image k from start_ns +
  // k * period on (cycling), as a camera filming a board that moves as recorded; a zero period
  // returns to one image per captured set. show: every trigger serves `image` (converted as a
  // recorded frame is) until show() with an empty image returns to the recording; a script
  // renders what the camera would see and shows it.
  void replay_by_time(std::int64_t start_ns, std::chrono::nanoseconds period);
  void show(const cv::Mat& image);

 private:
  struct Pending {
    std::int64_t due_ns;
    Frame frame;
  };
  void worker();
  const cv::Mat& image_at(std::size_t index);
  void lose_connection_locked();

  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::thread worker_;
  bool stop_worker_ = false;

  std::vector<std::string> sources_;
  std::map<std::size_t, cv::Mat> cache_;
  std::size_t next_image_ = 0;
  bool open_ = false;
  bool plugged_ = true;
  bool connected_ = false;
  bool acquiring_ = false;
  std::uint64_t generation_ = 0;
  std::uint64_t frame_counter_ = 0;
  std::uint64_t delivered_since_open_ = 0;
  int disconnect_after_ = -1;
  std::optional<std::chrono::milliseconds> next_latency_;
  std::optional<FrameStatus> next_status_;
  int ignore_triggers_ = 0;
  std::string configuration_failure_;
  std::chrono::milliseconds unreachable_delay_{0};
  // The reconnect gate, apart from mutex_, which a held reconnect() keeps.
  mutable std::mutex gate_mutex_;
  mutable std::condition_variable gate_cv_;
  bool hold_reconnects_ = false;
  int reconnects_held_ = 0;
  std::map<std::string, std::string> features_;
  std::int64_t replay_start_ns_ = 0;
  std::int64_t replay_period_ns_ = 0;
  cv::Mat shown_;
  std::deque<Pending> pending_;  // triggered, not yet due, ordered by trigger
  std::deque<Frame> ready_;
  CameraCounters counters_;
  std::string last_error_;
  std::mt19937_64 rng_;
};

}  // namespace rigcal
