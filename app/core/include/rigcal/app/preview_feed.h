#pragma once
// Preview events of the daemon (docs/protocol.md, "preview") decoded off the UI thread, and the
// latest frame of each camera kept for the UI to pick up.

#include <chrono>
#include <cstdint>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

namespace rigcal::app {

struct PreviewDetection {
  bool found = false;
  std::string reason;
  std::vector<cv::Point2f> corners;   // preview pixels, corners[j*cols + i]
  std::optional<cv::Point2f> origin;  // corner id 0
  std::optional<cv::Point2f> x_end;   // corner id cols-1
  int expected = 0;
  std::uint64_t seq = 0;
};

struct PreviewFrame {
  std::string camera;
  std::uint64_t seq = 0;
  cv::Mat image;     // CV_8UC1, preview size
  double scale = 1;  // full-resolution pixels per preview pixel
  std::int64_t timestamp_ns = 0;
  std::optional<PreviewDetection> detection;
};

// Throws std::invalid_argument naming the member that is missing or malformed. The pixels are
// the event's "data", or `data` when the control client lifted them out of the line.
PreviewFrame parse_preview_event(const nlohmann::json& event, std::string_view data = {});

class PreviewFeed {
 public:
  struct Slot {
    PreviewFrame frame;
    std::uint64_t generation = 0;  // bumped on every new frame
    double fps = 0;                // preview frames per second arriving here
  };

  void push(PreviewFrame frame);  // any thread
  // Copies the slot when its generation differs from `seen` (cheap: cv::Mat shares the pixels).
  bool take_if_newer(const std::string& camera, std::uint64_t seen, Slot* out) const;
  double fps(const std::string& camera) const;
  std::string last_error() const;
  void set_error(std::string error);

 private:
  struct Entry {
    Slot slot;
    std::chrono::steady_clock::time_point window_start{};
    int window_frames = 0;
  };
  mutable std::mutex mutex_;
  std::map<std::string, Entry> entries_;
  std::string error_;
};

}  // namespace rigcal::app
