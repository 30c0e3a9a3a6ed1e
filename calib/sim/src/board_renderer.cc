#include "rigcal/calib/sim/board_renderer.h"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>

#include "rigcal/calib/geometry/board_numbering.h"
#include "rigcal/calib/geometry/snell.h"
#include "rigcal/calib/sim/sim_random.h"

namespace rigcal {

namespace {

// The ray of a camera in board coordinates, and where it meets the print. The glass's far face
// is the plane through (wedge_x_mm, *, d) tilted by wedge_deg about the board's y axis, so the
// glass is d + (x - wedge_x_mm) tan(wedge_deg) thick (0: the parallel slab of the model).
class Tracer {
 public:
  Tracer(const Pose& camera_from_board, double thickness_mm, double refractive_index, double wedge_deg = 0,
         double wedge_x_mm = 0)
      : Rt_(camera_from_board.R.transpose()),
        C_(-(camera_from_board.R.transpose() * camera_from_board.t)),
        d_(thickness_mm),
        eta_(1.0 / refractive_index),
        face_normal_(-std::sin(wedge_deg * M_PI / 180), 0, std::cos(wedge_deg * M_PI / 180)),
        face_point_(wedge_x_mm, 0, thickness_mm) {
    const double above_face = face_normal_.dot(C_ - face_point_);
    if (C_.z() >= 0 && above_face <= 0)
      throw std::invalid_argument("camera centre at z = " + std::to_string(C_.z()) +
                                  " mm lies inside the glass (0 <= z <= " + std::to_string(d_) + ")");
    through_glass_ = above_face > 0;
  }

  bool trace(double x, double y, double* X, double* Y) const {
    const Eigen::Vector3d dir = Rt_ * Eigen::Vector3d(x, y, 1.0);
    if (!through_glass_) {
      if (!(dir.z() > 0)) return false;
      const double s = -C_.z() / dir.z();
      *X = C_.x() + s * dir.x();
      *Y = C_.y() + s * dir.y();
      return true;
    }
    const double towards_face = face_normal_.dot(dir);
    if (!(towards_face < 0)) return false;
    const Eigen::Vector3d q = C_ + (face_normal_.dot(face_point_ - C_) / towards_face) * dir;
    if (d_ == 0) {
      *X = q.x();
      *Y = q.y();
      return true;
    }
    // Eq. (8) at the far face, whose normal points back towards the camera.
    Eigen::Vector3d t;
    if (!refract<double>(dir.normalized(), face_normal_, eta_, &t)) return false;
    if (!(t.z() < 0) || !(q.z() > 0)) return false;
    const double s2 = -q.z() / t.z();
    *X = q.x() + s2 * t.x();
    *Y = q.y() + s2 * t.y();
    return true;
  }

 private:
  Eigen::Matrix3d Rt_;
  Eigen::Vector3d C_;
  double d_;
  double eta_;
  Eigen::Vector3d face_normal_;
  Eigen::Vector3d face_point_;
  bool through_glass_ = false;
};

struct BandBuffers {
  std::vector<double> X, Y;
  std::vector<std::int64_t> L;
};

constexpr std::int64_t kBackground = -1;
constexpr std::int64_t kMissed = -2;

// The print: a cell label (for "is this pixel uniform") and the radiance of a board point.
class Shader {
 public:
  Shader(const BoardAppearance& b, double gain)
      : s_(b.square_mm),
        inv_s_(1.0 / b.square_mm),
        cols_(b.cols),
        rows_(b.rows),
        x0_(-b.square_mm - b.margin_mm),
        x1_(b.cols * b.square_mm + b.margin_mm),
        y0_(-b.square_mm - b.margin_mm),
        y1_(b.rows * b.square_mm + b.margin_mm),
        black_(static_cast<float>(gain * b.black_dn)),
        white_(static_cast<float>(gain * b.white_dn)),
        background_(static_cast<float>(gain * b.background_dn)) {}

