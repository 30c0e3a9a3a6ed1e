#pragma once
// Aravis's GigE Vision camera emulator (arv_gv_fake_camera), in-process, on its own loopback
// address, filling every frame with recorded images: the real GVCP/GVSP protocol without a
// camera. Used by the Aravis backend tests and the acquisition benchmark. Needs root for the
// extra loopback addresses.

#include <arv.h>
#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace rigcal::test {

// 127.0.0.N added to lo for the lifetime of the object (and removed afterwards).
class LoopbackAddress {
 public:
  explicit LoopbackAddress(std::string address) : address_(std::move(address)) {
    const std::string cmd = "ip addr add " + address_ + "/8 dev lo 2>/dev/null";
    added_ = std::system(cmd.c_str()) == 0;
  }
  ~LoopbackAddress() {
    if (!added_) return;
    const std::string cmd = "ip addr del " + address_ + "/8 dev lo 2>/dev/null";
    if (std::system(cmd.c_str()) != 0)
      std::fprintf(stderr, "could not remove %s from lo\n", address_.c_str());
  }
  const std::string& address() const { return address_; }
  // Whether the address is usable now (added here, or already present).
  bool usable() const {
    const std::string cmd = "ip -4 addr show dev lo | grep -q ' " + address_ + "/'";
    return std::system(cmd.c_str()) == 0;
  }

 private:
  std::string address_;
  bool added_ = false;
};

inline bool can_run_emulators() { return geteuid() == 0; }

// Real photographs (Bouguet's calibration set shipped by opencv-doc), grey, resized to the
// sensor; noise when they are not installed.
inline std::vector<cv::Mat> recorded_frames(int first, int n, int width, int height) {
  std::vector<cv::Mat> out;
  for (int k = 0; k < n; ++k) {
    char path[128];
    std::snprintf(path, sizeof path, "/usr/share/doc/opencv-doc/examples/data/left%02d.jpg",
                  1 + (first + k) % 9);
    cv::Mat img = cv::imread(path, cv::IMREAD_GRAYSCALE);
    if (img.empty()) {
      img = cv::Mat(height, width, CV_8UC1);
      cv::RNG rng(static_cast<std::uint64_t>(first + k + 1));
      rng.fill(img, cv::RNG::UNIFORM, 0, 256);
    } else {
      cv::resize(img, img, cv::Size(width, height), 0, 0, cv::INTER_LINEAR);
    }
    out.push_back(img);
  }
  return out;
}

class GvEmulator {
 public:
  GvEmulator(const std::string& address, const std::string& serial, int width, int height,
             std::vector<cv::Mat> frames, const std::string& genicam_file = {})
      : frames_(std::move(frames)), width_(width), height_(height) {
    camera_ = arv_gv_fake_camera_new_full(address.c_str(), serial.c_str(),
                                          genicam_file.empty() ? nullptr : genicam_file.c_str());
    if (!camera_) return;
    ArvFakeCamera* fake = arv_gv_fake_camera_get_fake_camera(camera_);
    arv_fake_camera_write_register(fake, ARV_FAKE_CAMERA_REGISTER_SENSOR_WIDTH, width);
    arv_fake_camera_write_register(fake, ARV_FAKE_CAMERA_REGISTER_SENSOR_HEIGHT, height);
    arv_fake_camera_write_register(fake, ARV_FAKE_CAMERA_REGISTER_WIDTH, width);
    arv_fake_camera_write_register(fake, ARV_FAKE_CAMERA_REGISTER_HEIGHT, height);
    arv_fake_camera_set_trigger_frequency(fake, 1000);
    arv_fake_camera_set_fill_pattern(fake, &GvEmulator::fill, this);
  }
  ~GvEmulator() { stop(); }
  GvEmulator(const GvEmulator&) = delete;
  GvEmulator& operator=(const GvEmulator&) = delete;

  bool running() const { return camera_ && arv_gv_fake_camera_is_running(camera_); }
  void stop() {
    if (camera_) g_object_unref(camera_);
    camera_ = nullptr;
  }
  int frames_filled() const { return filled_; }
  // Each GVSP packet is dropped with this probability before it is sent (the emulator never resends).
  void set_lost_packet_ratio(double ratio) { g_object_set(camera_, "gvsp-lost-ratio", ratio, nullptr); }
  // The GenICam description the emulator serves (a test edits it to make a camera that refuses
  // part of its configuration, and passes it back as genicam_file).
  std::string genicam_xml() const {
    size_t size = 0;
    const char* xml = arv_fake_camera_get_genicam_xml(arv_gv_fake_camera_get_fake_camera(camera_), &size);
    return xml ? std::string(xml, size) : std::string();
  }
  // The recorded image the k-th frame (0-based) carries.
  const cv::Mat& frame(int k) const { return frames_[std::size_t(k) % frames_.size()]; }

 private:
  // Called from the emulator's thread for every frame it sends.
  static void fill(ArvBuffer* buffer, void* self_ptr, guint32, guint32, ArvPixelFormat) {
    auto* self = static_cast<GvEmulator*>(self_ptr);
    size_t size = 0;
    auto* data = static_cast<std::uint8_t*>(const_cast<void*>(arv_buffer_get_data(buffer, &size)));
    if (!data) return;
    const cv::Mat& img = self->frame(self->filled_++);
    std::memcpy(data, img.data, std::size_t(self->width_) * self->height_);
  }

  ArvGvFakeCamera* camera_ = nullptr;
  std::vector<cv::Mat> frames_;
  int width_, height_;
  std::atomic<int> filled_{0};
};

}  // namespace rigcal::test
