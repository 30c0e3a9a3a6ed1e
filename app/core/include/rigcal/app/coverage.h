#pragma once
// How well the captured sets cover what the calibration needs, per camera: where corners fell on
// the image (a coarse grid heat map), how many views, how varied the board tilts are, and the
// readiness verdict with the thresholds of docs/gui.md ("Coverage").

#include <map>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "rigcal/app/set_analyzer.h"

namespace rigcal::app {

struct CoverageThresholds {
  int grid_cols = 8;  // heat-map cells across the image
  int grid_rows = 6;
  int min_intrinsic_views = 3;       // rig.yaml quality.min_intrinsic_sets
  double min_cell_fraction = 0.6;    // cells reached by a corner of an intrinsic view
  double min_tilt_range_deg = 20.0;  // max - min board tilt over the camera's views
  int min_global_sets = 3;           // rig.yaml quality.min_global_sets, every camera found
};

struct CameraCoverage {
  std::string camera;
  cv::Mat heat;  // CV_32S grid_rows x grid_cols: corners per cell over every found view
  cv::Size image_size;
  int global_views = 0;     // global sets in which this camera found the board
  int intrinsic_views = 0;  // its intrinsic sets with the board found
  double intrinsic_cell_fraction = 0;
  double tilt_min_deg = 0;
  double tilt_max_deg = 0;
  double tilt_std_deg = 0;
  bool ready = false;
  std::vector<std::string> missing;  // what keeps it from ready, for the operator
};

struct RigCoverage {
  std::vector<CameraCoverage> cameras;  // in the order asked for
  int complete_global_sets = 0;         // every camera found the board
  bool ready = false;
  std::vector<std::string> missing;
};

RigCoverage compute_coverage(const std::vector<std::string>& cameras, const std::map<int, SetAnalysis>& sets,
                             const CoverageThresholds& t);

}  // namespace rigcal::app