  // Cells of the square grid, split by print region; each labelled region is convex, so a pixel
  // whose corners share a label lies wholly inside it.
  std::int64_t label(double X, double Y) const {
    if (!(X >= x0_ && X < x1_ && Y >= y0_ && Y < y1_)) return kBackground;
    const std::int64_t a = static_cast<std::int64_t>(std::floor(X * inv_s_));
    const std::int64_t b = static_cast<std::int64_t>(std::floor(Y * inv_s_));
    const bool pattern = a >= -1 && a < cols_ && b >= -1 && b < rows_;
    return (((a + kOffset) << 24) + (b + kOffset)) * 2 + (pattern ? 1 : 0);
  }

  float value_of_label(std::int64_t label) const {
    if (label < 0) return background_;
    if ((label & 1) == 0) return white_;
    const std::int64_t cell = label >> 1;
    const int a = static_cast<int>((cell >> 24) - kOffset);
    const int b = static_cast<int>((cell & ((1 << 24) - 1)) - kOffset);
    return square_is_black(a, b) ? black_ : white_;
  }

  float value(double X, double Y) const { return value_of_label(label(X, Y)); }
  float background() const { return background_; }

  // The lines x = const (vertical) or y = const bounding the labelled cells, strictly between lo
  // and hi, ascending: the square grid's lines and the margin's outer edges.
  void boundaries(double lo, double hi, bool vertical, std::vector<double>* out) const {
    out->clear();
    const double e0 = vertical ? x0_ : y0_, e1 = vertical ? x1_ : y1_;
    if (e0 > lo && e0 < hi) out->push_back(e0);
    for (double k = std::floor(lo * inv_s_) + 1; k * s_ < hi; ++k) {
      if (k * s_ > lo) out->push_back(k * s_);
    }
    if (e1 > lo && e1 < hi) out->push_back(e1);
    std::sort(out->begin(), out->end());
  }

 private:
  static constexpr std::int64_t kOffset = 1 << 22;
  double s_, inv_s_;
  int cols_, rows_;
  double x0_, x1_, y0_, y1_;
  float black_, white_, background_;
};

// A convex polygon in board coordinates (a pixel footprint, or a piece of one).
using Polygon = std::vector<Eigen::Vector2d>;

// The parts of `poly` with coordinate `axis` below and above `at` (Sutherland-Hodgman).
void split(const Polygon& poly, int axis, double at, Polygon* below, Polygon* above) {
  below->clear();
  above->clear();
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const Eigen::Vector2d& p = poly[i];
    const Eigen::Vector2d& q = poly[(i + 1) % poly.size()];
    const double dp = p[axis] - at, dq = q[axis] - at;
    (dp < 0 ? below : above)->push_back(p);
    if ((dp < 0) != (dq < 0)) {
      const Eigen::Vector2d x = p + (dp / (dp - dq)) * (q - p);
      below->push_back(x);
      above->push_back(x);
    }
  }
}

// Shoelace area and centroid of a polygon; false when it is degenerate.
bool area_and_centroid(const Polygon& poly, double* area, Eigen::Vector2d* centroid) {
  double a = 0;
  Eigen::Vector2d c = Eigen::Vector2d::Zero();
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const Eigen::Vector2d& p = poly[i];
    const Eigen::Vector2d& q = poly[(i + 1) % poly.size()];
    const double cross = p.x() * q.y() - q.x() * p.y();
    a += cross;
    c += cross * (p + q);
  }
  if (std::abs(a) < 1e-300) return false;
  *area = 0.5 * std::abs(a);
  *centroid = c / (3 * a);
  return true;
}

// `poly` cut at the ascending coordinates `cuts` along `axis`: the strips between them, in order.
std::vector<Polygon> strips(Polygon poly, int axis, const std::vector<double>& cuts) {
  std::vector<Polygon> out;
  Polygon below, above;
  for (double at : cuts) {
    split(poly, axis, at, &below, &above);
    out.push_back(below);
    std::swap(poly, above);
  }
  out.push_back(std::move(poly));
  return out;
}

