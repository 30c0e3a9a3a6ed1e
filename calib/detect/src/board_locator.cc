#include "rigcal/calib/detect/board_locator.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

namespace rigcal {
namespace {

// An image the detectors run on: a part of the frame (offset, in full-resolution pixels) resampled
// by `scale` (level = full * scale).
struct Level {
  cv::Mat image;
  cv::Point2d offset{0, 0};
  double scale = 1;
};

// Reduction by an integer factor: the source is cropped to a multiple of it (at most factor - 1
// rows and columns at the bottom and right) so that cv::resize takes its fast integer-area path.
Level reduce(const cv::Mat& gray, int factor, cv::Point2d offset = {0, 0}) {
  Level l;
  l.offset = offset;
  if (factor <= 1) {
    l.image = gray;
    return l;
  }
  const cv::Size size(std::max(1, gray.cols / factor), std::max(1, gray.rows / factor));
  cv::resize(gray(cv::Rect(0, 0, size.width * factor, size.height * factor)), l.image, size, 0, 0,
             cv::INTER_AREA);
  l.scale = 1.0 / factor;
  return l;
}

// Enlargement by an integer factor (bilinear): pixel centres map as they do for a reduction.
Level enlarge(const cv::Mat& gray, int factor, cv::Point2d offset) {
  Level l;
  l.offset = offset;
  cv::resize(gray, l.image, cv::Size(gray.cols * factor, gray.rows * factor), 0, 0, cv::INTER_LINEAR);
  l.scale = factor;
  return l;
}

// Pixel centres are at integer coordinates at every level (OpenCV's convention).
std::vector<cv::Point2f> to_full(const std::vector<cv::Point2f>& pts, const Level& l) {
  std::vector<cv::Point2f> out;
  out.reserve(pts.size());
  for (const auto& p : pts)
    out.emplace_back(static_cast<float>((p.x + 0.5) / l.scale - 0.5 + l.offset.x),
                     static_cast<float>((p.y + 0.5) / l.scale - 0.5 + l.offset.y));
  return out;
}

std::string size_of(const cv::Mat& m) { return std::to_string(m.cols) + "x" + std::to_string(m.rows); }

// A lattice seen through a lens bends smoothly: along every row and column of the grid each point
// lies near the midpoint of its two neighbours (perspective and distortion move it by a small part
// of a square; SB's coarse corners next to the board's edge are up to ~0.13 of the span off, as
// in Bouguet's left09). SB asked for fewer corners than a board has can return points off the
// lattice by more than half a square; such a grid is not a board.
bool smooth_lattice(const std::vector<cv::Point2f>& g, cv::Size pattern) {
  const int cols = pattern.width, rows = pattern.height;
  auto at = [&](int c, int r) { return g[static_cast<std::size_t>(r * cols + c)]; };
  auto bent = [](cv::Point2f a, cv::Point2f b, cv::Point2f c) {
    return cv::norm(a - 2 * b + c) > 0.25 * cv::norm(c - a);
  };
  for (int r = 0; r < rows; ++r)
    for (int c = 1; c + 1 < cols; ++c)
      if (bent(at(c - 1, r), at(c, r), at(c + 1, r))) return false;
  for (int c = 0; c < cols; ++c)
    for (int r = 1; r + 1 < rows; ++r)
      if (bent(at(c, r - 1), at(c, r), at(c, r + 1))) return false;
  return true;
}

bool classic(const Level& level, cv::Size pattern, std::vector<cv::Point2f>* grid) {
  std::vector<cv::Point2f> pts;
  if (!cv::findChessboardCorners(
          level.image, pattern, pts,
          cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_FAST_CHECK | cv::CALIB_CB_FILTER_QUADS) ||
      !smooth_lattice(pts, pattern))
    return false;
  *grid = to_full(pts, level);
  return true;
}

// `also_unnormalised`: when SB fails on the equalised image, once more on the image as it is.
// Saturated glare takes the top of the histogram, so equalisation can spread the board's own
// greys apart unevenly; on the hard corpus each way fails on a glare view the other finds
// (seeds 1 and 2, docs/detection.md), at 200-450 ms per try on a board's region.
bool sector_based(const Level& level, cv::Size pattern, std::vector<cv::Point2f>* grid,
                  bool also_unnormalised) {
  std::vector<cv::Point2f> pts;
  const auto found = [&](int flags) {
    return cv::findChessboardCornersSB(level.image, pattern, pts, flags) && smooth_lattice(pts, pattern);
  };
  if (!found(cv::CALIB_CB_NORMALIZE_IMAGE) && !(also_unnormalised && found(0))) return false;
  *grid = to_full(pts, level);
  return true;
}

struct Junction {
  float x, y, strength;
};

// Saddle points of the smoothed image: at an X-junction the intensity curves up along one
// diagonal and down along the other, so det(Hessian) = Ixx Iyy - Ixy^2 is strongly negative; on a
// straight edge one curvature vanishes and det is near zero. Local maxima of -det over 3x3, the
// strongest `count` of them, without those weaker than a tenth of the `reference`-th strongest.
std::vector<Junction> strongest_junctions(const cv::Mat& level, std::size_t count, std::size_t reference) {
  cv::Mat f;
  level.convertTo(f, CV_32F, 1.0 / 255);
  cv::GaussianBlur(f, f, cv::Size(0, 0), 1.0);
  // Central differences on the smoothed image, in one pass: three Sobel images and their products
  // through cv::Mat expressions cost ten times as much at 1920x1200.
  cv::Mat saddle(f.size(), CV_32F, cv::Scalar(0));
  for (int y = 1; y + 1 < f.rows; ++y) {
    const float* up = f.ptr<float>(y - 1);
    const float* row = f.ptr<float>(y);
    const float* down = f.ptr<float>(y + 1);
    float* out = saddle.ptr<float>(y);
    for (int x = 1; x + 1 < f.cols; ++x) {
      const float xx = row[x - 1] - 2 * row[x] + row[x + 1];
      const float yy = up[x] - 2 * row[x] + down[x];
      const float xy = 0.25f * (down[x + 1] - down[x - 1] - up[x + 1] + up[x - 1]);
      out[x] = xy * xy - xx * yy;
    }
  }
  cv::Mat peak;
  cv::dilate(saddle, peak, cv::Mat());
  std::vector<Junction> found;
  for (int y = 2; y + 2 < saddle.rows; ++y) {
    const float* s = saddle.ptr<float>(y);
    const float* p = peak.ptr<float>(y);
    for (int x = 2; x + 2 < saddle.cols; ++x)
      if (s[x] > 0 && s[x] >= p[x]) found.push_back({static_cast<float>(x), static_cast<float>(y), s[x]});
  }
  const auto stronger = [](const Junction& a, const Junction& b) { return a.strength > b.strength; };
  if (found.size() > count) {
    std::nth_element(found.begin(), found.begin() + static_cast<std::ptrdiff_t>(count), found.end(),
                     stronger);
    found.resize(count);
  }
  // Weak maxima along edges and in noise lie between true junctions and would halve the spacing;
  // a board's junctions share its contrast, so they are within a factor of a few of each other.
  if (found.size() > reference) {
    std::nth_element(found.begin(), found.begin() + static_cast<std::ptrdiff_t>(reference), found.end(),
                     stronger);
    const float floor = 0.1f * found[reference].strength;
    found.erase(
        std::remove_if(found.begin(), found.end(), [&](const Junction& j) { return j.strength < floor; }),
        found.end());
  }
  return found;
}

// Union-find over junction indices.
int root(std::vector<int>& parent, int i) {
  while (parent[static_cast<std::size_t>(i)] != i) {
    parent[static_cast<std::size_t>(i)] =
        parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(i)])];
    i = parent[static_cast<std::size_t>(i)];
  }
  return i;
}

