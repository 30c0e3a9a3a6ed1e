// The renderer against independent truth: edge pixels against the exact coverage, corners
// detected on its frames (board_detector.h) against the exact refractive projection of the true
// corners (refractive_projection.h), its inverse ray trace against that forward projection, and
// determinism.

#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <cmath>
#include <cstdio>

#include "rigcal/calib/detect/board_detector.h"
#include "rigcal/calib/geometry/refractive_projection.h"
#include "rigcal/calib/sim/board_pose_sampler.h"
#include "rigcal/calib/sim/board_renderer.h"
#include "rigcal/calib/sim/rig_generator.h"
#include "support/sim_test_rig.h"

namespace rigcal {
namespace {

Eigen::Vector2d project(const SimRig& rig, int camera, const Pose& camera_from_board,
                        const Eigen::Vector3d& P) {
  const auto view = make_camera_from_board<double>(camera_from_board.R, camera_from_board.t);
  Eigen::Vector2d px;
  EXPECT_TRUE(project_board_point<double>(rig.cameras[camera].intrinsics.p.data(), view,
                                          rig.cameras[camera].side, rig.refractive_index, rig.thickness_mm, P,
                                          &px));
  return px;
}

class BoardRendererTest : public ::testing::Test {
 protected:
  const SimRig rig =
      generate_sim_rig(test::sim_test_rig({Side::kFront, Side::kFront, Side::kBack, Side::kBack}), 21);
};

// Every pixel's traced board point projects back onto that pixel through the independent exact
// refractive projection: the renderer and the calibration core share the physics.
TEST_F(BoardRendererTest, InverseTraceInvertsTheRefractiveProjection) {
  SimRng rng(5);
  const Pose master_from_board = sample_global_board_poses(rig, 1, rng)[0];
  for (int c = 0; c < static_cast<int>(rig.cameras.size()); ++c) {
    const PixelRays rays(rig.cameras[c].intrinsics);
    const Pose camera_from_board = rig.cameras[c].camera_from_master * master_from_board;
    double worst = 0;
    for (int j = 0; j <= rays.height(); j += 37) {
      for (int i = 0; i <= rays.width(); i += 41) {
        Eigen::Vector2d xy;
        ASSERT_TRUE(
            trace_to_print(camera_from_board, rig.thickness_mm, rig.refractive_index, rays.at(i, j), &xy));
        const Eigen::Vector2d px = project(rig, c, camera_from_board, Eigen::Vector3d(xy.x(), xy.y(), 0));
        worst = std::max(worst, (px - Eigen::Vector2d(i - 0.5, j - 0.5)).norm());
      }
    }
    EXPECT_LT(worst, 1e-3) << rig.cameras[c].name;
  }
}

// The acceptance figure: detected corners within 0.05 px (mean) of the truth's projection, for
// front cameras and for back cameras through 4 mm of glass, with the default blur and noise.
TEST_F(BoardRendererTest, DetectedCornersMatchTheRefractiveProjectionOfTheTruth) {
  SimRng rng(8);
  const std::vector<Pose> poses = sample_global_board_poses(rig, 3, rng);
  const BoardAppearance board = board_appearance(rig);
  const SensorOptions sensor;
  for (int c = 0; c < static_cast<int>(rig.cameras.size()); ++c) {
    const PixelRays rays(rig.cameras[c].intrinsics);
    double sum = 0;
    int count = 0;
    for (std::size_t k = 0; k < poses.size(); ++k) {
      const Pose camera_from_board = rig.cameras[c].camera_from_master * poses[k];
      const cv::Mat image = render_board(rays, camera_from_board, board, sensor, 100 * k + c);
      DetectorOptions opt;
      opt.cols = rig.cols;
      opt.rows = rig.rows;
      opt.side = rig.cameras[c].side;
      const BoardDetection det = detect_board(image, opt);
      ASSERT_TRUE(det.found) << rig.cameras[c].name << " pose " << k << ": " << det.reason;
      for (int j = 0; j < rig.rows; ++j) {
        for (int i = 0; i < rig.cols; ++i) {
          const Eigen::Vector2d truth =
              project(rig, c, camera_from_board, Eigen::Vector3d(i * rig.square_mm, j * rig.square_mm, 0));
          const cv::Point2f& got = det.corners[corner_id(i, j, rig.cols)];
          const double err = std::hypot(got.x - truth.x(), got.y - truth.y());
          ASSERT_LT(err, 0.5) << rig.cameras[c].name << " corner (" << i << ", " << j << ")";
          sum += err;
          ++count;
        }
      }
    }
    std::printf("%s (%s): mean corner error %.4f px over %d corners\n", rig.cameras[c].name.c_str(),
                to_string(rig.cameras[c].side), sum / count, count);
    EXPECT_LE(sum / count, 0.05) << rig.cameras[c].name << " (" << to_string(rig.cameras[c].side) << ")";
  }
}

// Edge pixels carry the exact fraction of the pixel each colour covers, at any angle of the edge
// to the pixel grid: in particular along the rows (0 deg) and at atan(1/8), where a regular or a
// sheared 8 x 8 sample grid lines up with the edge and places it up to 1/16 px off. The truth
// integrates the print over each pixel on a 256 x 256 grid (1/65536 of the pixel per sample);
// the board faces the camera, so the image-to-print map is a similarity.
TEST(BoardRendererEdges, EdgePixelsCarryTheExactCoverage) {
  CameraIntrinsics intr;
  intr.p = {800, 800, 199.5, 149.5, 0, 0, 0, 0, 0, 0};
  intr.width = 400;
  intr.height = 300;
  const PixelRays rays(intr);
  BoardAppearance board;
  board.cols = 5;
  board.rows = 4;
  board.square_mm = 20;
  board.margin_mm = 20;
  board.black_dn = 20;
  board.white_dn = 220;
  SensorOptions sensor;
  sensor.blur_sigma_px = 0;
  sensor.read_noise_dn = 0;
  for (const double turn_deg : {0.0, std::atan(1.0 / 8) * 180 / M_PI, 30.0}) {
    // At 800 mm with f = 800 px the print is imaged at 1 px per mm, edges at fractions of a pixel.
    Pose camera_from_board;
    camera_from_board.R = angle_axis_to_rotation(Eigen::Vector3d(0, 0, turn_deg * M_PI / 180));
    camera_from_board.t = Eigen::Vector3d(-40.3, -29.8, 800);
    const cv::Mat image = render_board(rays, camera_from_board, board, sensor, 1);
    const Eigen::Matrix3d Rt = camera_from_board.R.transpose();
    auto print_value = [&](double u, double v) {  // pixel position -> print radiance
      const Eigen::Vector3d ray((u - intr.p[kCx]) / 800, (v - intr.p[kCy]) / 800, 1);
      const Eigen::Vector3d dir = Rt * ray, C = -(Rt * camera_from_board.t);
      const double X = C.x() - C.z() / dir.z() * dir.x(), Y = C.y() - C.z() / dir.z() * dir.y();
      const double a = std::floor(X / 20), b = std::floor(Y / 20);
      if (a < -1 || a > 4 || b < -1 || b > 3)
        return X >= -40 && X < 120 && Y >= -40 && Y < 100 ? 220.0 : 90.0;
      return square_is_black(static_cast<int>(a), static_cast<int>(b)) ? 20.0 : 220.0;
    };
    double worst = 0;
    int edge_pixels = 0;
    for (int v = 40; v < 260; v += 3) {
      for (int u = 40; u < 360; u += 3) {
        const double c00 = print_value(u - 0.5, v - 0.5), c11 = print_value(u + 0.5, v + 0.5);
        const double c10 = print_value(u + 0.5, v - 0.5), c01 = print_value(u - 0.5, v + 0.5);
        if (c00 == c11 && c00 == c10 && c00 == c01) continue;
        double sum = 0;
        for (int j = 0; j < 256; ++j)
          for (int i = 0; i < 256; ++i)
            sum += print_value(u - 0.5 + (i + 0.5) / 256, v - 0.5 + (j + 0.5) / 256);
        worst = std::max(worst, std::abs(image.at<std::uint8_t>(v, u) - sum / 65536));
        ++edge_pixels;
      }
    }
    EXPECT_GT(edge_pixels, 100) << turn_deg;
    EXPECT_LT(worst, 0.6) << "turn " << turn_deg << " deg";  // 8-bit rounding: 0.5 DN
    std::printf("turn %.3f deg: %d edge pixels, worst deviation from the exact coverage %.3f DN\n", turn_deg,
                edge_pixels, worst);
  }
}

// The one full-size frame: the paper's 2592x2048 camera behind 4 mm of glass.
TEST(BoardRendererFullSizeTest, BackCameraCornersMatchAtFullSize) {
  const SimRig rig = generate_sim_rig(test::sim_test_rig({Side::kFront, Side::kBack}, 2592, 2048), 3);
  SimRng rng(4);
  const Pose camera_from_board =
      rig.cameras[1].camera_from_master * sample_global_board_poses(rig, 1, rng)[0];
  const PixelRays rays(rig.cameras[1].intrinsics);
  const cv::Mat image = render_board(rays, camera_from_board, board_appearance(rig), SensorOptions{}, 9);
  DetectorOptions opt;
  opt.cols = rig.cols;
  opt.rows = rig.rows;
  opt.side = Side::kBack;
  const BoardDetection det = detect_board(image, opt);
  ASSERT_TRUE(det.found) << det.reason;
  double sum = 0;
  for (int j = 0; j < rig.rows; ++j) {
    for (int i = 0; i < rig.cols; ++i) {
      const Eigen::Vector2d truth =
          project(rig, 1, camera_from_board, Eigen::Vector3d(i * rig.square_mm, j * rig.square_mm, 0));
      const cv::Point2f& got = det.corners[corner_id(i, j, rig.cols)];
      sum += std::hypot(got.x - truth.x(), got.y - truth.y());
    }
  }
  const double mean = sum / (rig.cols * rig.rows);
  std::printf("cam2 (back, 2592x2048): mean corner error %.4f px\n", mean);
  EXPECT_LE(mean, 0.05);
}

// Ignoring the glass would move a back camera's corners by pixels: the test above can fail.
TEST_F(BoardRendererTest, GlassShiftsTheBackCamerasImage) {
  SimRng rng(8);
  const Pose camera_from_board =
      rig.cameras[2].camera_from_master * sample_global_board_poses(rig, 1, rng)[0];
  const PixelRays rays(rig.cameras[2].intrinsics);
  BoardAppearance with_glass = board_appearance(rig), no_glass = board_appearance(rig);
  no_glass.thickness_mm = 0;
  SensorOptions clean;
  clean.read_noise_dn = 0;
  const cv::Mat a = render_board(rays, camera_from_board, with_glass, clean, 1);
  const cv::Mat b = render_board(rays, camera_from_board, no_glass, clean, 1);
  EXPECT_GT(cv::norm(a, b, cv::NORM_L1) / a.total(), 1.0);
}

TEST_F(BoardRendererTest, SameSeedGivesIdenticalBytesWithAnyThreadCount) {
  SimRng rng(3);
  const Pose camera_from_board =
      rig.cameras[3].camera_from_master * sample_global_board_poses(rig, 1, rng)[0];
  const PixelRays rays(rig.cameras[3].intrinsics);
  SensorOptions sensor;
  sensor.reflections = 2;
  sensor.vignetting = 0.2;
  cv::Mat one, two, other;
  tbb::task_arena(1).execute(
      [&] { one = render_board(rays, camera_from_board, board_appearance(rig), sensor, 77); });
  tbb::task_arena(2).execute(
      [&] { two = render_board(rays, camera_from_board, board_appearance(rig), sensor, 77); });
  other = render_board(rays, camera_from_board, board_appearance(rig), sensor, 78);
  ASSERT_EQ(one.size(), two.size());
  EXPECT_EQ(cv::countNonZero(one != two), 0);
  EXPECT_GT(cv::countNonZero(one != other), 0);
}

// A noise-free Bayer frame carries the filters' responses: on the white margin, R and B sites are
// darker than G sites by the documented gains.
TEST_F(BoardRendererTest, BayerMosaicIsRggb) {
  SimRng rng(3);
  const Pose camera_from_board =
      rig.cameras[0].camera_from_master * sample_global_board_poses(rig, 1, rng)[0];
  const PixelRays rays(rig.cameras[0].intrinsics);
  SensorOptions sensor;
  sensor.read_noise_dn = 0;
  sensor.bayer = true;
  const BoardAppearance board = board_appearance(rig);
  const cv::Mat img = render_board(rays, camera_from_board, board, sensor, 1);
  // The outer corner square (-1, -1) is black, so the margin just outside it is white.
  const double x = -rig.square_mm - 0.5 * rig.margin_mm, y = -rig.square_mm - 0.5 * rig.margin_mm;
  const Eigen::Vector2d px = project(rig, 0, camera_from_board, Eigen::Vector3d(x, y, 0));
  const int u = static_cast<int>(px.x()) & ~1, v = static_cast<int>(px.y()) & ~1;
  EXPECT_NEAR(img.at<std::uint8_t>(v, u), 0.85 * board.white_dn, 1.5);          // R
  EXPECT_NEAR(img.at<std::uint8_t>(v, u + 1), board.white_dn, 1.5);             // G
  EXPECT_NEAR(img.at<std::uint8_t>(v + 1, u + 1), 0.70 * board.white_dn, 1.5);  // B
}

TEST_F(BoardRendererTest, CameraInsideTheGlassIsRefused) {
  Pose inside;
  inside.t = Eigen::Vector3d(0, 0, -2);  // camera centre at z = 2 mm, inside 4 mm of glass
  const PixelRays rays(rig.cameras[0].intrinsics);
  EXPECT_THROW(render_board(rays, inside, board_appearance(rig), SensorOptions{}, 1), std::invalid_argument);
}

}  // namespace
}  // namespace rigcal
