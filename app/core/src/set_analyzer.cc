#include "rigcal/app/set_analyzer.h"

#include <algorithm>
#include <filesystem>

#include <opencv2/imgproc.hpp>

#include "rigcal/calib/detect/board_detector.h"
#include "rigcal/calib/detect/rig_detector_options.h"
#include "rigcal/calib/formats/session.h"

namespace rigcal::app {

SetAnalyzer::SetAnalyzer() : thread_([this] { run(); }) {}

SetAnalyzer::~SetAnalyzer() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  cv_.notify_all();
  thread_.join();
}

void SetAnalyzer::set_session(const std::string& session_dir, const RigConfig& rig) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (session_dir == session_dir_) return;
  session_dir_ = session_dir;
  rig_ = rig;
  queue_.clear();
  results_.clear();
  ++session_epoch_;
  ++generation_;
}

void SetAnalyzer::sync(const std::vector<int>& set_ids) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    bool dropped = false;
    for (auto it = results_.begin(); it != results_.end();) {
      if (std::find(set_ids.begin(), set_ids.end(), it->first) == set_ids.end()) {
        it = results_.erase(it);
        dropped = true;
      } else {
        ++it;
      }
    }
    if (dropped) ++generation_;
    queue_.erase(std::remove_if(
                     queue_.begin(), queue_.end(),
                     [&](int id) { return std::find(set_ids.begin(), set_ids.end(), id) == set_ids.end(); }),
                 queue_.end());
    for (int id : set_ids) {
      if (results_.count(id) == 0 && std::find(queue_.begin(), queue_.end(), id) == queue_.end()) {
        queue_.push_back(id);
      }
    }
  }
  cv_.notify_all();
}

std::uint64_t SetAnalyzer::generation() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return generation_;
}

std::map<int, SetAnalysis> SetAnalyzer::results() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return results_;
}

int SetAnalyzer::pending() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return static_cast<int>(queue_.size());
}

void SetAnalyzer::run() {
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    cv_.wait(lock, [&] { return stopping_ || (!queue_.empty() && !session_dir_.empty()); });
    if (stopping_) return;
    const int id = queue_.front();
    const std::string dir = session_dir_;
    const RigConfig rig = rig_;
    const std::uint64_t epoch = session_epoch_;
    lock.unlock();
    SetAnalysis result = analyse(dir, rig, id);
    lock.lock();
    // The session may have changed or the set been deleted meanwhile.
    if (epoch != session_epoch_) continue;
    const auto it = std::find(queue_.begin(), queue_.end(), id);
    if (it == queue_.end()) continue;
    queue_.erase(it);
    results_[id] = std::move(result);
    ++generation_;
  }
}

SetAnalysis SetAnalyzer::analyse(const std::string& session_dir, const RigConfig& rig, int id) const {
  SetAnalysis out;
  out.id = id;
  const std::string set_dir = (std::filesystem::path(session_dir) / "sets" / set_dir_name(id)).string();
  SetRecord record;
  try {
    record = load_set_record(set_dir);
  } catch (const std::exception& e) {
    out.error = e.what();
    return out;
  }
  out.kind = to_string(record.kind);
  out.camera = record.camera;
  for (const FrameRecord& f : record.frames) {
    FrameAnalysis fa;
    fa.camera = f.camera;
    const LoadedImage loaded = load_image((std::filesystem::path(set_dir) / f.file).string());
    if (!loaded.error.empty()) {
      fa.reason = f.file + ": " + loaded.error;
      out.frames.push_back(std::move(fa));
      continue;
    }
    fa.image_size = loaded.image.size();
    const DetectorOptions options = rig_detector_options(rig, rig.camera_index(f.camera), record.kind);
    cv::Mat gray;
    try {
      gray = to_gray8(loaded.image, f.bayer_pattern);
      const BoardDetection det = detect_board(loaded.image, options, f.bayer_pattern);
      fa.found = det.found;
      fa.reason = det.reason;
      fa.corners = det.corners;
      fa.tilt_deg = det.tilt_deg;
      fa.sharpness = det.sharpness;
    } catch (const std::exception& e) {
      fa.reason = e.what();
    }
    if (!gray.empty()) {
      const double s = static_cast<double>(kThumbnailWidth) / gray.cols;
      cv::Mat small;
      cv::resize(gray, small, cv::Size(kThumbnailWidth, std::max(1, static_cast<int>(gray.rows * s))), 0, 0,
                 cv::INTER_AREA);
      cv::cvtColor(small, fa.thumbnail, cv::COLOR_GRAY2BGR);
      const cv::Scalar colour = fa.found ? cv::Scalar(0, 200, 0) : cv::Scalar(0, 0, 230);
      for (const cv::Point2f& p : fa.corners) {
        cv::circle(fa.thumbnail, cv::Point2f(static_cast<float>(p.x * s), static_cast<float>(p.y * s)), 1,
                   colour, cv::FILLED);
      }
    }
    out.frames.push_back(std::move(fa));
  }
  return out;
}

}  // namespace rigcal::app
