#pragma once
// Snell's law in vector form (the paper's eq. 8) for a ray crossing a flat interface.

#include <Eigen/Core>

namespace rigcal {

// Refracts the unit direction `incident` at an interface with unit normal `normal` pointing back
// towards the incident side (normal . incident < 0), going from index n1 into index n2 with
// eta = n1 / n2:
//   t = eta i + (eta cos_i - cos_t) N,  cos_i = -N . i,  cos_t = sqrt(1 - eta^2 (1 - cos_i^2))
// Returns false on total internal reflection.
template <typename T>
bool refract(const Eigen::Matrix<T, 3, 1>& incident, const Eigen::Matrix<T, 3, 1>& normal, const T& eta,
             Eigen::Matrix<T, 3, 1>* transmitted) {
  using std::sqrt;
  const T cos_i = -normal.dot(incident);
  const T sin2_t = eta * eta * (T(1) - cos_i * cos_i);
  if (sin2_t > T(1)) return false;
  const T cos_t = sqrt(T(1) - sin2_t);
  *transmitted = eta * incident + (eta * cos_i - cos_t) * normal;
  return true;
}

}  // namespace rigcal
