#include "support/checkerboard_render.h"

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <random>
#include <string>

namespace rigcal::test {
namespace {

constexpr float kBlack = 25, kWhite = 225, kSurround = 120;

cv::Matx33d rot_x(double deg) {
  const double a = deg * CV_PI / 180, c = std::cos(a), s = std::sin(a);
  return {1, 0, 0, 0, c, -s, 0, s, c};
}
cv::Matx33d rot_y(double deg) {
  const double a = deg * CV_PI / 180, c = std::cos(a), s = std::sin(a);
  return {c, 0, s, 0, 1, 0, -s, 0, c};
}
cv::Matx33d rot_z(double deg) {
  const double a = deg * CV_PI / 180, c = std::cos(a), s = std::sin(a);
  return {c, -s, 0, s, c, 0, 0, 0, 1};
}

float print_value(const ViewSpec& v, double x, double y) {
  const double a = std::floor(x / v.square), b = std::floor(y / v.square);
  if (a >= -1 && a <= v.cols - 1 && b >= -1 && b <= v.rows - 1)
    return (static_cast<long>(a + b) % 2 == 0) ? kBlack : kWhite;
  if (a >= -2 && a <= v.cols && b >= -2 && b <= v.rows) return kWhite;
  return kSurround;
}

}  // namespace

RenderedView render_view(const ViewSpec& v) {
  // Camera looks along +z; a back camera is first turned half round y so it faces the print
  // from z > 0 and sees it mirrored.
  const cv::Matx33d flip = v.side == Side::kBack ? rot_y(180) : cv::Matx33d::eye();
  const cv::Matx33d R = rot_z(v.turn_deg) * rot_x(v.tilt_x_deg) * rot_y(v.tilt_y_deg) * flip;
  const cv::Vec3d centre((v.cols - 1) * v.square / 2, (v.rows - 1) * v.square / 2, 0);
  const cv::Vec3d t = cv::Vec3d(v.offset_px.x * v.distance / v.focal_px,
                                v.offset_px.y * v.distance / v.focal_px, v.distance) -
                      R * centre;
  const cv::Matx33d K(v.focal_px, 0, (v.size.width - 1) / 2.0, 0, v.focal_px, (v.size.height - 1) / 2.0, 0, 0,
                      1);
  // X_cam = R X + t with X = (x, y, 0): image ~ K [r1 r2 t] (x, y, 1).
  const cv::Matx33d M(R(0, 0), R(0, 1), t[0], R(1, 0), R(1, 1), t[1], R(2, 0), R(2, 1), t[2]);
  RenderedView out;
  out.H = K * M;
  const cv::Matx33d Hinv = out.H.inv();
  for (int j = 0; j < v.rows; ++j)
    for (int i = 0; i < v.cols; ++i) {
      const cv::Vec3d p = out.H * cv::Vec3d(i * v.square, j * v.square, 1);
      out.truth.emplace_back(static_cast<float>(p[0] / p[2]), static_cast<float>(p[1] / p[2]));
    }

  auto sample = [&](double u, double w) {
    const cv::Vec3d q = Hinv * cv::Vec3d(u, w, 1);
    if (q[2] <= 0) return kSurround;
    return print_value(v, q[0] / q[2], q[1] / q[2]);
  };
  // Pixel (u, w) covers [u-0.5, u+0.5] x [w-0.5, w+0.5]; its corners are sampled once, and only
  // pixels whose corners disagree are supersampled.
  const int W = v.size.width, Ht = v.size.height;
  cv::Mat corner_vals(Ht + 1, W + 1, CV_32F);
  for (int w = 0; w <= Ht; ++w)
    for (int u = 0; u <= W; ++u) corner_vals.at<float>(w, u) = sample(u - 0.5, w - 0.5);
  out.image.create(v.size, CV_32F);
  const int n = v.supersample;
  for (int w = 0; w < Ht; ++w)
    for (int u = 0; u < W; ++u) {
      const float c00 = corner_vals.at<float>(w, u), c01 = corner_vals.at<float>(w, u + 1);
      const float c10 = corner_vals.at<float>(w + 1, u), c11 = corner_vals.at<float>(w + 1, u + 1);
      if (c00 == c01 && c00 == c10 && c00 == c11) {
        out.image.at<float>(w, u) = c00;
        continue;
      }
      // A sheared n x n grid: n^2 distinct abscissae and ordinates, so an axis-aligned edge's
      // coverage is quantised to 1/n^2 of a pixel rather than 1/n (which would bias the truth).
      double sum = 0;
      for (int sy = 0; sy < n; ++sy)
        for (int sx = 0; sx < n; ++sx)
          sum += sample(u - 0.5 + (sx + (sy + 0.5) / n) / n, w - 0.5 + (sy + (sx + 0.5) / n) / n);
      out.image.at<float>(w, u) = static_cast<float>(sum / (n * n));
    }
  if (v.blur_sigma_px > 0) cv::GaussianBlur(out.image, out.image, cv::Size(), v.blur_sigma_px);
  if (v.noise_sigma > 0) {
    std::mt19937_64 rng(v.seed);
    std::normal_distribution<float> noise(0, static_cast<float>(v.noise_sigma));
    for (auto it = out.image.begin<float>(); it != out.image.end<float>(); ++it) *it += noise(rng);
  }
  return out;
}

cv::Mat to_mono8(const cv::Mat& image32f) {
  cv::Mat out;
  image32f.convertTo(out, CV_8U);
  return out;
}

cv::Mat to_mono16(const cv::Mat& image32f, int bits) {
  cv::Mat out;
  image32f.convertTo(out, CV_16U, ((1 << bits) - 1) / 255.0);
  return out;
}

cv::Mat to_bayer8(const cv::Mat& image32f, const char* pattern) {
  // Per-channel gains of a colour sensor under warm light; the pattern names the top-left 2x2.
  const std::string p(pattern);
  auto gain = [](char c) { return c == 'R' ? 0.9 : c == 'G' ? 1.0 : 0.6; };
  cv::Mat out(image32f.size(), CV_8U);
  for (int y = 0; y < image32f.rows; ++y)
    for (int x = 0; x < image32f.cols; ++x) {
      const char c = p[static_cast<size_t>((y % 2) * 2 + (x % 2))];
      out.at<uchar>(y, x) = cv::saturate_cast<uchar>(image32f.at<float>(y, x) * gain(c));
    }
  return out;
}

}  // namespace rigcal::test
