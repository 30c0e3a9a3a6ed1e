#include "rigcal/acquire/board_motion.h"

#include <algorithm>
#include <limits>

#include "rigcal/calib/formats/fixed_decimals.h"

namespace rigcal {

double largest_corner_motion_px(const std::vector<Eigen::Vector2d>& a,
                                const std::vector<Eigen::Vector2d>& b) {
  if (a.size() != b.size() || a.empty()) return std::numeric_limits<double>::infinity();
  double same = 0, turned = 0;
  const std::size_t n = a.size();
  for (std::size_t k = 0; k < n; ++k) {
    same = std::max(same, (a[k] - b[k]).norm());
    turned = std::max(turned, (a[k] - b[n - 1 - k]).norm());
  }
  return std::min(same, turned);
}

BoardMotion::BoardMotion(std::size_t cameras, int corners, double still_px)
    : corners_(corners), still_px_(still_px), tracks_(cameras) {}

void BoardMotion::observe(std::size_t camera, std::int64_t time_ns, bool found,
                          const std::vector<Eigen::Vector2d>& corners) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (camera >= tracks_.size()) return;
  Track& t = tracks_[camera];
  if (time_ns < t.reset_ns || time_ns < t.time_ns) return;
  const bool whole = found && static_cast<int>(corners.size()) == corners_;
  if (!whole) {
    const std::int64_t reset_ns = t.reset_ns;
    t = Track();
    t.reset_ns = reset_ns;
    t.time_ns = time_ns;
    return;
  }
  if (t.whole) {
    t.motion_px = largest_corner_motion_px(t.corners, corners);
    t.over_s = static_cast<double>(time_ns - t.time_ns) / 1e9;
    if (*t.motion_px > still_px_) t.still_since_ns = time_ns;
  } else {
    t.motion_px.reset();
    t.still_since_ns = time_ns;
  }
  t.whole = true;
  t.corners = corners;
  t.time_ns = time_ns;
}

void BoardMotion::reset(std::size_t camera, std::int64_t time_ns) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (camera >= tracks_.size()) return;
  tracks_[camera] = Track();
  tracks_[camera].reset_ns = time_ns;
}

CameraMotion BoardMotion::motion(std::size_t camera, std::int64_t now_ns, std::int64_t max_age_ns) const {
  std::lock_guard<std::mutex> lock(mutex_);
  CameraMotion m;
  if (camera >= tracks_.size()) return m;
  const Track& t = tracks_[camera];
  if (!t.whole || !t.motion_px || now_ns - t.time_ns > max_age_ns) return m;
  m.known = true;
  m.motion_px = *t.motion_px;
  m.over_s = t.over_s;
  m.still_s = static_cast<double>(t.time_ns - t.still_since_ns) / 1e9;
  return m;
}

std::vector<std::string> moving_cameras(const std::vector<std::string>& names,
                                        const std::vector<CameraMotion>& motion, double max_motion_px) {
  std::vector<std::string> out;
  if (max_motion_px <= 0) return out;
  for (std::size_t c = 0; c < names.size() && c < motion.size(); ++c) {
    const CameraMotion& m = motion[c];
    if (!m.known || m.motion_px <= max_motion_px) continue;
    out.push_back(names[c] + "'s corners moved " + fixed_decimals(m.motion_px, 1) + " px over the last " +
                  fixed_decimals(m.over_s, 1) + " s");
  }
  return out;
}

std::optional<std::string> not_still(const std::vector<std::string>& names,
                                     const std::vector<CameraMotion>& motion, double still_s) {
  double still_for_s = std::numeric_limits<double>::infinity();
  for (std::size_t c = 0; c < names.size() && c < motion.size(); ++c) {
    const CameraMotion& m = motion[c];
    if (!m.known) return names[c] + " does not see the whole board in two recent detections";
    if (m.still_s <= 0)
      return names[c] + ": a corner moved " + fixed_decimals(m.motion_px, 1) + " px over the last " +
             fixed_decimals(m.over_s, 1) + " s";
    still_for_s = std::min(still_for_s, m.still_s);
  }
  if (still_for_s >= still_s) return std::nullopt;
  return "board still for " + fixed_decimals(still_for_s, 1) + " s of " + fixed_decimals(still_s, 1) + " s";
}

}  // namespace rigcal
