#pragma once
// Reads captured sets from the session directory on a worker thread: board detection on every
// frame (the same detector rigcal-run uses) for the coverage panel and the per-set quality, plus
// small thumbnails for the sets list. The UI thread only ever copies finished results.

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <opencv2/core.hpp>

#include "rigcal/calib/formats/rig_config.h"

namespace rigcal::app {

struct FrameAnalysis {
  std::string camera;
  bool found = false;
  std::string reason;
  std::vector<cv::Point2f> corners;  // full-resolution pixels, corners[j*cols + i]
  cv::Size image_size;
  double tilt_deg = 0;
  double sharpness = 0;  // average edge width, px
  cv::Mat thumbnail;     // BGR, kThumbnailWidth wide, corners drawn
};

struct SetAnalysis {
  int id = 0;
  std::string kind;
  std::string camera;
  std::string error;  // the set could not be read
  std::vector<FrameAnalysis> frames;
};

inline constexpr int kThumbnailWidth = 160;

class SetAnalyzer {
 public:
  SetAnalyzer();
  ~SetAnalyzer();
  SetAnalyzer(const SetAnalyzer&) = delete;
  SetAnalyzer& operator=(const SetAnalyzer&) = delete;

  // A different session (or rig) drops every result.
  void set_session(const std::string& session_dir, const RigConfig& rig);
  // Analyses the sets not yet analysed or queued; forgets the ones not listed (deleted).
  void sync(const std::vector<int>& set_ids);

  std::uint64_t generation() const;  // bumped whenever a result is added or dropped
  std::map<int, SetAnalysis> results() const;
  int pending() const;

 private:
  void run();
  SetAnalysis analyse(const std::string& session_dir, const RigConfig& rig, int id) const;

  mutable std::mutex mutex_;
  std::condition_variable cv_;
  bool stopping_ = false;
  std::string session_dir_;
  RigConfig rig_;
  std::deque<int> queue_;
  std::map<int, SetAnalysis> results_;
  std::uint64_t generation_ = 0;
  std::uint64_t session_epoch_ = 0;
  std::thread thread_;
};

}  // namespace rigcal::app
