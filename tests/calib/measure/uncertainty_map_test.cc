// The uncertainty maps against Monte Carlo: a camera's projection sigma against the scatter of the
// projections of the same point under calibrations drawn from the covariance; a pair's 3D sigma
// where both cameras see, empty where one does not.

#include "rigcal/calib/measure/uncertainty_map.h"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <random>

#include "rigcal/calib/measure/rig_point_projection.h"
#include "support/solved_rig.h"

namespace rigcal {
namespace {

const testing::SolvedRig& solved() {
  static const testing::SolvedRig rig =
      testing::solve_rig_jointly(testing::distorted_four_camera_rig(0.2, 5));
  return rig;
}

TEST(UncertaintyMap, ProjectionSigmaMatchesTheScatterOfSampledCalibrations) {
  const MeasurementRig rig = measurement_rig(solved().calibration, "solved");
  ASSERT_TRUE(rig.has_covariance);
  for (int camera : {1, 2}) {
    const Eigen::MatrixXd map = projection_uncertainty(rig, camera, 350, 4, 3);
    ASSERT_EQ(map.rows(), 3);
    ASSERT_EQ(map.cols(), 4);
    const MeasurementCamera& c = rig.cameras[static_cast<std::size_t>(camera)];
    const int first = kCameraParameters * camera;
    const Eigen::MatrixXd sigma = rig.covariance.block(first, first, kCameraParameters, kCameraParameters);
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(sigma);
    const Eigen::MatrixXd L = eig.eigenvectors() * eig.eigenvalues().cwiseMax(0).cwiseSqrt().asDiagonal();
    std::mt19937 rng(3);
    std::normal_distribution<double> unit(0, 1);
    const Pose pose = params_to_pose(c.camera_from_master.data());
    for (int row = 0; row < 3; ++row) {
      for (int col = 0; col < 4; ++col) {
        const Eigen::Vector2d px((col + 0.5) * c.width / 4, (row + 0.5) * c.height / 3);
        Eigen::Vector2d xn;
        ASSERT_TRUE(pixel_to_normalized(c.intrinsics.data(), px, &xn));
        const Eigen::Vector3d X = pose.inverse() * (Eigen::Vector3d(xn.x(), xn.y(), 1) * 350);
        Eigen::Matrix2d scatter = Eigen::Matrix2d::Zero();
        const int samples = 2000;
        for (int n = 0; n < samples; ++n) {
          Eigen::VectorXd z(kCameraParameters);
          for (int i = 0; i < kCameraParameters; ++i) z(i) = unit(rng);
          const Eigen::VectorXd theta = L * z;
          std::array<double, kPoseParameters> p;
          std::array<double, kNumIntrinsics> k;
          for (int i = 0; i < kPoseParameters; ++i) p[i] = c.camera_from_master[i] + theta(i);
          for (int i = 0; i < kNumIntrinsics; ++i) k[i] = c.intrinsics[i] + theta(kPoseParameters + i);
          Eigen::Vector2d q;
          ASSERT_TRUE(project_rig_point<double>(k.data(), p.data(), Side::kFront, nullptr, 1.0, 0.0, X, &q));
          scatter += (q - px) * (q - px).transpose();
        }
        scatter /= samples;
        const double observed =
            std::sqrt(Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(scatter).eigenvalues()(1));
        EXPECT_NEAR(observed / map(row, col), 1.0, 0.1)
            << "camera " << camera << " cell " << col << "," << row;
      }
    }
  }
}

TEST(UncertaintyMap, PairSigmaWhereBothSeeAndNoneWhereOneDoesNot) {
  const MeasurementRig rig = measurement_rig(solved().calibration, "solved");
  const Pose board = solved().solution.state.master_from_board[0];
  const PlaneMap seen = pair_uncertainty_map(rig, 0, 1, board, 0, 156, 0, 144, 6);
  for (Eigen::Index i = 0; i < seen.sigma_mm.size(); ++i) {
    EXPECT_TRUE(std::isfinite(seen.sigma_mm.data()[i]));
    EXPECT_GT(seen.sigma_mm.data()[i], 0.001);
    EXPECT_LT(seen.sigma_mm.data()[i], 0.5);
  }
  // A plane 2 m to the side of the board: outside both images.
  const PlaneMap unseen = pair_uncertainty_map(rig, 0, 1, board, 2000, 2100, 0, 100, 3);
  for (Eigen::Index i = 0; i < unseen.sigma_mm.size(); ++i)
    EXPECT_TRUE(std::isnan(unseen.sigma_mm.data()[i]));
}

}  // namespace
}  // namespace rigcal
