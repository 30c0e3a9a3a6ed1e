#include "rigcal/app/coverage.h"

#include <algorithm>
#include <cmath>

namespace rigcal::app {
namespace {

void add_corners(const FrameAnalysis& f, const CoverageThresholds& t, cv::Mat* heat, cv::Mat* reached) {
  if (f.image_size.width <= 0 || f.image_size.height <= 0) return;
  for (const cv::Point2f& p : f.corners) {
    const int cx = std::clamp(static_cast<int>(p.x / f.image_size.width * t.grid_cols), 0, t.grid_cols - 1);
    const int cy = std::clamp(static_cast<int>(p.y / f.image_size.height * t.grid_rows), 0, t.grid_rows - 1);
    if (heat) ++heat->at<int>(cy, cx);
    if (reached) reached->at<unsigned char>(cy, cx) = 1;
  }
}

}  // namespace

RigCoverage compute_coverage(const std::vector<std::string>& cameras, const std::map<int, SetAnalysis>& sets,
                             const CoverageThresholds& t) {
  RigCoverage rig;
  for (const std::string& name : cameras) {
    CameraCoverage c;
    c.camera = name;
    c.heat = cv::Mat::zeros(t.grid_rows, t.grid_cols, CV_32S);
    cv::Mat reached = cv::Mat::zeros(t.grid_rows, t.grid_cols, CV_8U);
    std::vector<double> tilts;
    for (const auto& [id, set] : sets) {
      for (const FrameAnalysis& f : set.frames) {
        if (f.camera != name || !f.found) continue;
        c.image_size = f.image_size;
        const bool intrinsic = set.kind == "intrinsic";
        add_corners(f, t, &c.heat, intrinsic ? &reached : nullptr);
        (intrinsic ? c.intrinsic_views : c.global_views)++;
        tilts.push_back(f.tilt_deg);
      }
    }
    c.intrinsic_cell_fraction = static_cast<double>(cv::countNonZero(reached)) / (t.grid_cols * t.grid_rows);
    if (!tilts.empty()) {
      c.tilt_min_deg = *std::min_element(tilts.begin(), tilts.end());
      c.tilt_max_deg = *std::max_element(tilts.begin(), tilts.end());
      double mean = 0;
      for (double v : tilts) mean += v;
      mean /= static_cast<double>(tilts.size());
      double var = 0;
      for (double v : tilts) var += (v - mean) * (v - mean);
      c.tilt_std_deg = std::sqrt(var / static_cast<double>(tilts.size()));
    }
    if (c.intrinsic_views < t.min_intrinsic_views) {
      c.missing.push_back(std::to_string(t.min_intrinsic_views - c.intrinsic_views) +
                          " more intrinsic view(s)");
    }
    if (c.intrinsic_cell_fraction < t.min_cell_fraction) {
      c.missing.push_back(
          "intrinsic views reach " + std::to_string(static_cast<int>(c.intrinsic_cell_fraction * 100)) +
          "% of the image cells, need " + std::to_string(static_cast<int>(t.min_cell_fraction * 100)) +
          "%: move the board into the empty cells");
    }
    if (c.tilt_max_deg - c.tilt_min_deg < t.min_tilt_range_deg) {
      c.missing.push_back("board tilts span " +
                          std::to_string(static_cast<int>(c.tilt_max_deg - c.tilt_min_deg)) + " deg, need " +
                          std::to_string(static_cast<int>(t.min_tilt_range_deg)) + " deg");
    }
    c.ready = c.missing.empty();
    rig.cameras.push_back(std::move(c));
  }
  for (const auto& [id, set] : sets) {
    if (set.kind != "global") continue;
    const bool complete = std::all_of(cameras.begin(), cameras.end(), [&](const std::string& name) {
      return std::any_of(set.frames.begin(), set.frames.end(),
                         [&](const FrameAnalysis& f) { return f.camera == name && f.found; });
    });
    if (complete) ++rig.complete_global_sets;
  }
  if (rig.complete_global_sets < t.min_global_sets) {
    rig.missing.push_back(std::to_string(t.min_global_sets - rig.complete_global_sets) +
                          " more global set(s) with every camera seeing the whole board");
  }
  for (const CameraCoverage& c : rig.cameras) {
    if (!c.ready) rig.missing.push_back(c.camera + " not ready");
  }
  rig.ready = rig.missing.empty();
  return rig;
}

}  // namespace rigcal::app
