#include "view_residuals.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <utility>

namespace rigcal {

std::vector<ViewResiduals> views_worst_first(const std::vector<ResidualSample>& samples) {
  std::map<std::pair<int, int>, ViewResiduals> views;
  std::map<std::pair<int, int>, double> sum2;
  for (const ResidualSample& s : samples) {
    ViewResiduals& v = views[{s.set_id, s.camera}];
    v.set = s.set_id;
    v.camera = s.camera;
    if (s.outlier) {
      ++v.outliers;
      continue;
    }
    const double r = s.after.norm();
    ++v.count;
    sum2[{s.set_id, s.camera}] += r * r;
    if (v.worst_corner < 0 || r > v.worst_px) {
      v.worst_corner = s.corner;
      v.worst_px = r;
    }
  }
  std::vector<ViewResiduals> out;
  for (auto& [key, v] : views) {
    v.rms_px = v.count > 0 ? std::sqrt(sum2[key] / v.count) : 0;
    out.push_back(v);
  }
  std::stable_sort(out.begin(), out.end(),
                   [](const ViewResiduals& a, const ViewResiduals& b) { return a.rms_px > b.rms_px; });
  return out;
}

}  // namespace rigcal
