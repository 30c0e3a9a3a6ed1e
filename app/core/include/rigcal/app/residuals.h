#pragma once
// The results panel's view of a calibration's reprojection residuals: the pipeline's own
// per-corner residuals at the solution (the ones the report plots), grouped per camera, outliers
// left out as in the solve's statistics.

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "rigcal/calib/formats/calibration_file.h"
#include "rigcal/calib/pipeline/report.h"

namespace rigcal::app {

struct CameraResiduals {
  std::string camera;
  std::vector<cv::Point2f> residuals;  // observed - projected at the solution, px
  double rms_px = 0;
  double max_px = 0;
  int outliers = 0;
};

struct ResidualSet {
  std::vector<CameraResiduals> cameras;  // calibration order
  int sets_used = 0;
};

ResidualSet residuals_by_camera(const CalibrationResult& calibration,
                                const std::vector<ResidualSample>& samples);

// Counts of |residual| in `bins` equal bins over [0, max_px].
std::vector<float> residual_histogram(const std::vector<cv::Point2f>& residuals, int bins, float max_px);

}  // namespace rigcal::app
