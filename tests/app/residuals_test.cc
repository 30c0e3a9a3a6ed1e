// The results panel's residual summary against figures worked out by hand from the samples.
#include "rigcal/app/residuals.h"

#include <gtest/gtest.h>

#include <cmath>

namespace rigcal::app {
namespace {

ResidualSample sample(int set, int camera, double ex, double ey, bool outlier = false) {
  ResidualSample s;
  s.set_id = set;
  s.camera = camera;
  s.after = Eigen::Vector2d(ex, ey);
  s.outlier = outlier;
  return s;
}

TEST(ResidualsByCamera, GroupsPerCameraAndLeavesOutliersOut) {
  CalibrationResult cal;
  cal.cameras.resize(2);
  cal.cameras[0].name = "front";
  cal.cameras[1].name = "back";
  const std::vector<ResidualSample> samples{sample(1, 0, 3, 4),       sample(1, 0, 0, 0),
                                            sample(2, 0, 6, 8, true),  // |r| = 5, 0; outlier 10
                                            sample(2, 1, 1, 0),       sample(3, 1, 0, -1),  // |r| = 1, 1
                                            sample(4, 7, 1, 1)};  // unknown camera: ignored
  const ResidualSet r = residuals_by_camera(cal, samples);
  ASSERT_EQ(r.cameras.size(), 2u);
  EXPECT_EQ(r.cameras[0].camera, "front");
  EXPECT_EQ(r.cameras[0].residuals.size(), 2u);
  EXPECT_EQ(r.cameras[0].outliers, 1);
  EXPECT_NEAR(r.cameras[0].rms_px, std::sqrt((25.0 + 0.0) / 2), 1e-6);
  EXPECT_NEAR(r.cameras[0].max_px, 5.0, 1e-6);
  EXPECT_NEAR(r.cameras[1].rms_px, 1.0, 1e-6);
  EXPECT_EQ(r.cameras[1].outliers, 0);
  EXPECT_EQ(r.sets_used, 3);  // sets 1, 2, 3
}

TEST(ResidualHistogram, CountsNormsIntoEqualBins) {
  const std::vector<cv::Point2f> residuals{{0.1f, 0}, {0, 0.6f}, {0.3f, 0.4f}, {2.0f, 0}};
  const std::vector<float> h = residual_histogram(residuals, 2, 1.0f);  // bins [0, .5) and [.5, 1]
  ASSERT_EQ(h.size(), 2u);
  EXPECT_EQ(h[0], 1.0f);
  EXPECT_EQ(h[1], 3.0f);  // 0.6, 0.5 (on the edge) and 2.0 (clamped into the last bin)
}

}  // namespace
}  // namespace rigcal::app
