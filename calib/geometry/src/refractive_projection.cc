#include "rigcal/calib/geometry/refractive_projection.h"

#include <algorithm>
#include <cmath>

#include "rigcal/calib/geometry/snell.h"

namespace rigcal {

bool solve_interface_fraction(double rho2, double h_air, double h_glass, double n, double* s) {
  if (!std::isfinite(rho2) || !std::isfinite(h_air) || !std::isfinite(h_glass) || !std::isfinite(n))
    return false;
  if (!(h_air > 0) || h_glass < 0 || !(n > 0) || rho2 < 0) return false;
  if (h_glass == 0) {
    *s = 0;
    return true;
  }
  // g(0) < 0 < g(1) and g is increasing: [lo, hi] always brackets the root. Start where the
  // straight ray from the camera would refract (error O(h_glass / h_air)), take Halley steps,
  // bisect whenever a step leaves the bracket. Halley converges cubically: once a step is below
  // 1e-6 relative the new iterate is at machine precision (the test suite checks Snell's law to
  // 1e-12 and the paper's iteration to 1e-9 px over steep and grazing rays).
  double lo = 0, hi = 1;
  double x = h_glass / std::sqrt(n * n * (rho2 + h_air * h_air) - rho2);
  if (!(x > 0 && x < 1)) x = 0.5;
  for (int iter = 0; iter < 200; ++iter) {
    double g = 0, gp = 0, gpp = 0;
    interface_equation_and_derivatives(x, rho2, h_air, h_glass, n, &g, &gp, &gpp);
    if (g == 0) break;
    if (g < 0) {
      lo = x;
    } else {
      hi = x;
    }
    const double halley = x - 2 * g * gp / (2 * gp * gp - g * gpp);
    if (halley > lo && halley < hi) {
      const double step = std::abs(halley - x);
      x = halley;
      if (step <= 1e-6 * x) break;
    } else {
      x = 0.5 * (lo + hi);
      if (hi - lo <= 4e-16 * hi) break;
    }
  }
  if (!std::isfinite(x)) return false;
  *s = x;
  return true;
}

bool paper_interface_point(const Eigen::Vector3d& C, const Eigen::Vector3d& P, double n, double d,
                           Eigen::Vector3d* Q, int* iterations, const PaperTraceOptions& options) {
  if (!(C.z() > d) || !(n > 0) || P.z() > d || !C.allFinite() || !P.allFinite()) return false;
  const Eigen::Vector3d normal(0, 0, 1);  // towards the camera, against the incident ray
  // Step 1: the straight line from the camera centre to P crosses S1 (z = d).
  const Eigen::Vector3d line = P - C;
  Eigen::Vector3d x1 = C + line * ((d - C.z()) / line.z());
  for (int k = 1; k <= options.max_iterations; ++k) {
    // Step 2: refract r1 (camera -> crossing) into the glass, eq. (8) with eta = 1/n.
    const Eigen::Vector3d r1 = (x1 - C).normalized();
    Eigen::Vector3d r2;
    if (!refract<double>(r1, normal, 1.0 / n, &r2) || !(r2.z() < 0)) return false;
    // Steps 3-4: the ray -r2 from P back to S1.
    const Eigen::Vector3d x1_back = P + (-r2) * ((d - P.z()) / -r2.z());
    // Step 5: converged, or continue from the midpoint.
    const double gap = (x1 - x1_back).norm();
    x1 = 0.5 * (x1 + x1_back);
    if (gap <= options.tolerance_mm) {
      if (iterations) *iterations = k;
      *Q = x1;
      return true;
    }
  }
  return false;
}

bool project_board_point_paper(const double* intrinsics, const double* camera_from_board, Side side, double n,
                               double d, const Eigen::Vector3d& P, Eigen::Vector2d* px,
                               const PaperTraceOptions& options) {
  const CameraFromBoard<double> cam = make_camera_from_board<double>(camera_from_board);
  if (side == Side::kFront || !(d > 0))
    return project_board_point<double>(intrinsics, cam, side, n, d, P, px);
  if (!(cam.centre.z() > d)) return false;
  Eigen::Vector3d Q;
  if (!paper_interface_point(cam.centre, P, n, d, &Q, nullptr, options)) return false;
  return project_camera_point<double>(intrinsics, cam.R * Q + cam.t, px);
}

}  // namespace rigcal
