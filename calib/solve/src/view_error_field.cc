#include "rigcal/calib/solve/view_error_field.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <map>

#include "rigcal/calib/solve/rig_calibration.h"

namespace rigcal {

Eigen::MatrixXd view_field_basis(const std::vector<Eigen::Vector2d>& pixels) {
  const Eigen::Index n = static_cast<Eigen::Index>(pixels.size());
  Eigen::MatrixXd B = Eigen::MatrixXd::Zero(2 * n, 6);
  if (n == 0) return B;
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const Eigen::Vector2d& p : pixels) mean += p;
  mean /= static_cast<double>(n);
  double spread = 0;
  for (const Eigen::Vector2d& p : pixels) spread += (p - mean).squaredNorm();
  const double rho = std::sqrt(spread / static_cast<double>(n));
  if (!(rho > 0)) return B;
  for (Eigen::Index k = 0; k < n; ++k) {
    const Eigen::Vector2d u = (pixels[static_cast<std::size_t>(k)] - mean) / rho;
    B(2 * k, 0) = 1;
    B(2 * k + 1, 1) = 1;
    B(2 * k, 2) = u.x();
    B(2 * k, 3) = u.y();
    B(2 * k + 1, 4) = u.x();
    B(2 * k + 1, 5) = u.y();
  }
  return B;
}

void ViewFieldProduct::add(const Eigen::Vector2d& pixel, const Eigen::Ref<const Eigen::RowVectorXd>& x_row,
                           const Eigen::Ref<const Eigen::RowVectorXd>& y_row) {
  ++corners_;
  sum_p_ += pixel;
  sum_p2_ += pixel.squaredNorm();
  sums_.row(0) += x_row;
  sums_.row(1) += pixel.x() * x_row;
  sums_.row(2) += pixel.y() * x_row;
  sums_.row(3) += y_row;
  sums_.row(4) += pixel.x() * y_row;
  sums_.row(5) += pixel.y() * y_row;
}

Eigen::MatrixXd ViewFieldProduct::product() const {
  if (corners_ < 2) return {};
  const Eigen::Vector2d mean = sum_p_ / corners_;
  const double rho = std::sqrt(std::max(0.0, sum_p2_ / corners_ - mean.squaredNorm()));
  if (!(rho > 0)) return {};
  // Rows as view_field_basis's columns: shift x, shift y, then x and y of (p - mean) / rho into x,
  // then into y.
  Eigen::MatrixXd G(6, sums_.cols());
  G.row(0) = sums_.row(0);
  G.row(1) = sums_.row(3);
  G.row(2) = (sums_.row(1) - mean.x() * sums_.row(0)) / rho;
  G.row(3) = (sums_.row(2) - mean.y() * sums_.row(0)) / rho;
  G.row(4) = (sums_.row(4) - mean.x() * sums_.row(3)) / rho;
  G.row(5) = (sums_.row(5) - mean.y() * sums_.row(3)) / rho;
  return G;
}

double estimate_view_field_px(const RigProblem& problem, const std::vector<ObservationResiduals>& global,
                              const std::vector<std::vector<bool>>& excluded,
                              const std::vector<bool>& excluded_view, double noise_px) {
  auto used = [&](std::size_t o) {
    return o < global.size() && !(o < excluded_view.size() && excluded_view[o]);
  };
  std::map<int, int> views_of_set, views_of_camera;
  for (std::size_t o = 0; o < problem.observations.size(); ++o) {
    if (!used(o)) continue;
    ++views_of_set[problem.observations[o].set];
    ++views_of_camera[problem.observations[o].camera];
  }
  double excess = 0;  // of (|c_v|^2 - the noise's part) / (6 f_v), summed over the views
  int counted = 0;
  for (std::size_t o = 0; o < problem.observations.size(); ++o) {
    if (!used(o)) continue;
    const RigObservation& obs = problem.observations[o];
    const int K = views_of_set[obs.set], S = views_of_camera[obs.camera];
    const double f = 1.0 - 1.0 / K - 1.0 / S;
    if (K < 2 || f <= 0) continue;
    std::vector<Eigen::Vector2d> pixels, residuals;
    for (std::size_t k = 0; k < obs.pixels.size() && k < global[o].after.size(); ++k) {
      if ((!excluded.empty() && excluded[o][k]) || !global[o].projected[k]) continue;
      pixels.push_back(obs.pixels[k]);
      residuals.push_back(global[o].after[k]);
    }
    if (pixels.size() < 12) continue;
    const Eigen::MatrixXd B = view_field_basis(pixels);
    const Eigen::Map<const Eigen::VectorXd> r(residuals[0].data(),
                                              2 * static_cast<Eigen::Index>(residuals.size()));
    const Eigen::LDLT<Eigen::MatrixXd> BtB(B.transpose() * B);
    if (BtB.info() != Eigen::Success) continue;
    const Eigen::VectorXd c = BtB.solve(B.transpose() * r);
    const double noise_part = noise_px * noise_px * BtB.solve(Eigen::MatrixXd::Identity(6, 6)).trace();
    excess += (c.squaredNorm() - noise_part) / (6 * f);
    ++counted;
  }
  return counted > 0 && excess > 0 ? std::sqrt(excess / counted) : 0;
}

}  // namespace rigcal
