#pragma once
// The residuals of each view (one camera in one global set) at the solution, for the report's
// "Views, worst first": the operator opens the worst images first, as mrcal's --from-worst shows
// the worst board observations first.

#include <vector>

#include "rigcal/calib/pipeline/report.h"

namespace rigcal {

struct ViewResiduals {
  int set = 0;
  int camera = 0;         // index into CalibrationResult::cameras
  double rms_px = 0;      // over the corners the outlier test kept
  int count = 0;          // corners kept
  int outliers = 0;       // corners removed
  int worst_corner = -1;  // the kept corner of the largest residual (-1: none kept)
  double worst_px = 0;    // the norm of its residual
};

// Every view of `samples`, the largest RMS first (ties by set, then camera).
std::vector<ViewResiduals> views_worst_first(const std::vector<ResidualSample>& samples);

}  // namespace rigcal
