#pragma once
// A ray through a plane-parallel glass plate, exact: where a camera's pinhole sees a point that lies
// behind the plate (docs/measurement.md, "Through the glass"). The solve's eq. (9) is the case
// of a point on the glass's far face; measuring needs points anywhere near it, since a triangulated
// corner is only close to the print.
//
// In the plate frame the plate fills 0 <= z <= d, the camera centre C is at z > d and the point P
// is behind the plate, at z <= 0 (the board's print face is z = 0). In the plane of incidence
// through P and C the ray crosses air below the plate (height h_b = -P_z), glass (d) and air above
// it (h_a = C_z - d). Air on both sides makes the two air segments parallel, so the ray is the
// single-interface ray of refractive_projection.h with the two air heights added: with rho the
// horizontal distance |(C - P)_xy| and s the share of it crossed inside the glass, Snell's law reads
//   g(s) = n s / sqrt(s^2 rho^2 + d^2) - (1 - s) / sqrt((1 - s)^2 rho^2 + (h_a + h_b)^2) = 0,
// and the ray leaves the plate's face z = d at
//   Q = P_xy + (s + (1 - s) h_b / (h_a + h_b)) (C - P)_xy.
// The camera sees P along C -> Q. A point a little inside the glass (P_z > 0: a print corner
// triangulated with noise) gets the same formula's smooth continuation, exact at P_z = 0, so that a
// solve over P sees no kink where the truth lies.

#include <Eigen/Core>

#include "rigcal/calib/geometry/refractive_projection.h"

namespace rigcal {

// Q of the ray from P (plate frame, behind the plate) to C (z > d) through a plate of thickness d
// and index n. False (Q untouched) when C is not above the plate or P is not below C's face.
template <typename T>
bool plate_exit_point(const Eigen::Matrix<T, 3, 1>& C, const Eigen::Matrix<T, 3, 1>& P, const T& n,
                      const T& d, Eigen::Matrix<T, 3, 1>* Q) {
  const T h_above = C(2) - d;
  const T h_below = -P(2);
  const T h_air = h_above + h_below;
  if (!(scalar_value(h_above) > 0) || !(scalar_value(h_air) > 0)) return false;
  const T dx = C(0) - P(0);
  const T dy = C(1) - P(1);
  const T rho2 = dx * dx + dy * dy;
  T s;
  if (!interface_fraction(rho2, h_air, d, n, &s)) return false;
  const T f = s + (T(1) - s) * h_below / h_air;
  (*Q)(0) = P(0) + f * dx;
  (*Q)(1) = P(1) + f * dy;
  (*Q)(2) = d;
  return true;
}

}  // namespace rigcal
