#pragma once
// A test-side renderer of the print (pinhole, no lens distortion, no refraction) with exact
// ground truth: the detector tests and the benchmark use it independently of the simulator.
// Colours follow board_detector.h: square (a, b) is black when a + b is even; the board has one
// white square of margin, then a grey surround.

#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "rigcal/calib/formats/rig_config.h"

namespace rigcal::test {

struct ViewSpec {
  int cols = 9, rows = 6;
  double square = 30;  // mm
  cv::Size size{2592, 2048};
  double focal_px = 2600;
  double distance = 600;  // camera to board centre, mm
  Side side = Side::kFront;
  double turn_deg = 0;  // about the optical axis
  double tilt_x_deg = 0, tilt_y_deg = 0;
  cv::Point2d offset_px{0, 0};  // board centre's image position relative to the image centre
  double blur_sigma_px = 0;
  double noise_sigma = 0;  // grey levels (8-bit scale)
  std::uint64_t seed = 1;
  int supersample = 8;  // per axis, on pixels straddling an edge
};

struct RenderedView {
  cv::Mat image;                   // CV_32F, 0..255
  std::vector<cv::Point2f> truth;  // corners[id], image positions of (i s, j s, 0)
  cv::Matx33d H;                   // board (mm) -> image
};

RenderedView render_view(const ViewSpec& spec);

// A 9x6 board of 20 mm squares, 400 mm away and tilted 15 degrees, lightly blurred, in an
// 800x600 image: an easy view, for tests of what happens around a detection (cache, tool).
inline ViewSpec easy_9x6_view() {
  ViewSpec v;
  v.cols = 9;
  v.rows = 6;
  v.square = 20;
  v.size = cv::Size(800, 600);
  v.focal_px = 800;
  v.distance = 400;
  v.tilt_x_deg = 15;
  v.blur_sigma_px = 0.7;
  v.supersample = 4;
  return v;
}

cv::Mat to_mono8(const cv::Mat& image32f);
cv::Mat to_mono16(const cv::Mat& image32f, int bits);  // e.g. 12: values in [0, 4095]
cv::Mat to_bayer8(const cv::Mat& image32f,
                  const char* pattern);  // "RGGB", ...: grey print seen through colour gains

}  // namespace rigcal::test
