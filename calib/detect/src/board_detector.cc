#include "rigcal/calib/detect/board_detector.h"

#include <sys/stat.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <stdexcept>

#include "rigcal/calib/detect/board_locator.h"
#include "rigcal/calib/detect/png_decoder.h"
#include "rigcal/calib/formats/fixed_decimals.h"

namespace rigcal {
namespace {

double now_ms() {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

// Smallest distance from grid corner k to its 4-neighbours.
double neighbour_distance(const std::vector<cv::Point2f>& g, int cols, int rows, int k) {
  const int c = k % cols, r = k / cols;
  double d = 1e30;
  auto consider = [&](int cc, int rr) {
    if (cc < 0 || cc >= cols || rr < 0 || rr >= rows) return;
    d = std::min(
        d, static_cast<double>(cv::norm(g[static_cast<size_t>(k)] - g[static_cast<size_t>(rr * cols + cc)])));
  };
  consider(c - 1, r);
  consider(c + 1, r);
  consider(c, r - 1);
  consider(c, r + 1);
  return d;
}

// Full-resolution refinement, each corner with a window fitted to its own squares so that the
// window sees the four edges meeting there and no other grid line. The window is smoothed
// first: on sharp edges cornerSubPix's gradient weighting locks to the pixel grid (about 0.05 px
// on rendered views), a blur well below the window size removes that bias.
constexpr double kRefineSigma = 1.5;
constexpr int kMaxHalfWindow = 20;
// Half-window / distance to the nearest neighbour: 0.3, up to 20 px. Small squares get up to 0.7
// of the distance (a window below a whole square sees only the two grid lines through its corner),
// but no more than 12 px inside the board and 6 px on its outer ring of corners, beyond which lie
// the board's margin and the scene. Measured (docs/detection.md): on the hard corpus 12 px beats 6
// in every class (16 px squares 0.017 px against 0.024, blur 0.024 against 0.033), 20 px picks up
// the glare on back views (0.057 px against 0.042). On Bouguet's real images 0.7 everywhere moved
// f by 27 px, a 10 px limit on every corner still by 0.45 px with one view at 0.39 px RMS; with
// the outer ring at 6 px, f moves by 0.1 px and every view's RMS stays as it was.
constexpr double kWindowFraction = 0.3;
constexpr double kSmallWindowFraction = 0.7;
constexpr double kSmallWindowInner = 12;
constexpr double kSmallWindowOuter = 6;

// `scale`: image pixels per full-resolution pixel (the enlargement of small boards), so that the
// window limits hold in the frame's own pixels. The smoothing grows with the square root of the
// enlargement: the pixel grid it must hide grows with it, the squares it must not wash out are
// 16-32 px at every enlargement (8 px squares: 0.027 px, against 0.031 with sigma 1.5 and 0.040
// with sigma 1.5 x the enlargement).
bool refine_corners(const cv::Mat& gray, int cols, int rows, double scale, std::vector<cv::Point2f>* grid,
                    std::string* why) {
  const std::vector<cv::Point2f> start = *grid;
  const cv::Rect whole(0, 0, gray.cols, gray.rows);
  const double sigma = kRefineSigma * std::sqrt(scale);
  const int pad = static_cast<int>(std::ceil(3 * sigma)) + 2;
  cv::Mat smooth;
  for (int k = 0; k < cols * rows; ++k) {
    const cv::Point2f p0 = start[static_cast<size_t>(k)];
    const double d = neighbour_distance(start, cols, rows, k);
    // Near the image border the window shrinks to fit: cornerSubPix would otherwise read
    // replicated border pixels as image content.
    const int to_border = std::min(
        {cvRound(p0.x), cvRound(p0.y), gray.cols - 1 - cvRound(p0.x), gray.rows - 1 - cvRound(p0.y)});
    const bool outer = k % cols == 0 || k % cols == cols - 1 || k / cols == 0 || k / cols == rows - 1;
    const double small_cap = (outer ? kSmallWindowOuter : kSmallWindowInner) * scale;
    const double fitted = std::min({kSmallWindowFraction * d, std::max(small_cap, kWindowFraction * d),
                                    static_cast<double>(kMaxHalfWindow)});
    const int win = std::min(std::max(static_cast<int>(fitted), 2), to_border - 2);
    if (win < 2) {
      *why = "partial board: grid corner " + std::to_string(k) + " lies at the image border";
      return false;
    }
    const int half = win + pad;
    const cv::Rect roi =
        cv::Rect(cvRound(p0.x) - half, cvRound(p0.y) - half, 2 * half + 1, 2 * half + 1) & whole;
    cv::GaussianBlur(gray(roi), smooth, cv::Size(), sigma);
    const cv::Point2f offset(static_cast<float>(roi.x), static_cast<float>(roi.y));
    std::vector<cv::Point2f> p{p0 - offset};
    cv::cornerSubPix(smooth, p, cv::Size(win, win), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 1e-3));
    p[0] += offset;
    if (cv::norm(p[0] - p0) > win) {
      *why = "corner refinement diverged at grid corner " + std::to_string(k);
      return false;
    }
    (*grid)[static_cast<size_t>(k)] = p[0];
  }
  return true;
}

// Squares below this spacing are refined on the board's region enlarged by bicubic interpolation:
// on the pixel grid itself their windows (2-4 px) and smoothing cover too few pixels, and the
// mean error of 8 px squares was 0.06-0.09 px against SB's 0.04 (docs/detection.md).
constexpr double kRefineSpacing = 16;

bool refine(const cv::Mat& gray, int cols, int rows, std::vector<cv::Point2f>* grid, std::string* why) {
  std::vector<double> spacing;
  for (int k = 0; k < cols * rows; ++k) spacing.push_back(neighbour_distance(*grid, cols, rows, k));
  std::nth_element(spacing.begin(), spacing.begin() + static_cast<std::ptrdiff_t>(spacing.size() / 2),
                   spacing.end());
  const double d = spacing[spacing.size() / 2];
  if (d >= kRefineSpacing) return refine_corners(gray, cols, rows, 1, grid, why);
  const int k = static_cast<int>(std::ceil(kRefineSpacing / std::max(d, 1.0)));
  const cv::Rect box = cv::boundingRect(*grid);
  const int pad = static_cast<int>(std::ceil(2 * d)) + 2;
  const cv::Rect roi = cv::Rect(box.x - pad, box.y - pad, box.width + 2 * pad, box.height + 2 * pad) &
                       cv::Rect(0, 0, gray.cols, gray.rows);
  cv::Mat big;
  cv::resize(gray(roi), big, cv::Size(roi.width * k, roi.height * k), 0, 0, cv::INTER_CUBIC);
  // Pixel centres map as in cv::resize: big = (full - roi + 0.5) * k - 0.5.
  for (cv::Point2f& p : *grid)
    p = cv::Point2f(static_cast<float>((p.x - roi.x + 0.5) * k - 0.5),
                    static_cast<float>((p.y - roi.y + 0.5) * k - 0.5));
  const bool ok = refine_corners(big, cols, rows, k, grid, why);
  for (cv::Point2f& p : *grid)
    p = cv::Point2f(static_cast<float>((p.x + 0.5) / k - 0.5 + roi.x),
                    static_cast<float>((p.y + 0.5) / k - 0.5 + roi.y));
  return ok;
}

float patch_mean(const cv::Mat& gray, cv::Point2f c, int radius) {
  const cv::Rect r(cvRound(c.x) - radius, cvRound(c.y) - radius, 2 * radius + 1, 2 * radius + 1);
  const cv::Rect clipped = r & cv::Rect(0, 0, gray.cols, gray.rows);
  if (clipped.area() == 0) return 0;
  return static_cast<float>(cv::mean(gray(clipped))[0]);
}

// Mean grey of the squares the colour rule calls white minus those it calls black, for the
// labelling corner(i, j) = grid[label(i, j)].
template <typename Label>
double colour_score(const cv::Mat& gray, const std::vector<cv::Point2f>& g, int cols, int rows, Label label) {
  double white = 0, black = 0;
  int nw = 0, nb = 0;
  for (int b = 0; b + 1 < rows; ++b)
    for (int a = 0; a + 1 < cols; ++a) {
      const cv::Point2f p00 = g[label(a, b)], p10 = g[label(a + 1, b)];
      const cv::Point2f p01 = g[label(a, b + 1)], p11 = g[label(a + 1, b + 1)];
      const cv::Point2f centre = (p00 + p10 + p01 + p11) * 0.25f;
      const double side = std::min(cv::norm(p00 - p11), cv::norm(p10 - p01));
      const float v = patch_mean(gray, centre, std::clamp(static_cast<int>(side * 0.15), 0, 8));
      if (square_is_black(a, b)) {
        black += v;
        ++nb;
      } else {
        white += v;
        ++nw;
      }
    }
  return white / std::max(nw, 1) - black / std::max(nb, 1);
}

// Whether the checker pattern continues beyond the detected grid, i.e. the board in the image
// has more inner corners than asked for and the grid is a part of it (both detectors can return
// such a sub-board, which would give every corner a wrong id). Along each side, the grid's outer
// ring of squares (half a square outside the outer corners) alternates in colour. On a whole board
// the positions one square further out are its margin or the background; on a larger board they
// are squares of the opposite colour to their ring neighbour, all along the side. A side is
// decided from its visible part (at least 4 positions of the ring and beyond, 3 neighbouring
// pairs); where the image border cuts it off, it is undecided.
// H maps lattice coordinates (c, r) of grid[r * cols + c] to the image.
struct WholeBoardCheck {
  bool continues = false;
  int undecided = 0;  // sides (of 4) whose outer squares the image border cuts off
};

WholeBoardCheck check_whole_board(const cv::Mat& gray, const std::vector<cv::Point2f>& grid, int cols,
                                  int rows, const cv::Mat& H) {
  WholeBoardCheck check;
  double spacing = 0;
  for (int k = 0; k + 1 < cols; ++k)
    spacing += cv::norm(grid[static_cast<size_t>(k + 1)] - grid[static_cast<size_t>(k)]);
  const int radius = std::clamp(static_cast<int>(0.15 * spacing / std::max(cols - 1, 1)), 1, 8);
  const cv::Rect inside(radius, radius, gray.cols - 2 * radius, gray.rows - 2 * radius);
  // Mean grey of the square centres from + k step, k < count; NaN outside the image.
  auto sample = [&](cv::Point2f from, cv::Point2f step, int count) {
    std::vector<cv::Point2f> pts, img;
    for (int k = 0; k < count; ++k) pts.push_back(from + static_cast<float>(k) * step);
    cv::perspectiveTransform(pts, img, H);
    std::vector<double> v;
    for (const cv::Point2f& p : img) {
      v.push_back(inside.contains(cv::Point(cvRound(p.x), cvRound(p.y))) ? patch_mean(gray, p, radius)
                                                                         : std::nan(""));
    }
    return v;
  };
  const float w = static_cast<float>(cols), h = static_cast<float>(rows);
  struct Side {
    cv::Point2f ring, beyond, step;
    int count;
  };
  const Side sides[] = {{{-0.5f, -0.5f}, {-0.5f, -1.5f}, {1, 0}, cols + 1},
                        {{-0.5f, h - 0.5f}, {-0.5f, h + 0.5f}, {1, 0}, cols + 1},
                        {{-0.5f, -0.5f}, {-1.5f, -0.5f}, {0, 1}, rows + 1},
                        {{w - 0.5f, -0.5f}, {w + 0.5f, -0.5f}, {0, 1}, rows + 1}};
  for (const Side& side : sides) {
    const std::vector<double> ring = sample(side.ring, side.step, side.count);
    const std::vector<double> beyond = sample(side.beyond, side.step, side.count);
    double contrast = 0, mid = 0;
    int pairs = 0, seen = 0;
    for (int k = 0; k < side.count; ++k) {
      if (std::isnan(ring[k])) continue;
      mid += ring[k];
      ++seen;
      if (k + 1 < side.count && !std::isnan(ring[k + 1])) {
        contrast += std::abs(ring[k] - ring[k + 1]);
        ++pairs;
      }
    }
    if (pairs < 3) {
      ++check.undecided;
      continue;
    }
    contrast /= pairs;
    mid /= seen;
    // Each further position opposite in colour to its ring square, and the further positions
    // alternating among themselves (a uniform margin or background does neither all along).
    int valid = 0, opposite = 0, valid_pairs = 0, alternating = 0;
    for (int k = 0; k < side.count; ++k) {
      if (std::isnan(ring[k]) || std::isnan(beyond[k])) continue;
      ++valid;
      if ((beyond[k] - mid) * (ring[k] - mid) < 0 && std::abs(beyond[k] - ring[k]) > 0.5 * contrast)
        ++opposite;
      if (k + 1 < side.count && !std::isnan(ring[k + 1]) && !std::isnan(beyond[k + 1])) {
        ++valid_pairs;
        const double step = beyond[k + 1] - beyond[k];
        if (step * (ring[k + 1] - ring[k]) < 0 && std::abs(step) > 0.5 * contrast) ++alternating;
      }
    }
    if (valid < 4 || valid_pairs < 3) {
      ++check.undecided;
      continue;
    }
    if (opposite >= 0.8 * valid && alternating >= 0.8 * valid_pairs) {
      check.continues = true;
      return check;
    }
  }
  return check;
}

// cv::estimateChessboardSharpness's average 10-90 % edge width in px. It cannot measure squares
// below ~14 px ("checkerboard too small"), so a small board is measured on its region enlarged
// bilinearly and the width scaled back. 0 when it cannot be measured.
double edge_width(const cv::Mat& gray, cv::Size pattern, const std::vector<cv::Point2f>& corners) {
  double spacing = 1e30;
  for (int k = 0; k + 1 < pattern.width; ++k)
    spacing = std::min(spacing, static_cast<double>(cv::norm(corners[static_cast<size_t>(k + 1)] -
                                                             corners[static_cast<size_t>(k)])));
  constexpr double kMeasurable = 16;
  try {
    if (spacing >= kMeasurable) return cv::estimateChessboardSharpness(gray, pattern, corners)[0];
    const int k = static_cast<int>(std::ceil(kMeasurable / std::max(spacing, 1.0)));
    const cv::Rect box = cv::boundingRect(corners);
    const int pad = static_cast<int>(2 * spacing) + 2;
    const cv::Rect roi = cv::Rect(box.x - pad, box.y - pad, box.width + 2 * pad, box.height + 2 * pad) &
                         cv::Rect(0, 0, gray.cols, gray.rows);
    cv::Mat big;
    cv::resize(gray(roi), big, cv::Size(roi.width * k, roi.height * k), 0, 0, cv::INTER_LINEAR);
    std::vector<cv::Point2f> scaled;
    for (const cv::Point2f& p : corners)
      scaled.emplace_back(static_cast<float>((p.x - roi.x + 0.5) * k - 0.5),
                          static_cast<float>((p.y - roi.y + 0.5) * k - 0.5));
    return cv::estimateChessboardSharpness(big, pattern, scaled)[0] / k;
  } catch (const cv::Exception&) {
    return 0;
  }
}

// Estimated angle between the board normal and the optical axis from the board-to-image
// homography (Zhang's constraints with square pixels and the principal point at the centre).
double tilt_from_homography(const cv::Mat& H_in, cv::Size size, double focal_px) {
  cv::Mat H;
  H_in.convertTo(H, CV_64F);
  const double cx = (size.width - 1) / 2.0, cy = (size.height - 1) / 2.0;
  const cv::Matx33d T(1, 0, -cx, 0, 1, -cy, 0, 0, 1);
  const cv::Matx33d Hc = T * cv::Matx33d(H);
  const double h11 = Hc(0, 0), h12 = Hc(0, 1), h21 = Hc(1, 0), h22 = Hc(1, 1);
  const double h31 = Hc(2, 0), h32 = Hc(2, 1);
  double f = focal_px;
  if (f <= 0) {
    double f2 = 0;
    const double d1 = h31 * h32, d2 = h31 * h31 - h32 * h32;
    if (std::abs(d1) >= std::abs(d2) && std::abs(d1) > 1e-12)
      f2 = -(h11 * h12 + h21 * h22) / d1;
    else if (std::abs(d2) > 1e-12)
      f2 = (h12 * h12 + h22 * h22 - h11 * h11 - h21 * h21) / d2;
    const double diag = std::hypot(size.width, size.height);
    f = (f2 > 0 && std::sqrt(f2) > 0.2 * diag && std::sqrt(f2) < 20 * diag) ? std::sqrt(f2) : diag;
  }
  const cv::Vec3d r1 = cv::normalize(cv::Vec3d(h11 / f, h21 / f, h31));
  const cv::Vec3d r2 = cv::normalize(cv::Vec3d(h12 / f, h22 / f, h32));
  const cv::Vec3d n = cv::normalize(r1.cross(r2));
  return std::acos(std::min(1.0, std::abs(n[2]))) * 180 / CV_PI;
}

int bayer_to_gray_code(const std::string& pattern) {
  // OpenCV names a Bayer layout by the second row's second and third pixels: an RGGB sensor is
  // its "BayerBG".
  if (pattern == "RGGB") return cv::COLOR_BayerBG2GRAY;
  if (pattern == "BGGR") return cv::COLOR_BayerRG2GRAY;
  if (pattern == "GRBG") return cv::COLOR_BayerGB2GRAY;
  if (pattern == "GBRG") return cv::COLOR_BayerGR2GRAY;
  throw std::invalid_argument("unknown Bayer pattern '" + pattern + "' (want RGGB, BGGR, GRBG or GBRG)");
}

std::string lower(std::string s) {
  for (auto& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// 16-bit to 8-bit by the highest set bit of the image's maximum, so Mono10/12 in 16-bit words
// keep their full range and a dark Mono16 frame is not crushed to black.
cv::Mat scale16(const cv::Mat& img16, std::string* how) {
  double mx = 0;
  cv::minMaxLoc(img16, nullptr, &mx);
  int bits = 0;
  while (bits < 16 && (1 << bits) <= static_cast<int>(mx)) ++bits;
  const int shift = std::max(0, bits - 8);
  cv::Mat out;
  img16.convertTo(out, CV_8U, 1.0 / (1 << shift));
  *how = "16>>" + std::to_string(shift);
  return out;
}

const char* image_signature(const std::string& bytes) {
  auto starts = [&](const char* sig, size_t n) {
    return bytes.size() >= n && std::memcmp(bytes.data(), sig, n) == 0;
  };
  if (starts("\x89PNG\r\n\x1a\n", 8)) return "PNG";
  if (starts("\xff\xd8\xff", 3)) return "JPEG";
  if (starts("II*\0", 4) || starts("MM\0*", 4)) return "TIFF";
  if (starts("BM", 2)) return "BMP";
  if (starts("P5", 2) || starts("P2", 2) || starts("P6", 2)) return "PNM";
  return nullptr;
}

bool looks_truncated(const std::string& bytes, const std::string& format) {
  if (format == "PNG") {
    static const char iend[] = "IEND\xae\x42\x60\x82";
    return bytes.size() < 8 || std::memcmp(bytes.data() + bytes.size() - 8, iend, 8) != 0;
  }
  if (format == "JPEG") {
    // Decoders fill a cut JPEG with grey and say nothing; a complete one ends with EOI.
    const size_t n = bytes.size();
    return n < 2 || static_cast<unsigned char>(bytes[n - 2]) != 0xff ||
           static_cast<unsigned char>(bytes[n - 1]) != 0xd9;
  }
  return false;
}

}  // namespace

void validate_detector_options(const DetectorOptions& o) {
  if (o.cols < 2 || o.rows < 2)
    throw std::invalid_argument("board must have at least 2x2 inner corners, got " + std::to_string(o.cols) +
                                "x" + std::to_string(o.rows));
  if (o.need_unique_orientation) {
    const std::string problem = board_orientation_problem(o.cols, o.rows);
    if (!problem.empty()) throw std::invalid_argument(problem);
  }
}

cv::Mat to_gray8(const cv::Mat& image, const std::string& bayer_pattern, std::string* how) {
  std::string desc;
  cv::Mat gray;
  const int depth = image.depth(), ch = image.channels();
  if (depth != CV_8U && depth != CV_16U)
    throw std::invalid_argument("unsupported pixel depth (want 8 or 16 bit)");
  if (ch == 1) {
    cv::Mat img8 = image;
    std::string scale = "8";
    if (depth == CV_16U) img8 = scale16(image, &scale);
    if (bayer_pattern.empty()) {
      gray = img8;
      desc = depth == CV_8U ? "mono8" : "mono" + scale;
    } else {
      cv::cvtColor(img8, gray, bayer_to_gray_code(bayer_pattern));
      desc = "bayer_" + lower(bayer_pattern) + (depth == CV_16U ? scale : "8") + "->gray";
    }
  } else if (ch == 3 || ch == 4) {
    cv::Mat g;
    cv::cvtColor(image, g, ch == 3 ? cv::COLOR_BGR2GRAY : cv::COLOR_BGRA2GRAY);
    std::string scale = "8";
    gray = depth == CV_16U ? scale16(g, &scale) : g;
    desc = "bgr" + scale + "->gray";
  } else {
    throw std::invalid_argument("unsupported channel count " + std::to_string(ch));
  }
  if (how) *how = desc;
  return gray;
}

BoardDetection detect_board(const cv::Mat& image, const DetectorOptions& o,
                            const std::string& bayer_pattern) {
  validate_detector_options(o);
  const double t0 = now_ms();
  BoardDetection det;
  auto finish = [&](std::string reason) {
    det.reason = std::move(reason);
    det.found = det.reason.empty();
    det.elapsed_ms = now_ms() - t0;
    return det;
  };
  if (image.empty()) return finish("empty image");
  cv::Mat gray;
  try {
    gray = to_gray8(image, bayer_pattern, &det.luminance);
  } catch (const std::exception& e) {
    return finish(e.what());
  }
  const cv::Size pattern(o.cols, o.rows);
  if (gray.cols < 2 * (o.cols + 1) || gray.rows < 2 * (o.rows + 1))
    return finish("image " + std::to_string(gray.cols) + "x" + std::to_string(gray.rows) +
                  " too small for the board");
  double lo = 0, hi = 0;
  cv::minMaxLoc(gray, &lo, &hi);
  if (hi - lo < 16)
    return finish("blank image (grey levels " + fixed_decimals(lo, 0) + ".." + fixed_decimals(hi, 0) + ")");

  std::vector<cv::Point2f> grid;
  try {
    if (!locate_board_grid(gray, pattern, &grid, &det.method))
      return finish("no " + std::to_string(o.cols) + "x" + std::to_string(o.rows) +
                    " board found (absent, partly outside the image, or a different board size)");
    std::string why;
    if (!refine(gray, o.cols, o.rows, &grid, &why)) return finish(why);
  } catch (const cv::Exception& e) {
    return finish(std::string("detector error: ") + e.what());
  }
  det.method += "+subpix";

  // The grid's homography from lattice coordinates, for the whole-board check and the tilt (which a
  // relabelling of the lattice by the numbering below does not change).
  std::vector<cv::Point2f> lattice;
  for (int r = 0; r < o.rows; ++r)
    for (int c = 0; c < o.cols; ++c) lattice.emplace_back(static_cast<float>(c), static_cast<float>(r));
  const cv::Mat H = cv::findHomography(lattice, grid, 0);
  if (!H.empty()) {
    const WholeBoardCheck whole = check_whole_board(gray, grid, o.cols, o.rows, H);
    if (whole.continues)
      return finish("the board has more inner corners than " + std::to_string(o.cols) + "x" +
                    std::to_string(o.rows) +
                    " (its squares continue beyond the detected grid): is the board size right?");
    if (whole.undecided == 4)
      return finish(
          "cannot tell whether the board is whole: beyond its outer squares lies the image border on "
          "every side (a part of a larger board would look the same)");
    if (whole.undecided > 0)
      det.note = "whole-board check undecided on " + std::to_string(whole.undecided) +
                 " side(s) cut by the image border, decided on the others";
  }

  // Numbering: the grid comes as grid[r*cols + c]. Handedness fixes the mirror, colours fix the
  // half turn (docs/detection.md, "Numbering").
  const int cols = o.cols, rows = o.rows;
  auto G = [&](int c, int r) { return grid[static_cast<size_t>(r * cols + c)]; };
  const cv::Point2f ex = (G(cols - 1, 0) - G(0, 0)) + (G(cols - 1, rows - 1) - G(0, rows - 1));
  const cv::Point2f ey = (G(0, rows - 1) - G(0, 0)) + (G(cols - 1, rows - 1) - G(cols - 1, 0));
  const bool right_handed = ex.x * ey.y - ex.y * ey.x > 0;
  const bool mirror = right_handed != (o.side == Side::kFront);
  auto base = [&](int i, int j) { return static_cast<size_t>(j * cols + (mirror ? cols - 1 - i : i)); };
  auto turned = [&](int i, int j) { return base(cols - 1 - i, rows - 1 - j); };
  bool half_turn = false;
  det.orientation_unique = board_orientation_problem(cols, rows).empty();
  if (det.orientation_unique) {
    const double score = colour_score(gray, grid, cols, rows, base);
    if (std::abs(score) < 0.25 * (hi - lo)) {
      det.corners.clear();
      return finish("cannot tell black squares from white (contrast " + fixed_decimals(std::abs(score), 0) +
                    " grey levels)");
    }
    half_turn = score < 0;
  } else {
    // Only consistency within the view is possible: corner 0 is the one nearer the image origin.
    const cv::Point2f a = grid[base(0, 0)], b = grid[turned(0, 0)];
    half_turn = b.x + b.y < a.x + a.y;
  }
  det.corners.resize(grid.size());
  for (int j = 0; j < rows; ++j)
    for (int i = 0; i < cols; ++i)
      det.corners[static_cast<size_t>(corner_id(i, j, cols))] = grid[half_turn ? turned(i, j) : base(i, j)];

  // Quality.
  const std::vector<cv::Point2f> quad{det.corners[0], det.corners[static_cast<size_t>(cols - 1)],
                                      det.corners.back(),
                                      det.corners[static_cast<size_t>((rows - 1) * cols)]};
  det.area_fraction = std::abs(cv::contourArea(quad)) / (static_cast<double>(gray.cols) * gray.rows);
  if (!H.empty()) det.tilt_deg = tilt_from_homography(H, gray.size(), o.focal_px);
  det.sharpness = edge_width(gray, pattern, det.corners);

  for (size_t k = 0; k < det.corners.size(); ++k) {
    const cv::Point2f p = det.corners[k];
    const double m = std::min(
        {static_cast<double>(p.x), static_cast<double>(p.y), gray.cols - 1.0 - p.x, gray.rows - 1.0 - p.y});
    if (m < o.border_margin_px)
      return finish("partial board: corner " + std::to_string(k) + " is " + fixed_decimals(m, 1) +
                    " px from the image border");
  }
  if (det.sharpness > o.max_edge_width_px)
    return finish("blurred: edge width " + fixed_decimals(det.sharpness, 2) + " px > " +
                  fixed_decimals(o.max_edge_width_px, 2));
  if (det.area_fraction < o.min_area_fraction)
    return finish("board too small: " + fixed_decimals(100 * det.area_fraction, 2) + "% of the image < " +
                  fixed_decimals(100 * o.min_area_fraction, 2) + "%");
  if (det.tilt_deg > o.max_tilt_deg)
    return finish("board too oblique: tilt " + fixed_decimals(det.tilt_deg, 1) + " deg > " +
                  fixed_decimals(o.max_tilt_deg, 1));
  return finish("");
}

LoadedImage read_image_file(const std::string& path) {
  LoadedImage out;
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    out.error = errno == ENOENT ? "missing file" : std::string("cannot stat: ") + std::strerror(errno);
    return out;
  }
  if (!S_ISREG(st.st_mode)) {
    out.error = "not a regular file";
    return out;
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    out.error = std::string("cannot open: ") + std::strerror(errno);
    return out;
  }
  // One read of the known size: growing a string through a stream iterator cost as much as the
  // detection itself on 3 MB PNGs.
  std::string bytes(static_cast<std::size_t>(st.st_size), '\0');
  in.read(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (in.bad() || in.gcount() != static_cast<std::streamsize>(bytes.size())) {
    out.error = "read error";
    return out;
  }
  if (bytes.empty()) {
    out.error = "empty file";
    return out;
  }
  const char* format = image_signature(bytes);
  if (!format) {
    out.error = "not an image (unrecognised file format)";
    return out;
  }
  if (looks_truncated(bytes, format)) {
    out.error = std::string("truncated ") + format + " file";
    return out;
  }
  out.bytes = std::move(bytes);
  return out;
}

void decode_image(LoadedImage* img) {
  if (!img->error.empty()) return;
  // rigcal's own PNGs by the fast decoder (the same pixels); whatever it does not decode, a corrupt
  // file included, by OpenCV, which accepts and refuses exactly the files it did before.
  PngDecoding png;
  try {
    png = decode_png(reinterpret_cast<const unsigned char*>(img->bytes.data()), img->bytes.size());
    img->image = png.status == PngDecoding::Status::kDecoded
                     ? png.image
                     : cv::imdecode(cv::Mat(1, static_cast<int>(img->bytes.size()), CV_8U, img->bytes.data()),
                                    cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception&) {
    img->image.release();
  }
  if (img->image.empty()) {
    // Null for bytes that did not come through read_image_file.
    const char* format = image_signature(img->bytes);
    img->error = format ? std::string("corrupt ") + format + " file (decoder failed" +
                              (png.status == PngDecoding::Status::kCorrupt ? ": " + png.reason : "") + ")"
                        : "not an image (unrecognised file format)";
    img->bytes.clear();
  }
}

LoadedImage load_image(const std::string& path) {
  LoadedImage out = read_image_file(path);
  decode_image(&out);
  return out;
}

}  // namespace rigcal
