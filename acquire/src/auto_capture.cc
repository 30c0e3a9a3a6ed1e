#include "rigcal/acquire/auto_capture.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "rigcal/calib/formats/fixed_decimals.h"

namespace rigcal {

namespace {

double max_motion_px(const std::vector<Eigen::Vector2d>& a, const std::vector<Eigen::Vector2d>& b) {
  double worst = 0;
  for (std::size_t k = 0; k < a.size() && k < b.size(); ++k) worst = std::max(worst, (a[k] - b[k]).norm());
  return worst;
}

// Mean side of the grid's squares in the view, in pixels: the lengths of the segments between
// neighbouring corners along both board axes.
double mean_square_px(const RigObservation& view, int cols) {
  double sum = 0;
  int n = 0;
  const int count = static_cast<int>(view.pixels.size());
  for (int k = 0; k < count; ++k) {
    if (k % cols + 1 < cols && k + 1 < count) {
      sum += (view.pixels[static_cast<std::size_t>(k + 1)] - view.pixels[static_cast<std::size_t>(k)]).norm();
      ++n;
    }
    if (k + cols < count) {
      sum +=
          (view.pixels[static_cast<std::size_t>(k + cols)] - view.pixels[static_cast<std::size_t>(k)]).norm();
      ++n;
    }
  }
  return n > 0 ? sum / n : 0;
}

// RMS distance between the corners two views share by id; infinity when they share none.
double rms_distance_px(const RigObservation& a, const RigObservation& b, int corners) {
  std::vector<const Eigen::Vector2d*> by_id(static_cast<std::size_t>(std::max(corners, 0)), nullptr);
  for (std::size_t j = 0; j < b.ids.size() && j < b.pixels.size(); ++j) {
    if (b.ids[j] >= 0 && b.ids[j] < corners) by_id[static_cast<std::size_t>(b.ids[j])] = &b.pixels[j];
  }
  double sum = 0;
  int n = 0;
  for (std::size_t i = 0; i < a.ids.size() && i < a.pixels.size(); ++i) {
    if (a.ids[i] < 0 || a.ids[i] >= corners || !by_id[static_cast<std::size_t>(a.ids[i])]) continue;
    sum += (a.pixels[i] - *by_id[static_cast<std::size_t>(a.ids[i])]).squaredNorm();
    ++n;
  }
  return n > 0 ? std::sqrt(sum / n) : std::numeric_limits<double>::infinity();
}

}  // namespace

const char* to_string(AutoCaptureState state) {
  switch (state) {
    case AutoCaptureState::kOff:
      return "off";
    case AutoCaptureState::kNoBoard:
      return "no_board";
    case AutoCaptureState::kMoving:
      return "moving";
    case AutoCaptureState::kStill:
      return "still";
    case AutoCaptureState::kDuplicate:
      return "duplicate";
    case AutoCaptureState::kCaptured:
      return "captured";
  }
  return "off";
}

AutoCapture::AutoCapture(const AutoCaptureConfig& config, std::vector<std::string> camera_names, int corners)
    : config_(config), names_(std::move(camera_names)), corners_(corners), tracks_(names_.size()) {}

bool AutoCapture::concerns(int camera) const { return !mode_.intrinsic || camera == mode_.camera; }

void AutoCapture::reset_locked() {
  tracks_.assign(names_.size(), Track{});
  armed_ = true;
  state_ = mode_.enabled ? AutoCaptureState::kNoBoard : AutoCaptureState::kOff;
  message_ = mode_.enabled ? "waiting for the board" : "";
}

AutoCaptureStatus AutoCapture::set_mode(const AutoCaptureMode& mode) {
  std::lock_guard<std::mutex> lock(mutex_);
  mode_ = mode;
  if (!mode_.intrinsic) mode_.camera = -1;
  reset_locked();
  return {mode_, config_, state_, message_};
}

std::optional<AutoCaptureFire> AutoCapture::observe(int camera, std::int64_t time_ns, bool found,
                                                    const std::vector<Eigen::Vector2d>& corners,
                                                    const DuplicateCheck& check) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!mode_.enabled || camera < 0 || camera >= static_cast<int>(tracks_.size()) || !concerns(camera)) {
    return std::nullopt;
  }
  Track& t = tracks_[static_cast<std::size_t>(camera)];
  const bool whole = found && static_cast<int>(corners.size()) == corners_;
  if (!whole) {
    // Out of view counts as motion: the next still period may fire.
    t = Track{};
    t.time_ns = time_ns;
    armed_ = true;
  } else {
    const double motion =
        t.whole ? max_motion_px(t.corners, corners) : std::numeric_limits<double>::infinity();
    if (motion > config_.still_px) {
      t.still_since_ns = time_ns;
      armed_ = true;
    }
    t.whole = true;
    t.corners = corners;
    t.time_ns = time_ns;
    t.last_motion_px = motion;
  }

  // The rig's view now: every camera concerned, by its latest detection.
  const std::int64_t still_ns = static_cast<std::int64_t>(config_.still_s * 1e9);
  std::int64_t newest = 0;
  for (std::size_t c = 0; c < tracks_.size(); ++c) {
    if (concerns(static_cast<int>(c))) newest = std::max(newest, tracks_[c].time_ns);
  }
  double still_for_s = std::numeric_limits<double>::infinity();
  std::string blind, moving;
  for (std::size_t c = 0; c < tracks_.size(); ++c) {
    if (!concerns(static_cast<int>(c))) continue;
    const Track& k = tracks_[c];
    // A detection older than the still time says nothing about the board now.
    if (!k.whole || newest - k.time_ns > std::max<std::int64_t>(still_ns, 1)) {
      if (blind.empty()) blind = names_[c];
      continue;
    }
    const double s = static_cast<double>(k.time_ns - k.still_since_ns) / 1e9;
    if (s < still_for_s) {
      still_for_s = s;
      if (std::isfinite(k.last_motion_px) && k.last_motion_px > config_.still_px) {
        moving = names_[c] + ": a corner moved " + fixed_decimals(k.last_motion_px, 1) + " px";
      } else {
        moving = names_[c];
      }
    }
  }
  if (!blind.empty()) {
    state_ = AutoCaptureState::kNoBoard;
    message_ = blind + " does not see the whole board";
    return std::nullopt;
  }
  if (!armed_) return std::nullopt;  // captured or duplicate: the message stays until the board moves
  if (still_for_s <= 0) {
    state_ = AutoCaptureState::kMoving;
    message_ = "board moving (" + moving + ")";
    return std::nullopt;
  }
  if (still_for_s < config_.still_s) {
    state_ = AutoCaptureState::kStill;
    message_ = "board still for " + fixed_decimals(still_for_s, 1) + " s of " +
               fixed_decimals(config_.still_s, 1) + " s";
    return std::nullopt;
  }

  AutoCaptureFire fire;
  fire.mode = mode_;
  fire.still_s = still_for_s;
  for (std::size_t c = 0; c < tracks_.size(); ++c) {
    if (!concerns(static_cast<int>(c))) continue;
    RigObservation v;
    v.camera = static_cast<int>(c);
    v.pixels = tracks_[c].corners;
    v.ids.resize(v.pixels.size());
    for (std::size_t k = 0; k < v.ids.size(); ++k) v.ids[k] = static_cast<int>(k);
    fire.views.push_back(std::move(v));
  }
  const DuplicateVerdict verdict = check ? check(fire.views) : DuplicateVerdict{};
  if (verdict.kind == DuplicateVerdict::kDeferred) {
    state_ = AutoCaptureState::kStill;
    message_ =
        "board still for " + fixed_decimals(still_for_s, 1) + " s; " +
        (verdict.message.empty() ? std::string("waiting to check for a near-duplicate") : verdict.message);
    return std::nullopt;
  }
  armed_ = false;
  if (verdict.kind == DuplicateVerdict::kDuplicate) {
    state_ = AutoCaptureState::kDuplicate;
    message_ =
        (verdict.message.empty() ? std::string("near-duplicate of a set already taken") : verdict.message) +
        "; move the board to a new pose";
    return std::nullopt;
  }
  state_ = AutoCaptureState::kCaptured;
  message_ = "capturing (board still for " + fixed_decimals(still_for_s, 1) + " s)";
  return fire;
}