// Finer lattices of junctions are image texture (JPEG blocks, noise), not a board one could measure.
constexpr double kFinestLattice = 5;

// Squares the detectors find best: from the measurements in docs/detection.md, the classic
// detector's quad search fails below ~16 px (its dilations close small squares) and both
// detectors cost more per pixel of area than they gain above ~32 px.
constexpr double kSmallestSquare = 16;
constexpr double kLargestSquare = 32;
constexpr double kTargetSquare = 22;
// Enlarged regions are capped in area: beyond it a board is too small to measure anyway.
constexpr double kMaxEnlargedArea = 4.0e6;

// The whole frame reduced to about this long side is where the cheapest stage runs: 2592x2048 / 4.
constexpr double kClassicLongSide = 648;
// Where SB runs as the last resort: it copes with blur, noise and strong distortion (MRPT's images).
constexpr double kSectorLongSide = 432;
constexpr double kSmallestSectorSquare = 8;

int reduction_factor(const cv::Mat& gray, double long_side) {
  return std::max(1, static_cast<int>(std::lround(std::max(gray.cols, gray.rows) / long_side)));
}

// A region cut by the frame's edge leaves the board's outer squares open there, which both
// detectors need closed (the classic one as quadrangles, SB to see the board's end). The region
// is padded by kEdgePad px on every side: with the print's white where it touches the frame's
// edge, and with the image itself elsewhere.
constexpr int kEdgePad = 8;

