// The views' error fields (view_error_field.h) on the synthetic paper rig (four cameras, 20 global
// sets, 0.1 px of corner noise), with a known affine field of tau per coefficient added to every
// view: the solve recovers tau from its residuals, and the covariance that carries it is honest
// where the corners' noise alone is not. Without a field, tau comes out near zero.
#include "rigcal/calib/solve/view_error_field.h"

#include <gtest/gtest.h>

#include <random>

#include "rigcal/calib/geometry/pose.h"
#include "rigcal/calib/solve/rig_calibration.h"
#include "support/synthetic_rig.h"

namespace rigcal {
namespace {

using testing::four_camera_rig;
using testing::make_synthetic_rig;
using testing::SyntheticRig;

SyntheticRig rig_with_fields(double tau, unsigned seed) {
  SyntheticRig rig = make_synthetic_rig(four_camera_rig(0.1, seed));
  std::mt19937 rng(seed + 1000);
  std::normal_distribution<double> coefficient(0, tau);
  for (RigObservation& obs : rig.problem.observations) {
    const Eigen::MatrixXd B = view_field_basis(obs.pixels);
    Eigen::VectorXd c(6);
    for (int i = 0; i < 6; ++i) c(i) = coefficient(rng);
    const Eigen::VectorXd shift = B * c;
    for (std::size_t k = 0; k < obs.pixels.size(); ++k) {
      obs.pixels[k] += shift.segment<2>(2 * static_cast<Eigen::Index>(k));
    }
  }
  return rig;
}

// Squared Mahalanobis distance of every non-master camera's pose error, at the solution's
// covariance: chi-square with 6 degrees of freedom (mean 6) when the covariance is honest.
std::vector<double> pose_distances(const RigSolution& s, const SyntheticRig& rig) {
  std::vector<double> d2;
  for (int k = 0; k < static_cast<int>(rig.problem.cameras.size()); ++k) {
    if (k == rig.problem.master) continue;
    const std::array<double, 6> e = pose_to_params(s.state.camera_from_master[k]);
    const std::array<double, 6> t = pose_to_params(rig.truth.camera_from_master[k]);
    Eigen::Matrix<double, 6, 1> err;
    for (int i = 0; i < 6; ++i) err(i) = e[static_cast<std::size_t>(i)] - t[static_cast<std::size_t>(i)];
    d2.push_back(err.dot(s.covariance.camera_pose(k).ldlt().solve(err)));
  }
  return d2;
}

// The product accumulated a corner at a time is B_v^T X of the explicit basis.
TEST(ViewErrorField, TheProductOfCornersAtATimeIsTheBasisTimesTheRows) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> pixel(0, 2000), value(-1, 1);
  std::vector<Eigen::Vector2d> pixels(30);
  for (Eigen::Vector2d& p : pixels) p = Eigen::Vector2d(pixel(rng), pixel(rng));
  Eigen::MatrixXd X(60, 4);
  for (Eigen::Index i = 0; i < X.size(); ++i) X(i) = value(rng);
  ViewFieldProduct product(4);
  for (std::size_t k = 0; k < pixels.size(); ++k) {
    const Eigen::Index row = 2 * static_cast<Eigen::Index>(k);
    product.add(pixels[k], X.row(row), X.row(row + 1));
  }
  const Eigen::MatrixXd expected = view_field_basis(pixels).transpose() * X;
  EXPECT_LT((product.product() - expected).cwiseAbs().maxCoeff(), 1e-9 * expected.cwiseAbs().maxCoeff());
}

TEST(ViewErrorField, TauIsRecoveredFromTheResiduals) {
  for (unsigned seed : {1u, 2u, 3u}) {
    const SyntheticRig rig = rig_with_fields(0.02, seed);
    const RigSolution s = calibrate_rig(rig.problem, RigSolveOptions{});
    EXPECT_NEAR(s.covariance.view_field_px, 0.02, 0.005) << "seed " << seed;
    EXPECT_NEAR(s.covariance.noise_px, 0.1, 0.01) << "seed " << seed;
  }
}

TEST(ViewErrorField, IndependentNoiseAloneGivesNearlyNone) {
  const SyntheticRig rig = rig_with_fields(0, 4);
  const RigSolution s = calibrate_rig(rig.problem, RigSolveOptions{});
  EXPECT_LT(s.covariance.view_field_px, 0.004);
}

TEST(ViewErrorField, TheCovarianceCarryingTheFieldsIsHonest) {
  double with_fields = 0, noise_only = 0;
  int n = 0;
  for (unsigned seed = 11; seed < 23; ++seed) {
    const SyntheticRig rig = rig_with_fields(0.02, seed);
    RigSolveOptions options;
    for (double d2 : pose_distances(calibrate_rig(rig.problem, options), rig)) {
      with_fields += d2;
      ++n;
    }
    options.view_error_fields = false;
    for (double d2 : pose_distances(calibrate_rig(rig.problem, options), rig)) noise_only += d2;
  }
  with_fields /= n;
  noise_only /= n;
  std::printf(
      "mean squared Mahalanobis distance of the camera poses (chi-square 6: 6), %d poses: %.2f with the "
      "fields, %.2f with the corners' noise alone\n",
      n, with_fields, noise_only);
  EXPECT_GT(with_fields, 6 * 0.7);
  EXPECT_LT(with_fields, 6 * 1.35);
  EXPECT_GT(noise_only, 2 * with_fields);
}

}  // namespace
}  // namespace rigcal
