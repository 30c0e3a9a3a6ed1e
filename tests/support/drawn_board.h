#pragma once
// A fronto-parallel checkerboard drawn with OpenCV (colours as board_detector.h demands: square
// (a, b) black when a + b is even, one white square of margin, grey surround), for daemon tests
// that need frames in which the detector finds the board, and frames in which it cannot.

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace rigcal::test {

// Inner corner (0, 0) at (ox, oy), squares of sq pixels.
inline cv::Mat drawn_board(int width, int height, int cols, int rows, int ox, int oy, int sq) {
  cv::Mat img(height, width, CV_8UC1, cv::Scalar(128));
  cv::rectangle(img, cv::Point(ox - 2 * sq, oy - 2 * sq),
                cv::Point(ox + (cols + 1) * sq, oy + (rows + 1) * sq), cv::Scalar(255), cv::FILLED);
  for (int b = -1; b < rows; ++b) {
    for (int a = -1; a < cols; ++a) {
      if (((a + b) % 2 + 2) % 2 != 0) continue;
      cv::rectangle(img, cv::Point(ox + a * sq, oy + b * sq),
                    cv::Point(ox + (a + 1) * sq - 1, oy + (b + 1) * sq - 1), cv::Scalar(0), cv::FILLED);
    }
  }
  return img;
}

// No board at all: a smooth gradient.
inline cv::Mat blank_frame(int width, int height) {
  cv::Mat img(height, width, CV_8UC1);
  for (int y = 0; y < height; ++y) img.row(y).setTo(cv::Scalar(60 + 100 * y / height));
  return img;
}

}  // namespace rigcal::test
