#include "rigcal/calib/pipeline/plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <opencv2/imgproc.hpp>

namespace rigcal {

namespace {

const cv::Scalar kInk(40, 40, 40);
const cv::Scalar kGrid(225, 225, 225);
const cv::Scalar kBlue(200, 110, 30);
const cv::Scalar kRed(40, 40, 210);

void text(cv::Mat& img, const std::string& s, cv::Point at, double scale = 0.45,
          const cv::Scalar& color = kInk) {
  cv::putText(img, s, at, cv::FONT_HERSHEY_SIMPLEX, scale, color, 1, cv::LINE_AA);
}

std::string tick_label(double v) {
  char buf[32];
  if (v != 0 && (std::abs(v) >= 1e4 || std::abs(v) < 1e-2)) {
    std::snprintf(buf, sizeof buf, "%.1e", v);
  } else {
    std::snprintf(buf, sizeof buf, "%.3g", v);
  }
  return buf;
}

// A "nice" tick step giving about n ticks over span.
double tick_step(double span, int n) {
  const double raw = span / n;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    if (raw <= m * mag) return m * mag;
  }
  return 10 * mag;
}

}  // namespace

cv::Point2d PlotFrame::to_pixel(double x, double y) const {
  const double fx = (x - x0) / (x1 - x0);
  const double fy = (y - y0) / (y1 - y0);
  const double py = y_down ? area.y + fy * area.height : area.y + (1 - fy) * area.height;
  return {area.x + fx * area.width, py};
}