// The box-filtered radiance of a pixel whose footprint on the print is the quadrilateral `quad`
// (its four traced corners in order): the footprint is cut along every cell boundary it crosses,
// each piece lies in one cell, and the pieces' radiances are averaged by area. Exact for the
// straight-edged footprint, so an edge's position carries no sampling error whatever its angle
// to the pixel grid. The footprint is measured by area on the print rather than in the image; the
// perspective changes that weight by ~1e-3 across a pixel, a far smaller error.
float footprint_radiance(const Shader& shader, const Polygon& quad) {
  double x_lo = quad[0].x(), x_hi = x_lo, y_lo = quad[0].y(), y_hi = y_lo;
  for (const auto& p : quad) {
    x_lo = std::min(x_lo, p.x());
    x_hi = std::max(x_hi, p.x());
    y_lo = std::min(y_lo, p.y());
    y_hi = std::max(y_hi, p.y());
  }
  std::vector<double> xs, ys;
  shader.boundaries(x_lo, x_hi, true, &xs);
  shader.boundaries(y_lo, y_hi, false, &ys);
  double total = 0, weighted = 0;
  for (const Polygon& column : strips(quad, 0, xs)) {
    for (const Polygon& piece : strips(column, 1, ys)) {
      double area;
      Eigen::Vector2d centre;
      if (piece.size() < 3 || !area_and_centroid(piece, &area, &centre)) continue;
      total += area;
      weighted += area * shader.value(centre.x(), centre.y());
    }
  }
  return total > 0 ? static_cast<float>(weighted / total) : shader.value(quad[0].x(), quad[0].y());
}

void add_reflections(const PixelRays& rays, const Tracer& tracer, const Shader& shader, int count,
                     std::uint64_t seed, cv::Mat* img) {
  SimRng rng(mix_seed(seed, 0x5eed));
  const int w = img->cols, h = img->rows;
  for (int k = 0; k < count; ++k) {
    // A spot where the print is seen: a highlight of the lamp on the glass over the pattern.
    double u = 0, v = 0;
    bool found = false;
    for (int attempt = 0; attempt < 100 && !found; ++attempt) {
      u = rng.uniform(0, w - 1);
      v = rng.uniform(0, h - 1);
      const Eigen::Vector2d xn = rays.at(static_cast<int>(u + 0.5), static_cast<int>(v + 0.5));
      double X, Y;
      found = tracer.trace(xn.x(), xn.y(), &X, &Y) && shader.label(X, Y) >= 0;
    }
    if (!found) return;
    const double amplitude = rng.uniform(120, 250);
    const double sx = rng.uniform(3, 14), sy = rng.uniform(3, 14);
    const double th = rng.uniform(0, 3.141592653589793);
    const double c = std::cos(th), s = std::sin(th);
    const int r = static_cast<int>(std::ceil(4 * std::max(sx, sy)));
    for (int y = std::max(0, static_cast<int>(v) - r); y <= std::min(h - 1, static_cast<int>(v) + r); ++y) {
      float* row = img->ptr<float>(y);
      for (int x = std::max(0, static_cast<int>(u) - r); x <= std::min(w - 1, static_cast<int>(u) + r); ++x) {
        const double dx = x - u, dy = y - v;
        const double a = (c * dx + s * dy) / sx, b = (-s * dx + c * dy) / sy;
        row[x] += static_cast<float>(amplitude * std::exp(-0.5 * (a * a + b * b)));
      }
    }
  }
}