void AutoCapture::captured(const std::string& message) {
  std::lock_guard<std::mutex> lock(mutex_);
  state_ = AutoCaptureState::kCaptured;
  message_ = message;
}

void AutoCapture::failed(const std::string& why) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!mode_.enabled) return;
  state_ = AutoCaptureState::kMoving;
  message_ = "auto-capture failed: " + why + "; move the board and hold it still again";
}

AutoCaptureStatus AutoCapture::status() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return {mode_, config_, state_, message_};
}

int image_space_duplicate(const std::vector<RigObservation>& views,
                          const std::vector<std::vector<RigObservation>>& taken, int cols, int rows,
                          double square_mm, double min_distance_mm, double* rms_px) {
  if (views.empty() || cols <= 0 || rows <= 0 || square_mm <= 0) return -1;
  for (const std::vector<RigObservation>& set : taken) {
    bool duplicate = true;
    double worst = 0;
    for (const RigObservation& v : views) {
      const RigObservation* same = nullptr;
      for (const RigObservation& w : set) {
        if (w.camera == v.camera) same = &w;
      }
      if (!same) {
        duplicate = false;
        break;
      }
      const double limit = min_distance_mm / square_mm * mean_square_px(v, cols);
      const double d = rms_distance_px(v, *same, cols * rows);
      if (!(d < limit)) {
        duplicate = false;
        break;
      }
      worst = std::max(worst, d);
    }
    if (duplicate && !set.empty()) {
      if (rms_px) *rms_px = worst;
      return set.front().set;
    }
  }
  return -1;
}

}  // namespace rigcal