cv::Mat padded_at_frame_edges(const cv::Mat& gray, const BoardRegion& r) {
  const cv::Rect frame(0, 0, gray.cols, gray.rows);
  const cv::Rect wanted(r.box.x - kEdgePad, r.box.y - kEdgePad, r.box.width + 2 * kEdgePad,
                        r.box.height + 2 * kEdgePad);
  const cv::Rect inside = wanted & frame;
  const cv::Mat box = gray(r.box).clone();
  std::vector<uchar> values(box.datastart, box.dataend);
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(values.size() * 9 / 10),
                   values.end());
  const uchar white = values[values.size() * 9 / 10];
  cv::Mat out(wanted.size(), CV_8UC1, cv::Scalar(white));
  gray(inside).copyTo(out(cv::Rect(inside.x - wanted.x, inside.y - wanted.y, inside.width, inside.height)));
  return out;
}

}  // namespace

std::vector<BoardRegion> find_board_regions(const cv::Mat& gray, int min_junctions, int max_regions) {
  // Above 2.5 MP the search runs at half resolution, which quarters its cost on 5 MP frames; there
  // 8 px squares keep their junctions (4 px at that level) unless tilted, and a 5 MP frame whose
  // board has 8 px squares holds it at 0.3 % of the image, below the area gate. At 1920x1200 a
  // tilted board of 8 px squares lost its lattice at half resolution.
  const int factor = gray.total() > 2'500'000 ? 2 : 1;
  const Level level = reduce(gray, factor);
  const std::vector<Junction> pts =
      strongest_junctions(level.image, static_cast<std::size_t>(3 * std::max(min_junctions, 1) + 600),
                          static_cast<std::size_t>(std::max(min_junctions, 1)));
  const int n = static_cast<int>(pts.size());
  if (n < min_junctions) return {};

  // Nearest neighbour of each junction, by a sweep over x.
  std::vector<int> by_x(static_cast<std::size_t>(n));
  std::iota(by_x.begin(), by_x.end(), 0);
  std::sort(by_x.begin(), by_x.end(), [&](int a, int b) {
    return pts[static_cast<std::size_t>(a)].x < pts[static_cast<std::size_t>(b)].x;
  });
  auto P = [&](int k) -> const Junction& {
    return pts[static_cast<std::size_t>(by_x[static_cast<std::size_t>(k)])];
  };
  std::vector<float> nearest(static_cast<std::size_t>(n), 1e9f);
  constexpr float kMinSpacing = 2.5f;  // closer maxima are one junction split by noise
  for (int k = 0; k < n; ++k) {
    float& best = nearest[static_cast<std::size_t>(k)];
    for (int dir : {-1, 1})
      for (int m = k + dir; m >= 0 && m < n; m += dir) {
        const float dx = P(m).x - P(k).x;
        if (std::abs(dx) >= best) break;
        const float d = std::hypot(dx, P(m).y - P(k).y);
        if (d >= kMinSpacing) best = std::min(best, d);
      }
  }
  // Junctions of one lattice are within 1.25 spacings of a neighbour whose spacing is alike
  // (perspective changes it slowly across a board).
  std::vector<int> parent(static_cast<std::size_t>(n));
  std::iota(parent.begin(), parent.end(), 0);
  for (int k = 0; k < n; ++k) {
    const float dk = nearest[static_cast<std::size_t>(k)];
    if (dk > 1e8f) continue;
    for (int m = k + 1; m < n; ++m) {
      const float dx = P(m).x - P(k).x;
      if (dx > 1.25f * 1.6f * dk) break;
      const float dm = nearest[static_cast<std::size_t>(m)];
      if (dm > 1.6f * dk || dk > 1.6f * dm) continue;
      if (std::hypot(dx, P(m).y - P(k).y) <= 1.25f * std::max(dk, dm)) {
        parent[static_cast<std::size_t>(root(parent, k))] = root(parent, m);
      }
    }
  }
  std::vector<std::vector<int>> groups(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) groups[static_cast<std::size_t>(root(parent, k))].push_back(k);
  std::sort(groups.begin(), groups.end(), [](const auto& a, const auto& b) { return a.size() > b.size(); });

  std::vector<BoardRegion> regions;
  const cv::Rect frame(0, 0, gray.cols, gray.rows);
  for (const std::vector<int>& g : groups) {
    if (static_cast<int>(g.size()) < min_junctions || static_cast<int>(regions.size()) >= max_regions) break;
    std::vector<float> spacing;
    float x0 = 1e9f, y0 = 1e9f, x1 = -1e9f, y1 = -1e9f;
    for (int k : g) {
      spacing.push_back(nearest[static_cast<std::size_t>(k)]);
      x0 = std::min(x0, P(k).x);
      y0 = std::min(y0, P(k).y);
      x1 = std::max(x1, P(k).x);
      y1 = std::max(y1, P(k).y);
    }
    std::nth_element(spacing.begin(), spacing.begin() + static_cast<std::ptrdiff_t>(spacing.size() / 2),
                     spacing.end());
    BoardRegion r;
    r.square_px = spacing[spacing.size() / 2] / level.scale;
    if (r.square_px < kFinestLattice) continue;
    r.junctions = static_cast<int>(g.size());
    const double margin = 1.5 * r.square_px;
    const auto full = [&](float v) { return (v + 0.5) / level.scale - 0.5; };
    r.box = cv::Rect(cv::Point(static_cast<int>(std::floor(full(x0) - margin)),
                               static_cast<int>(std::floor(full(y0) - margin))),
                     cv::Point(static_cast<int>(std::ceil(full(x1) + margin)) + 1,
                               static_cast<int>(std::ceil(full(y1) + margin)) + 1)) &
            frame;
    if (r.box.area() > 0) regions.push_back(r);
  }
  return regions;
}

