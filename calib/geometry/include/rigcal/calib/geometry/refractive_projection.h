#pragma once
// The refractive projection f_r of the paper's eq. (9), exact, templated on the scalar so that
// Ceres autodiff gives exact derivatives with respect to the pose, n and d (docs/method.md,
// "Refractive projection").
//
// Geometry, in the board frame: the print is the face z = 0, the glass fills 0 <= z <= d, a front
// camera sits at z < 0 and sees the print directly (eq. 6); a back camera sits at z > d and sees a
// print point P through the glass, refracted once at the face z = d. The ray from P to the camera
// centre C lies in the plane of incidence spanned by the normal z and C - P. With
//   rho^2 = |(C - P)_xy|^2,  h_a = C_z - d (camera above the face),  h_g = d - P_z (glass below it)
// the interface point is Q = (P_xy + s (C - P)_xy, d), s in (0, 1), and Snell's law
// n sin(theta_glass) = sin(theta_air), divided by rho, reads
//   g(s) = n s / sqrt(s^2 rho^2 + h_g^2) - (1 - s) / sqrt((1 - s)^2 rho^2 + h_a^2) = 0,
// with g(0) < 0 < g(1) and g' > 0: exactly one root. g is smooth in rho^2, so normal incidence
// (rho = 0, root s = h_g / (n h_a + h_g)) needs no special case. The root is found in double by a
// bracketed Halley iteration with bisection fallback, to machine precision; for a Jet scalar one
// Newton step is then taken in the Jet type from that root, which by the implicit-function theorem
// gives the exact first derivatives ds/dtheta = -(dg/dtheta) / g'. The camera finally projects Q
// with the ordinary camera model (eqs 1-6).

#include <ceres/jet.h>
#include <ceres/rotation.h>

#include <Eigen/Core>
#include <cmath>

#include "rigcal/calib/formats/rig_config.h"
#include "rigcal/calib/geometry/camera_model.h"

