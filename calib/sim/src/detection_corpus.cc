#include "rigcal/calib/sim/detection_corpus.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <opencv2/imgcodecs.hpp>
#include <stdexcept>

#include "rigcal/calib/geometry/angles.h"
#include "rigcal/calib/geometry/camera_model.h"
#include "rigcal/calib/geometry/pose.h"
#include "rigcal/calib/geometry/refractive_projection.h"
#include "rigcal/calib/sim/board_renderer.h"
#include "rigcal/calib/sim/sim_random.h"

namespace rigcal {
namespace {

// Where the board goes in the frame.
enum class Placement { kInside, kLeft, kRight, kTop, kBottom };

struct ClassSpec {
  std::string name;
  cv::Size size{1920, 1200};
  double focal_px = 1500;
  double k1 = -0.05, k2 = 0.02;
  int cols = 28, rows = 17;
  double square_mm = 20;
  double square_px = 24;  // at the board's centre
  double max_tilt_deg = 30;
  Placement placement = Placement::kInside;
  double thickness_mm = 4;
  BoardAppearance look;  // cols, rows, square and glass are set from the fields above
  SensorOptions sensor;
};

BoardAppearance studio_look(double black, double white, double background) {
  BoardAppearance b;
  b.black_dn = black;
  b.white_dn = white;
  b.background_dn = background;
  return b;
}

std::vector<ClassSpec> class_specs() {
  std::vector<ClassSpec> v;
  const BoardAppearance dark_studio = studio_look(25, 200, 25);
  for (double px : {8.0, 12.0, 16.0, 21.0}) {
    ClassSpec c;
    c.name = "squares-" + std::to_string(static_cast<int>(px)) + "px";
    c.square_px = px;
    c.max_tilt_deg = px < 10 ? 15 : 30;
    c.look = dark_studio;
    v.push_back(c);
  }
  {
    ClassSpec c;
    c.name = "board-40x30";
    c.size = {2592, 2048};
    c.focal_px = 2600;
    c.cols = 40;
    c.rows = 30;
    c.square_mm = 15;
    c.square_px = 26;
    c.look = dark_studio;
    v.push_back(c);
  }
  const std::pair<const char*, Placement> edges[] = {{"edge-left", Placement::kLeft},
                                                     {"edge-right", Placement::kRight},
                                                     {"edge-top", Placement::kTop},
                                                     {"edge-bottom", Placement::kBottom}};
  for (const auto& [name, where] : edges) {
    ClassSpec c;
    c.name = name;
    c.square_px = 30;
    c.max_tilt_deg = 25;
    c.placement = where;
    c.look = dark_studio;
    v.push_back(c);
  }
  {
    ClassSpec c;
    c.name = "dark";
    c.square_px = 24;
    c.look = studio_look(4, 70, 8);  // mean grey well below 40
    c.sensor.read_noise_dn = 1.5;
    v.push_back(c);
  }
  {
    ClassSpec c;
    c.name = "low-contrast";
    c.square_px = 24;
    c.look = studio_look(95, 150, 110);
    v.push_back(c);
  }
  {
    ClassSpec c;
    c.name = "vignetting";
    c.size = {2592, 2048};
    c.focal_px = 2600;
    c.square_px = 28;
    c.look = studio_look(30, 220, 60);
    c.sensor.vignetting = 0.75;
    v.push_back(c);
  }
  {
    ClassSpec c;
    c.name = "clutter";
    c.square_px = 21;
    c.look = studio_look(25, 190, 18);
    c.sensor.clutter = 40;
    v.push_back(c);
  }
  {
    ClassSpec c;
    c.name = "distortion";
    c.focal_px = 1000;
    c.k1 = -0.32;
    c.k2 = 0.11;
    c.square_px = 22;
    c.look = dark_studio;
    v.push_back(c);
  }
  {
    ClassSpec c;
    c.name = "blur";
    c.square_px = 26;
    c.look = dark_studio;
    c.sensor.blur_sigma_px = 1.6;
    c.sensor.motion_blur_px = 4;
    v.push_back(c);
  }
  {
    ClassSpec c;
    c.name = "glare";
    c.size = {2592, 2048};
    c.focal_px = 2600;
    c.square_px = 30;
    c.thickness_mm = 6;
    c.look = studio_look(30, 210, 50);
    c.sensor.reflections = 8;
    v.push_back(c);
  }
  return v;
}

Eigen::Matrix3d rot(const Eigen::Vector3d& axis, double deg) {
  return angle_axis_to_rotation(axis * deg * kPi / 180);
}

struct Placed {
  Pose camera_from_board;
  std::vector<cv::Point2f> truth;
};

// Board corner (x, y) in the print plane to pixels; false when it does not project.
bool project(const CameraIntrinsics& intr, const CameraFromBoard<double>& cam, Side side, double n, double d,
             double x, double y, cv::Point2f* px) {
  Eigen::Vector2d p;
  if (!project_board_point<double>(intr.p.data(), cam, side, n, d, Eigen::Vector3d(x, y, 0), &p))
    return false;
  *px = cv::Point2f(static_cast<float>(p.x()), static_cast<float>(p.y()));
  return true;
}

cv::Rect2d bounds(const std::vector<cv::Point2f>& pts) {
  double x0 = 1e30, y0 = 1e30, x1 = -1e30, y1 = -1e30;
  for (const cv::Point2f& p : pts) {
    x0 = std::min(x0, static_cast<double>(p.x));
    y0 = std::min(y0, static_cast<double>(p.y));
    x1 = std::max(x1, static_cast<double>(p.x));
    y1 = std::max(y1, static_cast<double>(p.y));
  }
  return {x0, y0, x1 - x0, y1 - y0};
}

// The board at the nominal square size, tilted and turned, with its centre on pixel `aim`, then
// moved until what must be inside the frame is: for kInside the whole print with its margin; for
// an edge placement the inner corners nearest that edge at 0.35 squares from it, so the outer
// ring of squares is cut by the edge.
bool place(const ClassSpec& c, const CameraIntrinsics& intr, Side side, const Eigen::Matrix3d& R,
           cv::Point2d aim, double n, Placed* out) {
  const double s = c.square_mm;
  const double Z = c.focal_px * s / c.square_px;
  const Eigen::Vector3d centre_b((c.cols - 1) * s / 2, (c.rows - 1) * s / 2, 0);
  const double W = c.size.width, H = c.size.height;
  for (int iteration = 0; iteration < 12; ++iteration) {
    Eigen::Vector2d xn;
    if (!pixel_to_normalized(intr.p.data(), Eigen::Vector2d(aim.x, aim.y), &xn)) return false;
    const Eigen::Vector3d t = Z * Eigen::Vector3d(xn.x(), xn.y(), 1) - R * centre_b;
    const CameraFromBoard<double> cam = make_camera_from_board<double>(R, t);
    std::vector<cv::Point2f> inner;
    for (int j = 0; j < c.rows; ++j)
      for (int i = 0; i < c.cols; ++i) {
        cv::Point2f p;
        if (!project(intr, cam, side, n, c.thickness_mm, i * s, j * s, &p)) return false;
        inner.push_back(p);
      }
    // The print's outline (squares and margin) sampled along its border.
    const double m = s + c.look.margin_mm;
    std::vector<cv::Point2f> outline;
    for (int k = 0; k <= 40; ++k) {
      const double a = k / 40.0;
      const double x0 = -m, x1 = (c.cols - 1) * s + m, y0 = -m, y1 = (c.rows - 1) * s + m;
      for (const auto& [x, y] : {std::pair{x0 + a * (x1 - x0), y0}, std::pair{x0 + a * (x1 - x0), y1},
                                 std::pair{x0, y0 + a * (y1 - y0)}, std::pair{x1, y0 + a * (y1 - y0)}}) {
        cv::Point2f p;
        if (!project(intr, cam, side, n, c.thickness_mm, x, y, &p)) return false;
        outline.push_back(p);
      }
    }
    const cv::Rect2d box = bounds(inner), all = bounds(outline);
    const double edge_gap = 0.35 * c.square_px;
    double dx = 0, dy = 0;
    // Along an axis without an edge placement the whole print stays inside the frame.
    auto inside = [](double lo, double extent, double limit) {
      if (extent > limit - 6) return std::nan("");
      if (lo < 2) return 2 - lo;
      if (lo + extent > limit - 3) return limit - 3 - (lo + extent);
      return 0.0;
    };
    const bool horizontal_edge = c.placement == Placement::kLeft || c.placement == Placement::kRight;
    const bool vertical_edge = c.placement == Placement::kTop || c.placement == Placement::kBottom;
    dx = horizontal_edge
             ? (c.placement == Placement::kLeft ? edge_gap - box.x : W - 1 - edge_gap - (box.x + box.width))
             : inside(all.x, all.width, W);
    dy = vertical_edge
             ? (c.placement == Placement::kTop ? edge_gap - box.y : H - 1 - edge_gap - (box.y + box.height))
             : inside(all.y, all.height, H);
    if (std::isnan(dx) || std::isnan(dy)) return false;
    if (std::abs(dx) < 0.05 && std::abs(dy) < 0.05) {
      if (box.x < 3 || box.y < 3 || box.x + box.width > W - 4 || box.y + box.height > H - 4) return false;
      out->camera_from_board.R = R;
      out->camera_from_board.t = t;
      out->truth = inner;
      return true;
    }
    aim.x += dx;
    aim.y += dy;
  }
  return false;
}

std::string encode(const cv::Mat& image, const std::string& format) {
  std::vector<uchar> bytes;
  const std::string ext = format == "bmp8" ? ".bmp" : ".png";
  if (!cv::imencode(ext, image, bytes)) throw std::runtime_error("cannot encode a corpus image as " + format);
  return std::string(bytes.begin(), bytes.end());
}

}  // namespace

std::vector<std::string> detection_corpus_classes() {
  std::vector<std::string> names;
  for (const ClassSpec& c : class_specs()) names.push_back(c.name);
  return names;
}

std::vector<CorpusCase> render_detection_corpus(const CorpusOptions& options) {
  if (options.per_class < 1) throw std::invalid_argument("per_class must be at least 1");
  const std::vector<ClassSpec> all = class_specs();
  // A class's views depend on its place in the full list only, not on which classes are chosen.
  std::vector<std::size_t> chosen;
  for (const std::string& name : options.classes) {
    const auto it = std::find_if(all.begin(), all.end(), [&](const ClassSpec& c) { return c.name == name; });
    if (it == all.end()) throw std::invalid_argument("unknown detection corpus class '" + name + "'");
    chosen.push_back(static_cast<std::size_t>(it - all.begin()));
  }
  if (chosen.empty())
    for (std::size_t k = 0; k < all.size(); ++k) chosen.push_back(k);
  static const char* const kFormats[] = {"png8", "bmp8", "png12"};
  const double n = 1.5;
  std::vector<CorpusCase> out;
  for (const std::size_t ci : chosen) {
    ClassSpec c = all[ci];
    c.look.cols = c.cols;
    c.look.rows = c.rows;
    c.look.square_mm = c.square_mm;
    c.look.margin_mm = c.square_mm;
    c.look.thickness_mm = c.thickness_mm;
    c.look.refractive_index = n;
    Eigen::Matrix3d K;
    K << c.focal_px, 0, (c.size.width - 1) / 2.0 + 7.3, 0, c.focal_px, (c.size.height - 1) / 2.0 - 5.1, 0, 0,
        1;
    const CameraIntrinsics intr =
        CameraIntrinsics::from_K_dist(K, {c.k1, c.k2, 2e-4, -3e-4, 0}, c.size.width, c.size.height);
    const PixelRays rays(intr);
    SimRng rng(mix_seed(options.seed, 0xc0de + ci));
    for (int k = 0; k < options.per_class; ++k) {
      const Side side = k % 2 == 0 ? Side::kFront : Side::kBack;
      const double turn = 90.0 * (k % 4) + rng.uniform(-8, 8);
      // Front cameras see the print with the board's z along the optical axis, back cameras with
      // it flipped about x (board_renderer.h: the side follows from where the centre lies).
      const Eigen::Matrix3d facing = side == Side::kFront
                                         ? Eigen::Matrix3d::Identity()
                                         : Eigen::Matrix3d(Eigen::Vector3d(1, -1, -1).asDiagonal());
      Placed placed;
      bool ok = false;
      for (int attempt = 0; attempt < 200 && !ok; ++attempt) {
        const double tilt = rng.uniform(0.3, 1.0) * c.max_tilt_deg, dir = rng.uniform(0, 2 * kPi);
        const Eigen::Matrix3d R = rot(Eigen::Vector3d::UnitZ(), turn) *
                                  rot(Eigen::Vector3d(std::cos(dir), std::sin(dir), 0), tilt) * facing;
        const cv::Point2d aim(rng.uniform(0.2, 0.8) * c.size.width, rng.uniform(0.2, 0.8) * c.size.height);
        ok = place(c, intr, side, R, aim, n, &placed);
      }
      if (!ok) throw std::logic_error("detection corpus: cannot place a view of class " + c.name);
      SensorOptions sensor = c.sensor;
      sensor.motion_blur_deg = rng.uniform(0, 180);
      CorpusCase cc;
      cc.cls = c.name;
      cc.name = c.name + "/" + std::to_string(k);
      cc.format = kFormats[(ci + static_cast<std::size_t>(k)) % 3];
      sensor.bit_depth = cc.format == "png12" ? 12 : 8;
      const cv::Mat image =
          render_board(rays, placed.camera_from_board, c.look, sensor, mix_seed(options.seed, 1000 * ci + k));
      cc.file_bytes = encode(image, cc.format);
      cc.cols = c.cols;
      cc.rows = c.rows;
      cc.side = side;
      cc.size = c.size;
      cc.truth = placed.truth;
      cc.square_px = c.square_px;
      out.push_back(std::move(cc));
    }
  }
  return out;
}

}  // namespace rigcal
