#include "rigcal/calib/detect/board_size_count.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "support/checkerboard_render.h"

namespace rigcal {
namespace {

// Real images (Debian opencv-doc): Bouguet's board has 9 x 6 inner corners. The count is a hint for
// an error message, so it must never exceed the board (a sub-grid is the worst it may say), and
// most of the time it must be the board's.
TEST(BoardSizeCount, BouguetsImagesShowANineBySixBoardOrLess) {
  const std::string dir = "/usr/share/doc/opencv-doc/examples/data";
  if (!std::filesystem::exists(dir + "/left01.jpg")) GTEST_SKIP() << "opencv-doc is not installed";
  int images = 0, exact = 0;
  for (const char* side : {"left", "right"}) {
    for (int k = 1; k <= 14; ++k) {
      char name[32];
      std::snprintf(name, sizeof name, "%s%02d.jpg", side, k);
      const cv::Mat gray = cv::imread(dir + "/" + name, cv::IMREAD_GRAYSCALE);
      if (gray.empty()) continue;
      ++images;
      const std::optional<cv::Size> size = count_board_corners(gray);
      if (!size) continue;
      EXPECT_LE(size->width, 9) << name;
      EXPECT_LE(size->height, 6) << name;
      exact += *size == cv::Size(9, 6);
    }
  }
  std::printf("Bouguet: %d of %d images counted 9x6\n", exact, images);
  ASSERT_GE(images, 20);
  EXPECT_GE(exact, images / 2);
}

// Rendered boards of other sizes, turned and tilted, are counted as they were drawn.
TEST(BoardSizeCount, RenderedBoardsAreCountedAsDrawn) {
  struct Case {
    int cols, rows;
    double turn, tilt;
  };
  for (const Case& c : {Case{14, 13, 10, 20}, Case{11, 8, -25, 15}, Case{7, 4, 5, -30}}) {
    test::ViewSpec spec;
    spec.cols = c.cols;
    spec.rows = c.rows;
    spec.square = 12;
    spec.size = cv::Size(1296, 1024);
    spec.focal_px = 1300;
    spec.distance = 40.0 * std::max(c.cols, c.rows);
    spec.turn_deg = c.turn;
    spec.tilt_x_deg = c.tilt;
    spec.blur_sigma_px = 0.7;
    spec.noise_sigma = 2;
    const cv::Mat gray = test::to_mono8(test::render_view(spec).image);
    const std::optional<cv::Size> size = count_board_corners(gray);
    ASSERT_TRUE(size.has_value()) << c.cols << "x" << c.rows;
    EXPECT_EQ(*size, cv::Size(std::max(c.cols, c.rows), std::min(c.cols, c.rows)));
  }
}

TEST(BoardSizeCount, AnImageWithoutABoardHasNoCount) {
  cv::Mat gray(480, 640, CV_8UC1, cv::Scalar(128));
  cv::randn(gray, 128, 20);
  EXPECT_FALSE(count_board_corners(gray).has_value());
}

}  // namespace
}  // namespace rigcal