// The studio round the board: bright straight lines of random width (cables and truss edges lit
// from the side) and Gaussian blobs (lamps), on a layer added to the background wherever the
// print is not seen. Drawn antialiased in float so their edges are as soft as the optics make them.
cv::Mat clutter_layer(cv::Size size, int count, std::uint64_t seed) {
  SimRng rng(mix_seed(seed, 0xc1077e7ULL));
  cv::Mat layer = cv::Mat::zeros(size, CV_32F);
  const double w = size.width, h = size.height;
  for (int k = 0; k < count; ++k) {
    const double amplitude = rng.uniform(60, 200);
    if (k % 3 == 2) {
      const cv::Point2d c(rng.uniform(0, w), rng.uniform(0, h));
      const double sigma = rng.uniform(2, 0.02 * std::max(w, h));
      const int r = static_cast<int>(std::ceil(3 * sigma));
      for (int y = std::max(0, static_cast<int>(c.y) - r);
           y <= std::min(size.height - 1, static_cast<int>(c.y) + r); ++y) {
        float* row = layer.ptr<float>(y);
        for (int x = std::max(0, static_cast<int>(c.x) - r);
             x <= std::min(size.width - 1, static_cast<int>(c.x) + r); ++x) {
          const double d2 = ((x - c.x) * (x - c.x) + (y - c.y) * (y - c.y)) / (sigma * sigma);
          row[x] += static_cast<float>(amplitude * std::exp(-0.5 * d2));
        }
      }
      continue;
    }
    // A line through a random point at a random angle, across the whole frame; cv::line's
    // fixed-point coordinates (4 fractional bits) place it to 1/16 px.
    const double th = rng.uniform(0, 3.141592653589793);
    const cv::Point2d c(rng.uniform(0, w), rng.uniform(0, h));
    const double L = w + h;
    constexpr int kShift = 4;
    auto fixed = [](double v) { return static_cast<int>(std::lround(v * (1 << kShift))); };
    const cv::Point a(fixed(c.x - L * std::cos(th)), fixed(c.y - L * std::sin(th)));
    const cv::Point b(fixed(c.x + L * std::cos(th)), fixed(c.y + L * std::sin(th)));
    const int thickness = static_cast<int>(rng.uniform(1, 7));
    cv::line(layer, a, b, cv::Scalar(amplitude), thickness, cv::LINE_AA, kShift);
  }
  return layer;
}

// A box of `length` px along `deg`, normalised: the image of a point moving uniformly during the
// exposure.
cv::Mat motion_kernel(double length, double deg) {
  const int half = static_cast<int>(std::ceil(0.5 * length)) + 1;
  cv::Mat k = cv::Mat::zeros(2 * half + 1, 2 * half + 1, CV_32F);
  const double c = std::cos(deg * 3.141592653589793 / 180), s = std::sin(deg * 3.141592653589793 / 180);
  constexpr int kSteps = 64;
  for (int i = 0; i <= kSteps; ++i) {
    const double t = (static_cast<double>(i) / kSteps - 0.5) * length;
    const double x = half + t * c, y = half + t * s;
    const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
    const float fx = static_cast<float>(x - x0), fy = static_cast<float>(y - y0);
    k.at<float>(y0, x0) += (1 - fx) * (1 - fy);
    k.at<float>(y0, x0 + 1) += fx * (1 - fy);
    k.at<float>(y0 + 1, x0) += (1 - fx) * fy;
    k.at<float>(y0 + 1, x0 + 1) += fx * fy;
  }
  return k / cv::sum(k)[0];
}

}  // namespace

BoardAppearance board_appearance(const SimRig& rig) {
  BoardAppearance board;
  board.cols = rig.cols;
  board.rows = rig.rows;
  board.square_mm = rig.square_mm;
  board.margin_mm = rig.margin_mm;
  board.thickness_mm = rig.thickness_mm;
  board.refractive_index = rig.refractive_index;
  return board;
}

