#include "rigcal/calib/detect/board_size_count.h"

#include <algorithm>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "rigcal/calib/detect/board_locator.h"

namespace rigcal {
namespace {

constexpr int kMinSide = 3;
// The sector-based detector works best on squares of about this size (board_locator.h).
constexpr double kTargetSquarePx = 24;
constexpr int kMaxLongSide = 1280;  // without a lattice to go by: the frame reduced to this

std::optional<cv::Size> count(const cv::Mat& gray) {
  cv::Mat image = gray;
  const std::vector<BoardRegion> regions = find_board_regions(gray, kMinSide * kMinSide, 1);
  double scale = std::min(1.0, static_cast<double>(kMaxLongSide) / std::max(gray.cols, gray.rows));
  if (!regions.empty()) {
    // The lattice may miss the board's outer junctions (glare, blur at its edge): two squares more
    // on every side.
    const BoardRegion& r = regions[0];
    const int grow = static_cast<int>(std::ceil(2 * r.square_px));
    const cv::Rect box(r.box.x - grow, r.box.y - grow, r.box.width + 2 * grow, r.box.height + 2 * grow);
    image = gray(box & cv::Rect(0, 0, gray.cols, gray.rows));
    scale = std::clamp(kTargetSquarePx / r.square_px, 0.25, 4.0);
  }
  cv::Mat scaled;
  cv::resize(image, scaled, cv::Size(), scale, scale, scale < 1 ? cv::INTER_AREA : cv::INTER_LINEAR);
  // A white border of a square keeps the outer corners detectable when the crop is tight.
  cv::copyMakeBorder(scaled, scaled, 16, 16, 16, 16, cv::BORDER_REPLICATE);
  std::vector<cv::Point2f> corners;
  cv::Mat meta;
  if (!cv::findChessboardCornersSB(scaled, cv::Size(kMinSide, kMinSide), corners,
                                   cv::CALIB_CB_LARGER | cv::CALIB_CB_EXHAUSTIVE, meta)) {
    return std::nullopt;
  }
  // The sector detector may take in a row of the surround beside a board with a thin margin: the
  // largest size at most one corner short of its count on either side that the grid locator
  // confirms on the frame itself.
  const int cols = std::max(meta.cols, meta.rows), rows = std::min(meta.cols, meta.rows);
  for (int dc = 0; dc <= 1; ++dc) {
    for (int dr = 0; dr <= 1; ++dr) {
      const cv::Size size(cols - dc, rows - dr);
      if (std::min(size.width, size.height) < kMinSide) continue;
      std::vector<cv::Point2f> grid;
      std::string method;
      if (locate_board_grid(gray, size, &grid, &method)) {
        return cv::Size(std::max(size.width, size.height), std::min(size.width, size.height));
      }
    }
  }
  return std::nullopt;
}

}  // namespace

std::optional<cv::Size> count_board_corners(const cv::Mat& gray) {
  try {
    return count(gray);
  } catch (const cv::Exception&) {
    return std::nullopt;  // OpenCV refusing an odd image is no count, never a crash
  }
}

}  // namespace rigcal