PlotFrame make_plot(int width, int height, double x0, double x1, double y0, double y1,
                    const std::string& title, const std::string& x_label, const std::string& y_label,
                    bool y_down) {
  PlotFrame f;
  f.canvas = cv::Mat(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
  f.area = cv::Rect(64, 34, width - 84, height - 84);
  f.x0 = x0;
  f.x1 = x1 > x0 ? x1 : x0 + 1;
  f.y0 = y0;
  f.y1 = y1 > y0 ? y1 : y0 + 1;
  f.y_down = y_down;
  const double xs = tick_step(f.x1 - f.x0, 6);
  for (double x = std::ceil(f.x0 / xs) * xs; x <= f.x1 + 1e-9 * xs; x += xs) {
    const cv::Point2d p = f.to_pixel(x, f.y0);
    cv::line(f.canvas, {int(p.x), f.area.y}, {int(p.x), f.area.y + f.area.height}, kGrid, 1);
    text(f.canvas, tick_label(std::abs(x) < 1e-12 * xs ? 0 : x),
         {int(p.x) - 14, f.area.y + f.area.height + 18}, 0.4);
  }
  const double ys = tick_step(f.y1 - f.y0, 6);
  for (double y = std::ceil(f.y0 / ys) * ys; y <= f.y1 + 1e-9 * ys; y += ys) {
    const cv::Point2d p = f.to_pixel(f.x0, y);
    cv::line(f.canvas, {f.area.x, int(p.y)}, {f.area.x + f.area.width, int(p.y)}, kGrid, 1);
    text(f.canvas, tick_label(std::abs(y) < 1e-12 * ys ? 0 : y), {4, int(p.y) + 4}, 0.4);
  }
  cv::rectangle(f.canvas, f.area, kInk, 1);
  text(f.canvas, title, {f.area.x, 22}, 0.55);
  text(f.canvas, x_label, {f.area.x + f.area.width / 2 - 40, height - 12});
  text(f.canvas, y_label, {4, 22 + 0}, 0.4);
  return f;
}

cv::Mat plot_residual_scatter(const std::vector<Eigen::Vector2d>& residuals, const std::string& title,
                              double limit_px) {
  const double lim = limit_px > 0 ? limit_px : 1.0;
  PlotFrame f = make_plot(480, 480, -lim, lim, -lim, lim, title, "du [px]", "dv [px]", true);
  double sum2 = 0;
  for (const Eigen::Vector2d& r : residuals) {
    sum2 += r.squaredNorm();
    const double x = std::clamp(r(0), -lim, lim), y = std::clamp(r(1), -lim, lim);
    cv::circle(f.canvas, f.to_pixel(x, y), 1, kBlue, -1, cv::LINE_AA);
  }
  if (!residuals.empty()) {
    const double rms = std::sqrt(sum2 / residuals.size());
    const cv::Point2d c = f.to_pixel(0, 0);
    const double radius = f.to_pixel(rms, 0).x - c.x;
    cv::circle(f.canvas, c, std::max(1, int(radius)), kRed, 1, cv::LINE_AA);
    text(f.canvas, "RMS " + tick_label(rms) + " px (red circle), N=" + std::to_string(residuals.size()),
         {f.area.x + 6, f.area.y + 16}, 0.42, kRed);
  }
  return f.canvas;
}

cv::Mat plot_histogram(const std::vector<double>& values, int bins, double max_value,
                       const std::string& title, const std::string& x_label) {
  bins = std::max(bins, 1);
  const double top = max_value > 0 ? max_value : 1.0;
  std::vector<int> counts(bins, 0);
  for (double v : values) {
    const int b = std::clamp(static_cast<int>(v / top * bins), 0, bins - 1);
    ++counts[b];
  }
  const int peak = std::max(1, *std::max_element(counts.begin(), counts.end()));
  PlotFrame f = make_plot(480, 320, 0, top, 0, peak * 1.1, title, x_label, "count");
  for (int b = 0; b < bins; ++b) {
    const cv::Point2d lo = f.to_pixel(top * b / bins, 0);
    const cv::Point2d hi = f.to_pixel(top * (b + 1) / bins, counts[b]);
    cv::rectangle(f.canvas, cv::Point(int(lo.x) + 1, int(hi.y)), cv::Point(int(hi.x) - 1, int(lo.y)), kBlue,
                  -1);
  }
  return f.canvas;
}

cv::Mat plot_residual_vectors(const std::vector<Eigen::Vector2d>& pixels,
                              const std::vector<Eigen::Vector2d>& residuals, int image_width,
                              int image_height, double scale, const std::string& title) {
  const int w = 640;
  const int h =
      std::max(200, int(std::lround(84 + (w - 84) * double(image_height) / std::max(image_width, 1))));
  PlotFrame f = make_plot(w, h, 0, image_width, 0, image_height, title, "u [px]", "v [px]", true);
  for (size_t k = 0; k < pixels.size() && k < residuals.size(); ++k) {
    const cv::Point2d a = f.to_pixel(pixels[k](0), pixels[k](1));
    const cv::Point2d b =
        f.to_pixel(pixels[k](0) + scale * residuals[k](0), pixels[k](1) + scale * residuals[k](1));
    cv::line(f.canvas, a, b, kBlue, 1, cv::LINE_AA);
  }
  return f.canvas;
}

Eigen::MatrixXd coverage_counts(const std::vector<Eigen::Vector2d>& pixels, int image_width, int image_height,
                                int cells_x, int cells_y) {
  Eigen::MatrixXd counts = Eigen::MatrixXd::Zero(std::max(cells_y, 1), std::max(cells_x, 1));
  for (const Eigen::Vector2d& p : pixels) {
    const int cx = std::clamp(int(p(0) / image_width * counts.cols()), 0, int(counts.cols()) - 1);
    const int cy = std::clamp(int(p(1) / image_height * counts.rows()), 0, int(counts.rows()) - 1);
    counts(cy, cx) += 1;
  }
  return counts;
}

cv::Mat plot_coverage(const std::vector<Eigen::Vector2d>& pixels, int image_width, int image_height,
                      int cells_x, int cells_y, const std::string& title) {
  cells_x = std::max(cells_x, 1);
  cells_y = std::max(cells_y, 1);
  const Eigen::MatrixXd cell_counts = coverage_counts(pixels, image_width, image_height, cells_x, cells_y);
  cv::Mat counts(cells_y, cells_x, CV_32F);
  for (int y = 0; y < cells_y; ++y)
    for (int x = 0; x < cells_x; ++x) counts.at<float>(y, x) = static_cast<float>(cell_counts(y, x));
  double peak = 0;
  cv::minMaxLoc(counts, nullptr, &peak);
  int empty = 0;
  for (int y = 0; y < cells_y; ++y)
    for (int x = 0; x < cells_x; ++x) empty += counts.at<float>(y, x) == 0;
  const int w = 640;
  const int h =
      std::max(200, int(std::lround(84 + (w - 84) * double(image_height) / std::max(image_width, 1))));
  PlotFrame f = make_plot(w, h, 0, image_width, 0, image_height, title, "u [px]", "v [px]", true);
  cv::Mat gray;
  counts.convertTo(gray, CV_8U, peak > 0 ? 255.0 / peak : 0);
  cv::Mat colored;
  cv::applyColorMap(gray, colored, cv::COLORMAP_VIRIDIS);
  for (int y = 0; y < cells_y; ++y) {
    for (int x = 0; x < cells_x; ++x) {
      const cv::Point2d a = f.to_pixel(double(x) * image_width / cells_x, double(y) * image_height / cells_y);
      const cv::Point2d b =
          f.to_pixel(double(x + 1) * image_width / cells_x, double(y + 1) * image_height / cells_y);
      const cv::Vec3b c = colored.at<cv::Vec3b>(y, x);
      const cv::Scalar fill =
          counts.at<float>(y, x) == 0 ? cv::Scalar(255, 255, 255) : cv::Scalar(c[0], c[1], c[2]);
      cv::rectangle(f.canvas, cv::Point(int(a.x), int(a.y)), cv::Point(int(b.x), int(b.y)), fill, -1);
    }
  }
  cv::rectangle(f.canvas, f.area, kInk, 1);
  text(f.canvas, std::to_string(empty) + " of " + std::to_string(cells_x * cells_y) + " cells empty (white)",
       {f.area.x + 6, f.area.y + f.area.height - 8}, 0.42, kRed);
  return f.canvas;
}

cv::Mat plot_ratios(const std::vector<std::string>& labels, const std::vector<RatioSeries>& series,
                    double band_lo, double band_hi, const std::string& title, const std::string& y_label) {
  double top = std::max({band_hi, 1.0});
  for (const RatioSeries& r : series) {
    for (double v : r.values) {
      if (std::isfinite(v)) top = std::max(top, v);
    }
  }
  const int n = std::max<int>(1, static_cast<int>(labels.size()));
  const int width = std::max(360, 80 * n + 120);
  PlotFrame f = make_plot(width, 360, -0.5, n - 0.5, 0, 1.15 * top, title, "", y_label);
  // The band, drawn over the grid but under the dots.
  cv::Mat band = f.canvas.clone();
  const cv::Point2d lo = f.to_pixel(-0.5, band_lo), hi = f.to_pixel(n - 0.5, band_hi);
  cv::rectangle(band, cv::Point(int(lo.x) + 1, int(hi.y)), cv::Point(int(hi.x) - 1, int(lo.y)),
                cv::Scalar(200, 235, 200), -1);
  cv::addWeighted(band, 0.6, f.canvas, 0.4, 0, f.canvas);
  cv::line(f.canvas, f.to_pixel(-0.5, 1), f.to_pixel(n - 0.5, 1), kInk, 1, cv::LINE_AA);
  const cv::Scalar colours[] = {kBlue, kRed, cv::Scalar(40, 140, 40)};
  for (std::size_t s = 0; s < series.size(); ++s) {
    const cv::Scalar& c = colours[s % 3];
    const double offset = series.size() > 1 ? (static_cast<double>(s) / (series.size() - 1) - 0.5) * 0.3 : 0;
    for (std::size_t i = 0; i < series[s].values.size() && i < labels.size(); ++i) {
      const double v = series[s].values[i];
      if (!std::isfinite(v)) continue;
      cv::circle(f.canvas, f.to_pixel(static_cast<double>(i) + offset, std::min(v, 1.15 * top)), 5, c, -1,
                 cv::LINE_AA);
    }
    text(f.canvas, series[s].name, {f.area.x + 6, f.area.y + 16 + 16 * static_cast<int>(s)}, 0.42, c);
  }
  for (std::size_t i = 0; i < labels.size(); ++i) {
    const cv::Point2d p = f.to_pixel(static_cast<double>(i), 0);
    text(f.canvas, labels[i],
         {int(p.x) - 4 * static_cast<int>(labels[i].size()), f.area.y + f.area.height + 34}, 0.42);
  }
  return f.canvas;
}

cv::Mat plot_heatmap(const Eigen::MatrixXd& values, double x0, double x1, double y0, double y1,
                     const std::string& title, const std::string& x_label, const std::string& y_label,
                     const std::string& unit, bool y_down) {
  double peak = 0, low = std::numeric_limits<double>::infinity();
  for (Eigen::Index i = 0; i < values.size(); ++i) {
    if (std::isfinite(values.data()[i])) {
      peak = std::max(peak, values.data()[i]);
      low = std::min(low, values.data()[i]);
    }
  }
  const int w = 420;
  const int h = std::max(200, int(std::lround(84 + (w - 84) * (y1 - y0) / std::max(x1 - x0, 1e-9))));
  PlotFrame f = make_plot(w, std::min(h, 640), x0, x1, y0, y1, title, x_label, y_label, y_down);
  const int rows = static_cast<int>(values.rows()), cols = static_cast<int>(values.cols());
  // The colour map once, as a table of its 256 levels: applyColorMap builds the map at each call,
  // which per cell made the report's uncertainty maps take seconds.
  cv::Mat levels(1, 256, CV_8U), colours;
  for (int k = 0; k < 256; ++k) levels.at<unsigned char>(0, k) = static_cast<unsigned char>(k);
  cv::applyColorMap(levels, colours, cv::COLORMAP_VIRIDIS);
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      const double v = values(r, c);
      cv::Scalar fill(255, 255, 255);
      if (std::isfinite(v)) {
        const cv::Vec3b col =
            colours.at<cv::Vec3b>(0, peak > 0 ? static_cast<int>(std::lround(255 * v / peak)) : 0);
        fill = cv::Scalar(col[0], col[1], col[2]);
      }
      const cv::Point2d a = f.to_pixel(x0 + (x1 - x0) * c / cols, y0 + (y1 - y0) * r / rows);
      const cv::Point2d b = f.to_pixel(x0 + (x1 - x0) * (c + 1) / cols, y0 + (y1 - y0) * (r + 1) / rows);
      cv::rectangle(f.canvas, cv::Point(int(a.x), int(a.y)), cv::Point(int(b.x), int(b.y)), fill, -1);
    }
  }
  cv::rectangle(f.canvas, f.area, kInk, 1);
  const std::string range = std::isfinite(low) ? tick_label(low) + " to " + tick_label(peak) + " " + unit
                                               : std::string("nothing seen");
  text(f.canvas, range, {f.area.x + 6, f.area.y + f.area.height - 8}, 0.42, kRed);
  return f.canvas;
}