bool locate_board_grid(const cv::Mat& gray, cv::Size pattern, std::vector<cv::Point2f>* grid,
                       std::string* method) {
  // 1. The whole frame at about 648 px: boards whose squares are large (rig views at 2592x2048)
  //    are found here in 2-3 ms.
  const Level coarse = reduce(gray, reduction_factor(gray, kClassicLongSide));
  if (classic(coarse, pattern, grid)) {
    *method = "classic@" + size_of(coarse.image);
    return true;
  }
  // 2. Each lattice of junctions large enough to be the board, cut out and rescaled so that its
  //    squares measure 16-32 px: small far boards are enlarged, large ones reduced, and clutter
  //    beyond the region is not searched.
  const std::vector<BoardRegion> regions = find_board_regions(gray, pattern.width * pattern.height / 2);
  for (BoardRegion r : regions) {
    // A lattice broken by low contrast or glare covers part of the board: its region grows about
    // its centre by the square root of the junctions missing.
    const int expected = pattern.width * pattern.height;
    if (r.junctions < expected) {
      const double g = std::sqrt(static_cast<double>(expected) / r.junctions);
      const cv::Point2d c(r.box.x + 0.5 * r.box.width, r.box.y + 0.5 * r.box.height);
      const cv::Size2d size(g * r.box.width, g * r.box.height);
      r.box = cv::Rect(cv::Point(static_cast<int>(c.x - 0.5 * size.width),
                                 static_cast<int>(c.y - 0.5 * size.height)),
                       cv::Size(static_cast<int>(size.width), static_cast<int>(size.height))) &
              cv::Rect(0, 0, gray.cols, gray.rows);
    }
    const cv::Point2d offset(r.box.x - kEdgePad, r.box.y - kEdgePad);
    const cv::Mat crop = padded_at_frame_edges(gray, r);
    Level level;
    if (r.square_px < kSmallestSquare) {
      const int k = std::clamp(static_cast<int>(std::ceil(kTargetSquare / r.square_px)), 2, 4);
      if (static_cast<double>(crop.total()) * k * k > kMaxEnlargedArea) continue;
      level = enlarge(crop, k, offset);
    } else {
      level = reduce(crop, r.square_px > kLargestSquare ? static_cast<int>(r.square_px / kTargetSquare) : 1,
                     offset);
    }
    const std::string where =
        "region " + size_of(crop) +
        (level.scale == 1  ? ""
         : level.scale > 1 ? " x" + std::to_string(static_cast<int>(level.scale))
                           : " /" + std::to_string(static_cast<int>(std::lround(1 / level.scale))));
    if (classic(level, pattern, grid)) {
      *method = "classic@" + where;
      return true;
    }
    if (sector_based(level, pattern, grid, true)) {
      *method = "sb@" + where;
      return true;
    }
  }
  // 3. SB on the whole frame at about 432 px, for what has no clean junction lattice at the
  //    junctions' scale: strong blur, strong distortion.
  //    Skipped when the lattice found in 2. says its squares would be too small there for SB.
  const Level sector = reduce(gray, reduction_factor(gray, kSectorLongSide));
  const bool too_small = !regions.empty() && regions.front().square_px * sector.scale < kSmallestSectorSquare;
  if (!too_small && sector_based(sector, pattern, grid, false)) {
    *method = "sb@" + size_of(sector.image);
    return true;
  }
  return false;
}

}  // namespace rigcal