PixelRays::PixelRays(const CameraIntrinsics& intrinsics) : intr_(intrinsics) {
  const int gw = intr_.width + 1, gh = intr_.height + 1;
  if (intr_.width <= 0 || intr_.height <= 0) throw std::invalid_argument("PixelRays: empty image size");
  delta_.resize(2 * static_cast<std::size_t>(gw) * gh);
  std::atomic<int> failed_row{-1};
  tbb::parallel_for(tbb::blocked_range<int>(0, gh, 8), [&](const tbb::blocked_range<int>& range) {
    for (int j = range.begin(); j < range.end(); ++j) {
      for (int i = 0; i < gw; ++i) {
        const Eigen::Vector2d px(i - 0.5, j - 0.5);
        const double yd = (px.y() - intr_.p[kCy]) / intr_.p[kFy];
        const double xd = (px.x() - intr_.p[kCx] - intr_.p[kSkew] * yd) / intr_.p[kFx];
        Eigen::Vector2d xn;
        if (!pixel_to_normalized(intr_.p.data(), px, &xn)) {
          failed_row = j;
          xn = {xd, yd};
        }
        const std::size_t k = 2 * (static_cast<std::size_t>(j) * gw + i);
        delta_[k] = static_cast<float>(xn.x() - xd);
        delta_[k + 1] = static_cast<float>(xn.y() - yd);
      }
    }
  });
  if (failed_row >= 0)
    throw std::invalid_argument("the lens distortion cannot be inverted at image row " +
                                std::to_string(failed_row.load()) + " (not monotonic over the image)");
}

bool trace_to_print(const Pose& camera_from_board, double thickness_mm, double refractive_index,
                    const Eigen::Vector2d& xn, Eigen::Vector2d* board_xy) {
  const Tracer tracer(camera_from_board, thickness_mm, refractive_index);
  double X, Y;
  if (!tracer.trace(xn.x(), xn.y(), &X, &Y)) return false;
  *board_xy = {X, Y};
  return true;
}