cv::Mat plot_lines(const std::vector<LineSeries>& series, const std::string& title,
                   const std::string& x_label, const std::string& y_label) {
  double x_max = 0, y_max = 0;
  for (const LineSeries& l : series) {
    for (double x : l.x) x_max = std::max(x_max, x);
    for (double y : l.y) y_max = std::max(y_max, y);
  }
  PlotFrame f = make_plot(640, 360, 0, x_max > 0 ? 1.05 * x_max : 1, 0, y_max > 0 ? 1.15 * y_max : 1, title,
                          x_label, y_label);
  const cv::Scalar colours[] = {kBlue, kRed, cv::Scalar(40, 140, 40)};
  for (std::size_t s = 0; s < series.size(); ++s) {
    const cv::Scalar& c = colours[(s / 2) % 3];
    const LineSeries& l = series[s];
    for (std::size_t i = 0; i + 1 < l.x.size() && i + 1 < l.y.size(); ++i) {
      const cv::Point2d a = f.to_pixel(l.x[i], l.y[i]), b = f.to_pixel(l.x[i + 1], l.y[i + 1]);
      if (!l.dashed) {
        cv::line(f.canvas, a, b, c, 2, cv::LINE_AA);
        continue;
      }
      const int dashes = std::max(1, static_cast<int>(cv::norm(b - a) / 8));
      for (int d = 0; d < dashes; d += 2) {
        cv::line(f.canvas, a + (b - a) * (double(d) / dashes), a + (b - a) * (double(d + 1) / dashes), c, 2,
                 cv::LINE_AA);
      }
    }
    for (std::size_t i = 0; i < l.x.size() && i < l.y.size(); ++i) {
      cv::circle(f.canvas, f.to_pixel(l.x[i], l.y[i]), 3, c, -1, cv::LINE_AA);
    }
    text(f.canvas, l.name + (l.dashed ? " (dashed)" : ""),
         {f.area.x + 6, f.area.y + 16 + 16 * static_cast<int>(s)}, 0.42, c);
  }
  return f.canvas;
}

}  // namespace rigcal
