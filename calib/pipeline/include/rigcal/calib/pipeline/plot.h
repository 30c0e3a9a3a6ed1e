#pragma once
// Small raster plots for the report, drawn with OpenCV so the report needs nothing beyond the
// libraries rigcal already links: axes with ticks, scatter, histogram, vector field, heat map.

#include <Eigen/Core>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace rigcal {

// A plot area: data range [x0, x1] x [y0, y1] drawn into a canvas with margins for labels.
struct PlotFrame {
  cv::Mat canvas;  // CV_8UC3, white
  cv::Rect area;   // where data goes
  double x0 = 0, x1 = 1, y0 = 0, y1 = 1;
  bool y_down = false;  // image coordinates: y grows downwards

  cv::Point2d to_pixel(double x, double y) const;
};

// Canvas of width x height with labelled axes over the given data range.
PlotFrame make_plot(int width, int height, double x0, double x1, double y0, double y1,
                    const std::string& title, const std::string& x_label, const std::string& y_label,
                    bool y_down = false);

// Residual scatter (du, dv) in pixels, symmetric range, with the RMS circle.
cv::Mat plot_residual_scatter(const std::vector<Eigen::Vector2d>& residuals, const std::string& title,
                              double limit_px);

// Histogram of values over [0, max_value] with `bins` bins.
cv::Mat plot_histogram(const std::vector<double>& values, int bins, double max_value,
                       const std::string& title, const std::string& x_label);

// Residual vectors drawn at their image positions, magnified by `scale`.
cv::Mat plot_residual_vectors(const std::vector<Eigen::Vector2d>& pixels,
                              const std::vector<Eigen::Vector2d>& residuals, int image_width,
                              int image_height, double scale, const std::string& title);

// How many of `pixels` fell in each of cells_x x cells_y cells of the image: counts(row, col), row 0
// at the image's top.
Eigen::MatrixXd coverage_counts(const std::vector<Eigen::Vector2d>& pixels, int image_width, int image_height,
                                int cells_x, int cells_y);

// Heat map of how many corners fell in each of cells_x x cells_y cells of the image.
cv::Mat plot_coverage(const std::vector<Eigen::Vector2d>& pixels, int image_width, int image_height,
                      int cells_x, int cells_y, const std::string& title);

// One series of a ratio plot: a value per label (NaN: none for that label).
struct RatioSeries {
  std::string name;
  std::vector<double> values;
};

// Ratios per label (e.g. per camera) as dots, one colour per series (at most 3), with the band
// [band_lo, band_hi] shaded (where the ratio lies when all is well) and a line at 1.
cv::Mat plot_ratios(const std::vector<std::string>& labels, const std::vector<RatioSeries>& series,
                    double band_lo, double band_hi, const std::string& title, const std::string& y_label);

// A heat map of values(row, col) over [x0, x1] x [y0, y1] (row 0 at y0), viridis from 0 to the
// largest value, NaN cells white, the range printed with `unit`.
cv::Mat plot_heatmap(const Eigen::MatrixXd& values, double x0, double x1, double y0, double y1,
                     const std::string& title, const std::string& x_label, const std::string& y_label,
                     const std::string& unit, bool y_down);

// One line of a line plot: y over x, drawn solid or dashed.
struct LineSeries {
  std::string name;
  std::vector<double> x;
  std::vector<double> y;
  bool dashed = false;
};

// Lines from y = 0 up, one colour per pair of series (a measured one and its prediction share
// a colour, the prediction dashed), at most 3 colours.
cv::Mat plot_lines(const std::vector<LineSeries>& series, const std::string& title,
                   const std::string& x_label, const std::string& y_label);

}  // namespace rigcal
