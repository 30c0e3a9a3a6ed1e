#include "rigcal/calib/geometry/camera_model.h"

#include <Eigen/LU>
#include <cmath>

namespace rigcal {

Eigen::Matrix3d CameraIntrinsics::K() const {
  Eigen::Matrix3d K;
  K << p[kFx], p[kSkew], p[kCx], 0, p[kFy], p[kCy], 0, 0, 1;
  return K;
}

CameraIntrinsics CameraIntrinsics::from_K_dist(const Eigen::Matrix3d& K, const std::array<double, 5>& dist,
                                               int width, int height) {
  CameraIntrinsics c;
  c.p = {K(0, 0), K(1, 1), K(0, 2), K(1, 2), K(0, 1), dist[0], dist[1], dist[2], dist[3], dist[4]};
  c.width = width;
  c.height = height;
  return c;
}

bool pixel_to_normalized(const double* intr, const Eigen::Vector2d& px, Eigen::Vector2d* xn) {
  // Undo K exactly, then invert the distortion by Newton's method with its analytic Jacobian.
  const double yd = (px(1) - intr[kCy]) / intr[kFy];
  const double xd = (px(0) - intr[kCx] - intr[kSkew] * yd) / intr[kFx];
  const Eigen::Vector2d target(xd, yd);
  Eigen::Vector2d x = target;
  for (int iter = 0; iter < 50; ++iter) {
    const double r2 = x.squaredNorm();
    const double k1 = intr[kK1], k2 = intr[kK2], k3 = intr[kK3], p1 = intr[kP1], p2 = intr[kP2];
    const double a = 1 + r2 * (k1 + r2 * (k2 + r2 * k3));
    const double da = k1 + r2 * (2 * k2 + 3 * k3 * r2);  // d a / d r2
    const Eigen::Vector2d f = distort_normalized(intr, x) - target;
    if (f.norm() < 1e-15) {
      *xn = x;
      return true;
    }
    Eigen::Matrix2d J;
    J(0, 0) = a + 2 * x(0) * x(0) * da + 2 * p1 * x(1) + 6 * p2 * x(0);
    J(0, 1) = 2 * x(0) * x(1) * da + 2 * p1 * x(0) + 2 * p2 * x(1);
    J(1, 0) = 2 * x(0) * x(1) * da + 2 * p1 * x(0) + 2 * p2 * x(1);
    J(1, 1) = a + 2 * x(1) * x(1) * da + 6 * p1 * x(1) + 2 * p2 * x(0);
    const Eigen::Vector2d step = J.partialPivLu().solve(f);
    if (!step.allFinite()) return false;
    x -= step;
  }
  const Eigen::Vector2d f = distort_normalized(intr, x) - target;
  if (f.norm() < 1e-12) {
    *xn = x;
    return true;
  }
  return false;
}

}  // namespace rigcal
