#pragma once
// The camera model of the paper's eqs (1)-(5): a pinhole with skew and OpenCV's distortion
// [k1, k2, p1, p2, k3] (the paper's radial k1, k2, k5 and tangential k3, k4).
//
// Intrinsic parameter block (10 doubles, the layout Ceres optimises):
//   [fx, fy, cx, cy, skew, k1, k2, p1, p2, k3]
// so that, with (x, y) the normalised image point X_c/Z_c, Y_c/Z_c,
//   r^2 = x^2 + y^2,  a = 1 + k1 r^2 + k2 r^4 + k3 r^6
//   x_d = a x + 2 p1 x y + p2 (r^2 + 2 x^2)
//   y_d = a y + p1 (r^2 + 2 y^2) + 2 p2 x y                                   (eqs 3-5)
//   u = fx x_d + skew y_d + cx,   v = fy y_d + cy                             (eq. 2)
// Templated on the scalar so Ceres autodiff differentiates it.

#include <Eigen/Core>
#include <array>

namespace rigcal {

enum IntrinsicIndex { kFx = 0, kFy, kCx, kCy, kSkew, kK1, kK2, kP1, kP2, kK3, kNumIntrinsics };

struct CameraIntrinsics {
  std::array<double, kNumIntrinsics> p{};
  int width = 0;
  int height = 0;

  Eigen::Matrix3d K() const;
  std::array<double, 5> dist() const { return {p[kK1], p[kK2], p[kP1], p[kP2], p[kK3]}; }
  static CameraIntrinsics from_K_dist(const Eigen::Matrix3d& K, const std::array<double, 5>& dist, int width,
                                      int height);
};

// Eqs (3)-(5): distorts a normalised point.
template <typename T>
Eigen::Matrix<T, 2, 1> distort_normalized(const T* intr, const Eigen::Matrix<T, 2, 1>& xn) {
  const T& x = xn(0);
  const T& y = xn(1);
  const T r2 = x * x + y * y;
  const T radial = T(1) + r2 * (intr[kK1] + r2 * (intr[kK2] + r2 * intr[kK3]));
  const T xy = x * y;
  return {x * radial + T(2) * intr[kP1] * xy + intr[kP2] * (r2 + T(2) * x * x),
          y * radial + intr[kP1] * (r2 + T(2) * y * y) + T(2) * intr[kP2] * xy};
}

// Eq. (2) after distortion: normalised point to pixel.
template <typename T>
Eigen::Matrix<T, 2, 1> normalized_to_pixel(const T* intr, const Eigen::Matrix<T, 2, 1>& xn) {
  const Eigen::Matrix<T, 2, 1> d = distort_normalized(intr, xn);
  return {intr[kFx] * d(0) + intr[kSkew] * d(1) + intr[kCx], intr[kFy] * d(1) + intr[kCy]};
}

// Projects a point in camera coordinates; false (output untouched) when it is not in front of
// the camera, so callers report a failure instead of propagating a NaN.
template <typename T>
bool project_camera_point(const T* intr, const Eigen::Matrix<T, 3, 1>& Xc, Eigen::Matrix<T, 2, 1>* px) {
  if (!(Xc(2) > T(0))) return false;
  *px = normalized_to_pixel(intr, Eigen::Matrix<T, 2, 1>(Xc(0) / Xc(2), Xc(1) / Xc(2)));
  return true;
}

// project_camera_point<double> and, when J is given, d pixel / d Xc (eqs 1-5 differentiated by
// hand: the closed-form Jacobian of the global solve, closed_form_reprojection_cost.h, which calls it per
// corner and evaluation, hence inline).
inline bool project_camera_point_with_jacobian(const double* k, const Eigen::Vector3d& Xc,
                                               Eigen::Vector2d* px, Eigen::Matrix<double, 2, 3>* J) {
  if (!project_camera_point<double>(k, Xc, px)) return false;
  if (!J) return true;
  const double iz = 1 / Xc.z();
  const double x = Xc.x() * iz, y = Xc.y() * iz;
  const double r2 = x * x + y * y;
  const double radial = 1 + r2 * (k[kK1] + r2 * (k[kK2] + r2 * k[kK3]));
  const double dradial = k[kK1] + r2 * (2 * k[kK2] + 3 * r2 * k[kK3]);  // d radial / d r2
  const double cross = 2 * x * y * dradial + 2 * k[kP1] * x + 2 * k[kP2] * y;
  Eigen::Matrix2d dd;  // d(x_d, y_d) / d(x, y), eqs (3)-(5)
  dd << radial + 2 * x * x * dradial + 2 * k[kP1] * y + 6 * k[kP2] * x, cross, cross,
      radial + 2 * y * y * dradial + 6 * k[kP1] * y + 2 * k[kP2] * x;
  Eigen::Matrix<double, 2, 3> dn;  // d(x, y) / dXc
  dn << iz, 0, -x * iz, 0, iz, -y * iz;
  Eigen::Matrix2d Kp;  // eq. (2)
  Kp << k[kFx], k[kSkew], 0, k[kFy];
  *J = Kp * dd * dn;
  return true;
}

// d pixel / d intrinsics (2 x 10, the block's layout) of a point in front of the camera: eq. (2)
// is linear in fx, fy, cx, cy, skew, and eqs (3)-(5) are linear in the distortion coefficients.
inline Eigen::Matrix<double, 2, kNumIntrinsics> projection_intrinsics_jacobian(const double* k,
                                                                               const Eigen::Vector3d& Xc) {
  const double x = Xc.x() / Xc.z(), y = Xc.y() / Xc.z();
  const double r2 = x * x + y * y, r4 = r2 * r2, r6 = r4 * r2;
  const Eigen::Vector2d d = distort_normalized<double>(k, Eigen::Vector2d(x, y));
  Eigen::Matrix<double, 2, 5> dd;  // d(x_d, y_d) / d(k1, k2, p1, p2, k3)
  dd << x * r2, x * r4, 2 * x * y, r2 + 2 * x * x, x * r6, y * r2, y * r4, r2 + 2 * y * y, 2 * x * y, y * r6;
  Eigen::Matrix<double, 2, kNumIntrinsics> J = Eigen::Matrix<double, 2, kNumIntrinsics>::Zero();
  J(0, kFx) = d.x();
  J(0, kSkew) = d.y();
  J(0, kCx) = 1;
  J(1, kFy) = d.y();
  J(1, kCy) = 1;
  Eigen::Matrix2d Kp;
  Kp << k[kFx], k[kSkew], 0, k[kFy];
  J.rightCols<5>() = Kp * dd;
  return J;
}

// Inverse of normalized_to_pixel by Newton's method on the distortion; converges to ~1e-14 for
// any lens whose distortion is monotonic over the image. Returns false if it does not converge.
bool pixel_to_normalized(const double* intr, const Eigen::Vector2d& px, Eigen::Vector2d* xn);

}  // namespace rigcal