namespace rigcal {

// The double part of a scalar: itself for double, the value of a (nested) Jet.
inline double scalar_value(double x) { return x; }
template <typename T, int N>
double scalar_value(const ceres::Jet<T, N>& x) {
  return scalar_value(x.a);
}

// Snell's law in the plane of incidence, g(s) above.
template <typename T>
T interface_equation(const T& s, const T& rho2, const T& h_air, const T& h_glass, const T& n) {
  using std::sqrt;
  const T u = T(1) - s;
  return n * s / sqrt(s * s * rho2 + h_glass * h_glass) - u / sqrt(u * u * rho2 + h_air * h_air);
}

// g(s), g'(s) and g''(s) together, sharing the square roots (the double solve's inner loop).
inline void interface_equation_and_derivatives(double s, double rho2, double h_air, double h_glass, double n,
                                               double* g, double* dg, double* d2g = nullptr) {
  const double u = 1 - s;
  const double a = s * s * rho2 + h_glass * h_glass;
  const double b = u * u * rho2 + h_air * h_air;
  const double ia = 1 / std::sqrt(a), ib = 1 / std::sqrt(b);
  const double ia3 = ia * ia * ia, ib3 = ib * ib * ib;
  *g = n * s * ia - u * ib;
  *dg = n * h_glass * h_glass * ia3 + h_air * h_air * ib3;
  if (d2g) *d2g = 3 * rho2 * (h_air * h_air * u * ib3 * ib * ib - n * h_glass * h_glass * s * ia3 * ia * ia);
}

// The root s of g in (0, 1) to machine precision; false when the inputs admit none (h_air <= 0,
// h_glass < 0, n <= 0, or non-finite values). h_glass == 0 gives s = 0 (the point is on the face).
bool solve_interface_fraction(double rho2, double h_air, double h_glass, double n, double* s);

// The root s of g in T: solved in double, then one implicit-function step in T, which keeps the
// value (g(s0) = 0) and makes the derivatives exact, ds/dtheta = -(dg/dtheta) / g'. g' is needed
// only as a number: its own derivative multiplies g(s0), which is zero to rounding. False as
// solve_interface_fraction.
template <typename T>
bool interface_fraction(const T& rho2, const T& h_air, const T& h_glass, const T& n, T* s) {
  double s0 = 0;
  if (!solve_interface_fraction(scalar_value(rho2), scalar_value(h_air), scalar_value(h_glass),
                                scalar_value(n), &s0)) {
    return false;
  }
  *s = T(s0);
  if (s0 > 0) {
    double g0 = 0, dg = 0;
    interface_equation_and_derivatives(s0, scalar_value(rho2), scalar_value(h_air), scalar_value(h_glass),
                                       scalar_value(n), &g0, &dg);
    *s = *s - interface_equation(*s, rho2, h_air, h_glass, n) / dg;
  }
  return true;
}

// The interface point Q on z = d of the ray from board point P (0 <= P_z <= d) to a camera centre
// C at z > d, both in the board frame. False (Q untouched) when C is not above the glass.
template <typename T>
bool refractive_interface_point(const Eigen::Matrix<T, 3, 1>& C, const Eigen::Matrix<T, 3, 1>& P, const T& n,
                                const T& d, Eigen::Matrix<T, 3, 1>* Q) {
  const T h_air = C(2) - d;
  const T h_glass = d - P(2);
  const T dx = C(0) - P(0);
  const T dy = C(1) - P(1);
  const T rho2 = dx * dx + dy * dy;
  T s;
  if (!interface_fraction(rho2, h_air, h_glass, n, &s)) return false;
  (*Q)(0) = P(0) + s * dx;
  (*Q)(1) = P(1) + s * dy;
  (*Q)(2) = d;
  return true;
}

// The R and t of a Ceres pose block [angle-axis(3), t(3)] of a transform X_to = R X_from + t
// (docs/method.md, section 1).
template <typename T>
void pose_block_rt(const T* pose, Eigen::Matrix<T, 3, 3>* R, Eigen::Matrix<T, 3, 1>* t) {
  ceres::AngleAxisToRotationMatrix(pose, ceres::ColumnMajorAdapter3x3(R->data()));
  *t = Eigen::Matrix<T, 3, 1>(pose[3], pose[4], pose[5]);
}

// The camera_from_board transform of one view (X_camera = R X_board + t) with the camera centre in
// the board frame, computed once per view.
template <typename T>
struct CameraFromBoard {
  Eigen::Matrix<T, 3, 3> R;
  Eigen::Matrix<T, 3, 1> t;
  Eigen::Matrix<T, 3, 1> centre;  // -R^T t
};

template <typename T>
CameraFromBoard<T> make_camera_from_board(const Eigen::Matrix<T, 3, 3>& R, const Eigen::Matrix<T, 3, 1>& t) {
  return {R, t, -(R.transpose() * t)};
}

// From a Ceres pose block of camera_from_board.
template <typename T>
CameraFromBoard<T> make_camera_from_board(const T* pose) {
  Eigen::Matrix<T, 3, 3> R;
  ceres::AngleAxisToRotationMatrix(pose, ceres::ColumnMajorAdapter3x3(R.data()));
  return make_camera_from_board<T>(R, Eigen::Matrix<T, 3, 1>(pose[3], pose[4], pose[5]));
}

// The point the camera's pinhole sees for board point P, in camera coordinates: P itself for a
// front camera (or d == 0), the interface point Q for a back camera. False when the camera is on
// the wrong side of the glass (front: not at z < 0; back: not at z > d).
template <typename T>
bool board_point_in_camera(const CameraFromBoard<T>& cam, Side side, const T& n, const T& d,
                           const Eigen::Matrix<T, 3, 1>& P, Eigen::Matrix<T, 3, 1>* X) {
  if (side == Side::kFront) {
    if (!(cam.centre(2) < T(0))) return false;
    *X = cam.R * P + cam.t;
    return true;
  }
  if (!(cam.centre(2) > d)) return false;
  if (!(scalar_value(d) > 0)) {
    *X = cam.R * P + cam.t;
    return true;
  }
  Eigen::Matrix<T, 3, 1> Q;
  if (!refractive_interface_point<T>(cam.centre, P, n, d, &Q)) return false;
  *X = cam.R * Q + cam.t;
  return true;
}

// Eq. (6) for a front camera (or d == 0), eq. (9) for a back camera. False (px untouched) when the
// camera is on the wrong side of the glass or the point is not in front of it.
template <typename T>
bool project_board_point(const T* intrinsics, const CameraFromBoard<T>& cam, Side side, const T& n,
                         const T& d, const Eigen::Matrix<T, 3, 1>& P, Eigen::Matrix<T, 2, 1>* px) {
  Eigen::Matrix<T, 3, 1> X;
  return board_point_in_camera<T>(cam, side, n, d, P, &X) && project_camera_point<T>(intrinsics, X, px);
}

template <typename T>
bool project_board_point(const T* intrinsics, const T* camera_from_board, Side side, const T& n, const T& d,
                         const Eigen::Matrix<T, 3, 1>& P, Eigen::Matrix<T, 2, 1>* px) {
  return project_board_point<T>(intrinsics, make_camera_from_board<T>(camera_from_board), side, n, d, P, px);
}

// The paper's iterative ray tracing (section 2.2, steps 1-5, eq. 8), the reference the exact
// solution is checked against: start from the straight line C -> P, refract at its crossing of
// the face z = d (eq. 8), trace the refracted direction back from P to the face, and move the
// crossing to the midpoint of the two until they are within tolerance_mm. *iterations receives
// the number of steps taken. False when C is not above the glass or it does not converge.
struct PaperTraceOptions {
  double tolerance_mm = 1e-13;
  int max_iterations = 400;
};
bool paper_interface_point(const Eigen::Vector3d& C, const Eigen::Vector3d& P, double n, double d,
                           Eigen::Vector3d* Q, int* iterations = nullptr,
                           const PaperTraceOptions& options = {});

// project_board_point with the paper's iteration in place of the exact solution.
bool project_board_point_paper(const double* intrinsics, const double* camera_from_board, Side side, double n,
                               double d, const Eigen::Vector3d& P, Eigen::Vector2d* px,
                               const PaperTraceOptions& options = {});

}  // namespace rigcal
