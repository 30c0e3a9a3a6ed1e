// What detect_board's corners get wrong when the image holds no noise at all: views rendered
// without sensor noise (8-bit, edges integrated on 32x32 sub-pixels, optics blur 0.7 px) of a
// 14x13 board at 2592x2048, per square size and board tilt. The error left is the detector's own
// (pixel-grid phase, 8-bit steps, the window's view of the neighbouring squares under
// perspective), and it is deterministic: the same pose gives the same error in every session.
// Printed per cell, RMS over corners of:
//   - the error against the truth;
//   - the part a shift of the whole view explains, and the part a per-view affine field explains (what
//   calib/solve/view_error_field.h models as
//     tau), and what is left after it and after a per-view quadratic field: what is left is
//     error that varies from corner to corner, the part that averages out like noise;
//   - and, signed, the mean over views of each view's shift towards the side where its squares
//     are larger: a bias that the same tilt repeats in every view, which no number of views
//     averages out (negative: towards the far side).
// Where the whole error is about the sessions' per-corner noise (0.014 px on quarter-size
// renders), the calibration's sigma, which treats it as independent noise, cannot be honest
// (docs/method.md, "Pixel errors beyond independent noise").
//
//   detector_bias_bench [--views N]

#include <Eigen/Dense>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "rigcal/calib/detect/board_detector.h"
#include "support/checkerboard_render.h"

namespace {

struct FieldFit {
  double total = 0, shift = 0, affine = 0, after_affine = 0, after_quadratic = 0;  // sums of squares
  int corners = 0;
  double toward_near = 0;  // sum over views of the view's mean error along the direction its squares grow
  int views = 0;
};

// The image direction in which the view's squares grow (towards the near side of a tilted board):
// the spacing of neighbouring corners along rows, regressed on their position.
Eigen::Vector2d growth_direction(const std::vector<cv::Point2f>& truth, int cols, int rows) {
  Eigen::Vector2d centre(0, 0), slope(0, 0);
  std::vector<std::pair<Eigen::Vector2d, double>> samples;
  for (int j = 0; j < rows; ++j)
    for (int i = 0; i + 1 < cols; ++i) {
      const cv::Point2f a = truth[static_cast<std::size_t>(j * cols + i)],
                        b = truth[static_cast<std::size_t>(j * cols + i + 1)];
      samples.emplace_back(Eigen::Vector2d(a.x + b.x, a.y + b.y) / 2, cv::norm(b - a));
      centre += samples.back().first;
    }
  centre /= static_cast<double>(samples.size());
  for (const auto& [p, spacing] : samples) slope += (p - centre) * spacing;
  return slope.norm() > 0 ? Eigen::Vector2d(slope.normalized()) : Eigen::Vector2d(0, 0);
}

// Least-squares fit of each error component to the basis columns; returns the residual's sum of
// squares.
double residual_after(const Eigen::MatrixXd& basis, const Eigen::MatrixXd& error) {
  const Eigen::MatrixXd coeff = basis.colPivHouseholderQr().solve(error);
  return (error - basis * coeff).squaredNorm();
}

void add_view(const std::vector<cv::Point2f>& found, const std::vector<cv::Point2f>& truth, int cols,
              int rows, FieldFit* fit) {
  const int n = static_cast<int>(truth.size());
  Eigen::Vector2d centre(0, 0);
  for (const cv::Point2f& p : truth) centre += Eigen::Vector2d(p.x, p.y);
  centre /= n;
  double radius = 0;
  for (const cv::Point2f& p : truth) radius += (Eigen::Vector2d(p.x, p.y) - centre).squaredNorm();
  radius = std::sqrt(radius / n);
  Eigen::MatrixXd error(n, 2), quadratic(n, 6);
  for (int k = 0; k < n; ++k) {
    const cv::Point2f e = found[static_cast<std::size_t>(k)] - truth[static_cast<std::size_t>(k)];
    error.row(k) << e.x, e.y;
    const double x = (truth[static_cast<std::size_t>(k)].x - centre.x()) / radius;
    const double y = (truth[static_cast<std::size_t>(k)].y - centre.y()) / radius;
    quadratic.row(k) << 1, x, y, x * x, x * y, y * y;
  }
  const double total = error.squaredNorm();
  const double after_affine = residual_after(quadratic.leftCols(3), error);
  fit->total += total;
  fit->shift += total - residual_after(quadratic.leftCols(1), error);
  fit->affine += total - after_affine;
  fit->after_affine += after_affine;
  fit->after_quadratic += residual_after(quadratic, error);
  fit->corners += n;
  const Eigen::Vector2d mean = error.colwise().mean().transpose();
  fit->toward_near += mean.dot(growth_direction(truth, cols, rows));
  ++fit->views;
}

}  // namespace

int main(int argc, char** argv) {
  int views = 8;
  for (int k = 1; k + 1 < argc; ++k)
    if (std::strcmp(argv[k], "--views") == 0) views = std::atoi(argv[k + 1]);
  constexpr double kFocal = 2600, kSquareMm = 20;
  std::printf("detect_board on noise-free renders, 14x13 board, 2592x2048, %d views per cell\n", views);
  std::printf(
      "| square px | tilt deg | found | RMS error px | shift px | affine field px | after affine px | after "
      "quadratic px | shift towards the near side px |\n|---|---|---|---|---|---|---|---|---|\n");
  for (double square : {8.0, 12.0, 16.0, 24.0, 40.0, 80.0})
    for (double tilt : {0.0, 20.0, 40.0}) {
      FieldFit fit;
      int found = 0;
      for (int v = 0; v < views; ++v) {
        rigcal::test::ViewSpec s;
        s.cols = 14;
        s.rows = 13;
        s.square = kSquareMm;
        s.size = cv::Size(2592, 2048);
        s.focal_px = kFocal;
        s.distance = kFocal * kSquareMm / square;
        const double azimuth = 2 * M_PI * v / views;
        s.turn_deg = 11.0 * v;
        s.tilt_x_deg = tilt * std::cos(azimuth);
        s.tilt_y_deg = tilt * std::sin(azimuth);
        s.offset_px = cv::Point2d(37.3 * (v % 3 - 1), 23.9 * (v % 2));
        s.blur_sigma_px = 0.7;
        s.noise_sigma = 0;
        s.supersample = 32;
        const rigcal::test::RenderedView r = rigcal::test::render_view(s);
        rigcal::DetectorOptions o;
        o.cols = s.cols;
        o.rows = s.rows;
        o.min_area_fraction = 0;
        const rigcal::BoardDetection d = rigcal::detect_board(rigcal::test::to_mono8(r.image), o);
        if (!d.found) continue;
        ++found;
        add_view(d.corners, r.truth, s.cols, s.rows, &fit);
      }
      const double n = std::max(fit.corners, 1);
      std::printf("| %.0f | %.0f | %d of %d | %.4f | %.4f | %.4f | %.4f | %.4f | %+.4f |\n", square, tilt,
                  found, views, std::sqrt(fit.total / n), std::sqrt(fit.shift / n), std::sqrt(fit.affine / n),
                  std::sqrt(fit.after_affine / n), std::sqrt(fit.after_quadratic / n),
                  fit.toward_near / std::max(fit.views, 1));
    }
  return 0;
}
