// The report's plots (plot.h) put the data where their axes say: each test reads the plot area's
// frame off the image (the ink rectangle), maps data to pixels with it and finds the markers
// drawn there.
#include "rigcal/calib/pipeline/plot.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>

namespace rigcal {
namespace {

const cv::Vec3b kInk(40, 40, 40);
const cv::Vec3b kWhite(255, 255, 255);

// The plot area as drawn: the rows and columns of its 1 px ink frame.
struct Frame {
  int left = -1, right = -1, top = -1, bottom = -1;
  // Data (x, y) over [x0, x1] x [y0, y1] to pixels; y grows downwards when y_down.
  cv::Point2d at(double x, double y, double x0, double x1, double y0, double y1, bool y_down) const {
    const double fx = (x - x0) / (x1 - x0), fy = (y - y0) / (y1 - y0);
    return {left + fx * (right - left), y_down ? top + fy * (bottom - top) : bottom - fy * (bottom - top)};
  }
};

int longest_ink_run(const cv::Mat& img, int fixed, bool along_row) {
  int best = 0, run = 0;
  const int n = along_row ? img.cols : img.rows;
  for (int k = 0; k < n; ++k) {
    const cv::Vec3b p = along_row ? img.at<cv::Vec3b>(fixed, k) : img.at<cv::Vec3b>(k, fixed);
    run = p == kInk ? run + 1 : 0;
    best = std::max(best, run);
  }
  return best;
}

// The frame: the outermost ink lines longer than a quarter of the image (data drawn over it may cut
// a side into pieces; labels are short).
Frame find_frame(const cv::Mat& img) {
  Frame f;
  for (int r = 0; r < img.rows; ++r) {
    if (longest_ink_run(img, r, true) > img.cols / 4) {
      if (f.top < 0) f.top = r;
      f.bottom = r;
    }
  }
  for (int c = 0; c < img.cols; ++c) {
    if (longest_ink_run(img, c, false) > img.rows / 4) {
      if (f.left < 0) f.left = c;
      f.right = c;
    }
  }
  return f;
}

// Pixels of the blue the plots draw data in (anti-aliased edges included), as a mask.
cv::Mat blue_mask(const cv::Mat& img) {
  cv::Mat mask(img.size(), CV_8U, cv::Scalar(0));
  for (int r = 0; r < img.rows; ++r) {
    for (int c = 0; c < img.cols; ++c) {
      const cv::Vec3b p = img.at<cv::Vec3b>(r, c);
      if (p[0] > p[2] + 60 && p[0] > p[1]) mask.at<uchar>(r, c) = 255;
    }
  }
  return mask;
}

struct Blob {
  cv::Point2d centre;
  cv::Rect box;
};

std::vector<Blob> blobs(const cv::Mat& mask) {
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(mask, labels, stats, centroids, 8);
  std::vector<Blob> out;
  for (int k = 1; k < n; ++k) {
    out.push_back({{centroids.at<double>(k, 0), centroids.at<double>(k, 1)},
                   {stats.at<int>(k, cv::CC_STAT_LEFT), stats.at<int>(k, cv::CC_STAT_TOP),
                    stats.at<int>(k, cv::CC_STAT_WIDTH), stats.at<int>(k, cv::CC_STAT_HEIGHT)}});
  }
  return out;
}

// Blobs inside the frame (markers on its edge reach a few pixels over it), away from its top-left
// corner where the legend is written.
std::vector<Blob> data_blobs(const cv::Mat& img, const Frame& f) {
  std::vector<Blob> out;
  for (const Blob& b : blobs(blue_mask(img))) {
    const bool inside = b.box.x >= f.left - 3 && b.box.x + b.box.width <= f.right + 4 &&
                        b.box.y >= f.top - 3 && b.box.y + b.box.height <= f.bottom + 4;
    const bool legend = b.box.x < f.left + 200 && b.box.y + b.box.height < f.top + 24;
    if (inside && !legend) out.push_back(b);
  }
  return out;
}

TEST(Plot, FrameAndGridLinesSitWhereTheTicksSay) {
  const PlotFrame p = make_plot(480, 320, 0, 10, -1, 1, "t", "x", "y");
  const Frame f = find_frame(p.canvas);
  ASSERT_GT(f.right - f.left, 300);
  ASSERT_GT(f.bottom - f.top, 200);
  // Ticks every 2 along x (0..10): grid lines at 2, 4, 6, 8 between the frame's sides.
  const int row = (f.top + f.bottom) / 2 + 3;
  std::vector<int> grid;
  for (int c = f.left + 1; c < f.right; ++c) {
    if (p.canvas.at<cv::Vec3b>(row, c) == cv::Vec3b(225, 225, 225)) grid.push_back(c);
  }
  ASSERT_EQ(grid.size(), 4u);
  for (int k = 0; k < 4; ++k) {
    EXPECT_NEAR(grid[k], f.at(2.0 * (k + 1), 0, 0, 10, -1, 1, false).x, 1.5) << k;
  }
  // to_pixel agrees with the frame as drawn.
  EXPECT_NEAR(p.to_pixel(0, -1).x, f.left, 1.5);
  EXPECT_NEAR(p.to_pixel(0, -1).y, f.bottom, 1.5);
  EXPECT_NEAR(p.to_pixel(10, 1).x, f.right, 1.5);
  EXPECT_NEAR(p.to_pixel(10, 1).y, f.top, 1.5);
}

TEST(Plot, ScatterDrawsOneMarkerPerResidualWhereTheAxesSay) {
  const std::vector<Eigen::Vector2d> residuals{{0.5, -0.25}, {-0.6, 0.7}, {0.1, 0.4}, {5, 0}};
  const cv::Mat img = plot_residual_scatter(residuals, "scatter", 1.0);
  const Frame f = find_frame(img);
  const std::vector<Blob> b = data_blobs(img, f);
  ASSERT_EQ(b.size(), residuals.size());
  for (const Eigen::Vector2d& r : residuals) {
    // Image convention (dv down); beyond the limit, on the frame's edge.
    const cv::Point2d want = f.at(std::clamp(r(0), -1.0, 1.0), r(1), -1, 1, -1, 1, true);
    double nearest = 1e9;
    for (const Blob& x : b) nearest = std::min(nearest, cv::norm(x.centre - want));
    EXPECT_LT(nearest, 1.5) << r.transpose();
  }
}

TEST(Plot, HistogramHasABarPerFilledBinAsHighAsItsCount) {
  // Bins of 0.1 over [0, 1]: three values in bin 0, one in bin 4, one in bin 9.
  const std::vector<double> values{0.05, 0.02, 0.08, 0.45, 0.95};
  const cv::Mat img = plot_histogram(values, 10, 1.0, "histogram", "px");
  const Frame f = find_frame(img);
  // An empty bin leaves a 1 px line under the frame's bottom edge; a bar rises above it.
  std::vector<Blob> bars;
  for (const Blob& b : data_blobs(img, f)) {
    if (b.box.y < f.bottom) bars.push_back(b);
  }
  ASSERT_EQ(bars.size(), 3u);
  std::sort(bars.begin(), bars.end(), [](const Blob& a, const Blob& b) { return a.centre.x < b.centre.x; });
  const int bins[] = {0, 4, 9};
  const int counts[] = {3, 1, 1};
  const double top = 3 * 1.1;  // the y axis runs to 1.1 x the highest count
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(bars[k].centre.x, f.at((bins[k] + 0.5) / 10, 0, 0, 1, 0, top, false).x, 1.5) << k;
    EXPECT_NEAR(bars[k].box.y, f.at(0, counts[k], 0, 1, 0, top, false).y, 1.5) << k;
    EXPECT_NEAR(bars[k].box.y + bars[k].box.height - 1, f.bottom, 1.5) << k;  // standing on the x axis
  }
}

TEST(Plot, ResidualVectorsStartAtTheirCornerAndPointAlongTheResidual) {
  const std::vector<Eigen::Vector2d> pixels{{100, 100}};
  const std::vector<Eigen::Vector2d> residuals{{2, 1}};
  const cv::Mat img = plot_residual_vectors(pixels, residuals, 640, 480, 50, "vectors");
  const Frame f = find_frame(img);
  const std::vector<Blob> b = data_blobs(img, f);
  ASSERT_EQ(b.size(), 1u);
  const cv::Point2d from = f.at(100, 100, 0, 640, 0, 480, true), to = f.at(200, 150, 0, 640, 0, 480, true);
  EXPECT_NEAR(b[0].box.x, from.x, 2);
  EXPECT_NEAR(b[0].box.y, from.y, 2);
  EXPECT_NEAR(b[0].box.x + b[0].box.width - 1, to.x, 2);
  EXPECT_NEAR(b[0].box.y + b[0].box.height - 1, to.y, 2);
}

TEST(Plot, CoverageFillsExactlyTheCellsWithCorners) {
  // 640 x 480 in 16 x 12 cells of 40 px: three corners in cell (0, 0), two in (7, 5), one in (15, 11).
  const std::vector<Eigen::Vector2d> pixels{{5, 5}, {20, 30}, {39, 1}, {290, 210}, {300, 230}, {630, 470}};
  const cv::Mat img = plot_coverage(pixels, 640, 480, 16, 12, "coverage");
  const Frame f = find_frame(img);
  auto cell_colour = [&](int cx, int cy) {
    // A quarter down the cell: clear of the count written along the bottom of the frame.
    const cv::Point2d p = f.at((cx + 0.5) * 40, (cy + 0.25) * 40, 0, 640, 0, 480, true);
    return img.at<cv::Vec3b>(static_cast<int>(p.y), static_cast<int>(p.x));
  };
  int filled = 0;
  for (int cy = 0; cy < 12; ++cy) {
    for (int cx = 0; cx < 16; ++cx) {
      const bool occupied = (cx == 0 && cy == 0) || (cx == 7 && cy == 5) || (cx == 15 && cy == 11);
      EXPECT_EQ(cell_colour(cx, cy) != kWhite, occupied) << cx << ", " << cy;
      filled += cell_colour(cx, cy) != kWhite;
    }
  }
  EXPECT_EQ(filled, 3);
  // The colour map is brighter for more corners.
  auto brightness = [](const cv::Vec3b& c) { return c[0] + c[1] + c[2]; };
  EXPECT_GT(brightness(cell_colour(0, 0)), brightness(cell_colour(7, 5)));
  EXPECT_GT(brightness(cell_colour(7, 5)), brightness(cell_colour(15, 11)));
}

TEST(Plot, RatiosDrawADotPerFiniteValueAtItsLabel) {
  const std::vector<std::string> labels{"a", "b", "c", "d"};
  const std::vector<RatioSeries> series{{"ratio", {0.9, std::nan(""), 1.6, 0.4}}};
  const cv::Mat img = plot_ratios(labels, series, 0.8, 1.2, "ratios", "ratio");
  const Frame f = find_frame(img);
  std::vector<Blob> dots = data_blobs(img, f);
  ASSERT_EQ(dots.size(), 3u);  // no dot for the NaN
  std::sort(dots.begin(), dots.end(), [](const Blob& a, const Blob& b) { return a.centre.x < b.centre.x; });
  const double top = 1.15 * 1.6;  // the y axis runs to 1.15 x the largest value
  const double at[] = {0, 2, 3}, value[] = {0.9, 1.6, 0.4};
  for (int k = 0; k < 3; ++k) {
    const cv::Point2d want = f.at(at[k], value[k], -0.5, 3.5, 0, top, false);
    EXPECT_NEAR(dots[k].centre.x, want.x, 1.5) << k;
    EXPECT_NEAR(dots[k].centre.y, want.y, 1.5) << k;
  }
}

}  // namespace
}  // namespace rigcal