cv::Mat render_board(const PixelRays& rays, const Pose& camera_from_board, const BoardAppearance& board,
                     const SensorOptions& options, std::uint64_t seed) {
  if (board.cols < 2 || board.rows < 2 || !(board.square_mm > 0))
    throw std::invalid_argument(
        "render_board: the board needs >= 2x2 inner corners and a positive square size");
  if (options.bit_depth < 8 || options.bit_depth > 16)
    throw std::invalid_argument("render_board: bit depth " + std::to_string(options.bit_depth) +
                                " is not in 8..16");
  const Tracer tracer(camera_from_board, board.thickness_mm, board.refractive_index, board.wedge_deg,
                      0.5 * (board.cols - 1) * board.square_mm);
  const bool through_glass = (camera_from_board.R.transpose() * camera_from_board.t).z() < 0;
  const Shader shader(board, through_glass && board.thickness_mm > 0 ? board.glass_transmittance : 1.0);
  const int w = rays.width(), h = rays.height(), gw = w + 1;
  cv::Mat radiance(h, w, CV_32F);
  tbb::enumerable_thread_specific<BandBuffers> buffers;
  const cv::Mat clutter =
      options.clutter > 0 ? clutter_layer(cv::Size(w, h), options.clutter, seed) : cv::Mat();

  tbb::parallel_for(tbb::blocked_range<int>(0, h, 16), [&](const tbb::blocked_range<int>& range) {
    const int r0 = range.begin(), r1 = range.end();
    const std::size_t cells = static_cast<std::size_t>(r1 - r0 + 1) * gw;
    // Reused per thread: fresh band buffers would cost a page fault and a memset per band.
    BandBuffers& buf = buffers.local();
    if (buf.X.size() < cells) {
      buf.X.resize(cells);
      buf.Y.resize(cells);
      buf.L.resize(cells);
    }
    double* X = buf.X.data();
    double* Y = buf.Y.data();
    const std::int64_t* L = buf.L.data();
    std::int64_t* Lw = buf.L.data();
    for (int j = r0; j <= r1; ++j) {
      for (int i = 0; i < gw; ++i) {
        const std::size_t k = static_cast<std::size_t>(j - r0) * gw + i;
        const Eigen::Vector2d xn = rays.at(i, j);
        Lw[k] = tracer.trace(xn.x(), xn.y(), &X[k], &Y[k]) ? shader.label(X[k], Y[k]) : kMissed;
      }
    }
    Polygon footprint(4);
    for (int j = r0; j < r1; ++j) {
      float* out = radiance.ptr<float>(j);
      for (int i = 0; i < w; ++i) {
        const std::size_t k00 = static_cast<std::size_t>(j - r0) * gw + i;
        const std::size_t k10 = k00 + 1, k01 = k00 + gw, k11 = k01 + 1;
        const std::int64_t l = L[k00];
        const float studio = clutter.empty() ? 0.f : clutter.ptr<float>(j)[i];
        if (l == L[k10] && l == L[k01] && l == L[k11]) {
          out[i] = l < 0 ? shader.background() + studio : shader.value_of_label(l);
          continue;
        }
        if (L[k00] == kMissed || L[k10] == kMissed || L[k01] == kMissed || L[k11] == kMissed) {
          out[i] = shader.background() + studio;
          continue;
        }
        footprint[0] = {X[k00], Y[k00]};
        footprint[1] = {X[k10], Y[k10]};
        footprint[2] = {X[k11], Y[k11]};
        footprint[3] = {X[k01], Y[k01]};
        out[i] = footprint_radiance(shader, footprint);
      }
    }
  });

  if (options.blur_sigma_px > 0)
    cv::GaussianBlur(radiance, radiance, cv::Size(0, 0), options.blur_sigma_px, options.blur_sigma_px,
                     cv::BORDER_REPLICATE);
  if (options.motion_blur_px > 0)
    cv::filter2D(radiance, radiance, -1, motion_kernel(options.motion_blur_px, options.motion_blur_deg),
                 cv::Point(-1, -1), 0, cv::BORDER_REPLICATE);
  if (options.reflections > 0) add_reflections(rays, tracer, shader, options.reflections, seed, &radiance);

  const bool wide = options.bit_depth > 8;
  const double full_scale = (1 << options.bit_depth) - 1;
  const double scale = full_scale / 255.0;
  cv::Mat image(h, w, wide ? CV_16UC1 : CV_8UC1);
  const double cx = 0.5 * (w - 1), cy = 0.5 * (h - 1);
  const double inv_r2max = 1.0 / (cx * cx + cy * cy);
  // Response of the R, G, B filters to the grey print (no white balance on raw data).
  const float bayer_gain[2][2] = {{0.85f, 1.0f}, {1.0f, 0.70f}};
  const bool noisy = options.read_noise_dn > 0;
  tbb::parallel_for(tbb::blocked_range<int>(0, h, 16), [&](const tbb::blocked_range<int>& range) {
    for (int j = range.begin(); j < range.end(); ++j) {
      SimRng rng(mix_seed(seed, 0x100000000ULL + static_cast<std::uint64_t>(j)));
      const float* in = radiance.ptr<float>(j);
      for (int i = 0; i < w; ++i) {
        double v = in[i];
        if (options.vignetting > 0) {
          const double r2 = ((i - cx) * (i - cx) + (j - cy) * (j - cy)) * inv_r2max;
          v *= 1.0 - options.vignetting * r2;
        }
        if (options.bayer) v *= bayer_gain[j & 1][i & 1];
        if (noisy) {
          const double shot =
              options.electrons_per_dn > 0 ? std::max(v, 0.0) / options.electrons_per_dn : 0.0;
          v += std::sqrt(options.read_noise_dn * options.read_noise_dn + shot) * rng.normal();
        }
        if (wide)
          image.ptr<std::uint16_t>(j)[i] =
              static_cast<std::uint16_t>(std::clamp(v * scale, 0.0, full_scale) + 0.5);
        else
          image.ptr<std::uint8_t>(j)[i] = static_cast<std::uint8_t>(std::clamp(v, 0.0, 255.0) + 0.5);
      }
    }
  });
  return image;
}

}  // namespace rigcal
