#include "rigcal/app/residuals.h"

#include <algorithm>
#include <cmath>
#include <set>

namespace rigcal::app {

ResidualSet residuals_by_camera(const CalibrationResult& cal, const std::vector<ResidualSample>& samples) {
  ResidualSet out;
  for (const CameraCalibration& c : cal.cameras) out.cameras.push_back({c.name, {}, 0, 0, 0});
  std::set<int> sets;
  for (const ResidualSample& s : samples) {
    if (s.camera < 0 || s.camera >= static_cast<int>(out.cameras.size())) continue;
    CameraResiduals& r = out.cameras[static_cast<std::size_t>(s.camera)];
    sets.insert(s.set_id);
    if (s.outlier) {
      ++r.outliers;
      continue;
    }
    r.residuals.emplace_back(static_cast<float>(s.after.x()), static_cast<float>(s.after.y()));
  }
  out.sets_used = static_cast<int>(sets.size());
  for (CameraResiduals& r : out.cameras) {
    double sum = 0;
    for (const cv::Point2f& e : r.residuals) {
      const double norm = std::hypot(e.x, e.y);
      sum += norm * norm;
      r.max_px = std::max(r.max_px, norm);
    }
    r.rms_px = r.residuals.empty() ? 0 : std::sqrt(sum / static_cast<double>(r.residuals.size()));
  }
  return out;
}

std::vector<float> residual_histogram(const std::vector<cv::Point2f>& residuals, int bins, float max_px) {
  std::vector<float> counts(static_cast<std::size_t>(std::max(bins, 1)), 0.0f);
  if (max_px <= 0) return counts;
  for (const cv::Point2f& e : residuals) {
    const float norm = std::hypot(e.x, e.y);
    const int b = std::min(static_cast<int>(norm / max_px * static_cast<float>(counts.size())),
                           static_cast<int>(counts.size()) - 1);
    counts[static_cast<std::size_t>(b)] += 1.0f;
  }
  return counts;
}

}  // namespace rigcal::app
