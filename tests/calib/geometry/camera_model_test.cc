#include "rigcal/calib/geometry/camera_model.h"

#include <gtest/gtest.h>

#include <random>

namespace rigcal {
namespace {

CameraIntrinsics barrel_lens() {
  CameraIntrinsics c;
  c.p = {2604.0, 2601.0, 1296.5, 1024.5, 0.7, -0.13, 0.13, 0.0007, -0.0004, 0.01};
  c.width = 2592;
  c.height = 2048;
  return c;
}

TEST(CameraModel, PixelToNormalizedInvertsProjectionOverTheImage) {
  const CameraIntrinsics c = barrel_lens();
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0, c.width), v(0, c.height);
  for (int k = 0; k < 1000; ++k) {
    const Eigen::Vector2d px(u(rng), v(rng));
    Eigen::Vector2d xn;
    ASSERT_TRUE(pixel_to_normalized(c.p.data(), px, &xn));
    const Eigen::Vector2d back = normalized_to_pixel(c.p.data(), xn);
    EXPECT_LT((back - px).norm(), 1e-9);
  }
}

TEST(CameraModel, PinholeProjectionMatchesK) {
  CameraIntrinsics c = barrel_lens();
  for (int k = kK1; k <= kK3; ++k) c.p[k] = 0;
  const Eigen::Vector3d X(30, -20, 400);
  Eigen::Vector2d px;
  ASSERT_TRUE(project_camera_point(c.p.data(), X, &px));
  const Eigen::Vector3d h = c.K() * X;
  EXPECT_NEAR(px(0), h(0) / h(2), 1e-12);
  EXPECT_NEAR(px(1), h(1) / h(2), 1e-12);
}

TEST(CameraModel, PointBehindCameraIsRefused) {
  const CameraIntrinsics c = barrel_lens();
  Eigen::Vector2d px(-1, -1);
  EXPECT_FALSE(project_camera_point(c.p.data(), Eigen::Vector3d(0, 0, -10), &px));
  EXPECT_FALSE(project_camera_point(c.p.data(), Eigen::Vector3d(1, 0, 0), &px));
  EXPECT_EQ(px, Eigen::Vector2d(-1, -1));
}

}  // namespace
}  // namespace rigcal
