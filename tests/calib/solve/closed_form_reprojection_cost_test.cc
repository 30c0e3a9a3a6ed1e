// The closed-form Jacobians of ClosedFormReprojectionCost against two independent references: the
// autodiff functor AutodiffReprojectionError (same residuals, derivatives by Jets) and central
// differences of the residuals, over front and back cameras, master and non-master blocks, with
// and without distortion, with the intrinsics fixed and as a block (the joint problem), at steep angles.
#include "rigcal/calib/solve/closed_form_reprojection_cost.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <memory>
#include <random>

#include "rigcal/calib/geometry/pose.h"
#include "rigcal/calib/solve/autodiff_reprojection_error.h"

namespace rigcal {
namespace {

struct Case {
  Side side = Side::kBack;
  bool camera_block = true;
  bool distortion = false;
  double off_axis_mm = 0;  // camera centre offset from the board centre, sideways
  bool intrinsics_block = false;
};

// Board -> camera pose for a camera at C (board frame) looking at the board centre.
Pose look_at(const Eigen::Vector3d& C, const Eigen::Vector3d& target, double roll) {
  const Eigen::Vector3d z = (target - C).normalized();
  Eigen::Vector3d x = Eigen::Vector3d(std::cos(roll), std::sin(roll), 0.3).cross(z).normalized();
  const Eigen::Vector3d y = z.cross(x);
  Pose p;
  p.R.row(0) = x;
  p.R.row(1) = y;
  p.R.row(2) = z;
  p.t = -(p.R * C);
  return p;
}

struct Fixture {
  std::array<double, 6> board;
  std::array<double, 6> camera;
  double n = 1.52, d = 4.0;
  std::vector<Eigen::Vector3d> points;
  std::vector<Eigen::Vector2d> pixels;
  std::array<double, kNumIntrinsics> intrinsics{2604, 2598, 1296.5, 1024.5, 0.7, 0, 0, 0, 0, 0};
};

Fixture make_fixture(const Case& c, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> U(-1, 1);
  Fixture f;
  if (c.distortion) f.intrinsics = {2604, 2598, 1296.5, 1024.5, 0.7, -0.21, 0.13, 1e-3, -7e-4, -0.02};
  const Eigen::Vector3d centre(6.5 * 12, 6 * 12, 0);
  const double height = 330 + 40 * U(rng);
  const Eigen::Vector3d C = centre + Eigen::Vector3d(c.off_axis_mm + 20 * U(rng), 20 * U(rng),
                                                     c.side == Side::kFront ? -height : height);
  const Pose A = look_at(C, centre + Eigen::Vector3d(10 * U(rng), 10 * U(rng), 0), M_PI * U(rng));
  const Pose camera_from_master{
      Eigen::AngleAxisd(0.8 * U(rng), Eigen::Vector3d(U(rng), U(rng), U(rng)).normalized())
          .toRotationMatrix(),
      Eigen::Vector3d(150 * U(rng), 150 * U(rng), 60 * U(rng))};
  const Pose master_from_board = c.camera_block ? camera_from_master.inverse() * A : A;
  f.board = pose_to_params(master_from_board);
  f.camera = pose_to_params(camera_from_master);
  for (int j = 0; j < 13; ++j) {
    for (int i = 0; i < 14; ++i) {
      if ((i + j) % 5 != 0) continue;  // a spread of corners keeps the test quick
      f.points.emplace_back(i * 12.0, j * 12.0, 0.0);
      f.pixels.emplace_back(1296 + 900 * U(rng), 1024 + 700 * U(rng));
    }
  }
  return f;
}

std::vector<double*> blocks_of(Fixture& f, const Case& c) {
  std::vector<double*> b;
  if (c.intrinsics_block) b.push_back(f.intrinsics.data());
  b.push_back(f.board.data());
  if (c.camera_block) b.push_back(f.camera.data());
  if (c.side == Side::kBack) {
    b.push_back(&f.n);
    b.push_back(&f.d);
  }
  return b;
}

struct Evaluation {
  bool ok = false;
  std::vector<double> residuals;
  std::vector<std::vector<double>> jacobians;  // per block, row-major
};

Evaluation evaluate(const ceres::CostFunction& cost, const std::vector<double*>& blocks) {
  Evaluation e;
  e.residuals.resize(cost.num_residuals());
  std::vector<double*> jac;
  for (std::size_t b = 0; b < blocks.size(); ++b) {
    e.jacobians.emplace_back(cost.num_residuals() * cost.parameter_block_sizes()[b]);
    jac.push_back(e.jacobians.back().data());
  }
  e.ok = cost.Evaluate(blocks.data(), e.residuals.data(), jac.data());
  return e;
}

class ClosedFormReprojectionCostTest : public ::testing::TestWithParam<Case> {};

TEST_P(ClosedFormReprojectionCostTest, MatchesAutodiffAndCentralDifferences) {
  const Case c = GetParam();
  std::mt19937_64 rng(42 + static_cast<int>(c.side) + 2 * c.camera_block + 4 * c.distortion +
                      8 * c.intrinsics_block);
  const bool glass = c.side == Side::kBack;
  for (int trial = 0; trial < 20; ++trial) {
    Fixture f = make_fixture(c, rng);
    const ClosedFormReprojectionCost cost(c.intrinsics_block, c.camera_block, glass, f.points, f.pixels,
                                          c.side, f.intrinsics);
    const std::unique_ptr<ceres::CostFunction> reference(
        c.intrinsics_block ? make_autodiff_reprojection_error<true>(c.camera_block, glass, f.points, f.pixels,
                                                                    c.side, f.intrinsics)
                           : make_autodiff_reprojection_error<false>(c.camera_block, glass, f.points,
                                                                     f.pixels, c.side, f.intrinsics));
    const std::vector<double*> blocks = blocks_of(f, c);
    const Evaluation ours = evaluate(cost, blocks);
    const Evaluation ad = evaluate(*reference, blocks);
    ASSERT_TRUE(ours.ok && ad.ok) << "trial " << trial;
    for (std::size_t r = 0; r < ours.residuals.size(); ++r) {
      ASSERT_NEAR(ours.residuals[r], ad.residuals[r], 1e-9 * (1 + std::abs(ad.residuals[r])));
    }
    for (std::size_t b = 0; b < blocks.size(); ++b) {
      const int size = cost.parameter_block_sizes()[b];
      for (int col = 0; col < size; ++col) {
        // Central difference of the residuals along this parameter.
        const double h = 1e-6 * std::max(1.0, std::abs(blocks[b][col]));
        const double saved = blocks[b][col];
        blocks[b][col] = saved + h;
        const Evaluation plus = evaluate(cost, blocks);
        blocks[b][col] = saved - h;
        const Evaluation minus = evaluate(cost, blocks);
        blocks[b][col] = saved;
        ASSERT_TRUE(plus.ok && minus.ok);
        for (int r = 0; r < cost.num_residuals(); ++r) {
          const double analytic = ours.jacobians[b][r * size + col];
          const double autodiff = ad.jacobians[b][r * size + col];
          const double numeric = (plus.residuals[r] - minus.residuals[r]) / (2 * h);
          const double scale = 1 + std::abs(autodiff);
          ASSERT_NEAR(analytic, autodiff, 1e-9 * scale)
              << "trial " << trial << " block " << b << " parameter " << col << " residual " << r;
          ASSERT_NEAR(analytic, numeric, 1e-5 * scale)
              << "trial " << trial << " block " << b << " parameter " << col << " residual " << r;
        }
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(
    Cameras, ClosedFormReprojectionCostTest,
    ::testing::Values(Case{Side::kFront, false, false, 0}, Case{Side::kFront, true, true, 0},
                      Case{Side::kBack, false, false, 0}, Case{Side::kBack, true, false, 0},
                      Case{Side::kBack, true, true, 0}, Case{Side::kBack, true, false, 300},
                      Case{Side::kBack, false, true, 450}, Case{Side::kFront, false, true, 0, true},
                      Case{Side::kFront, true, false, 0, true}, Case{Side::kBack, true, true, 0, true},
                      Case{Side::kBack, false, true, 300, true}));

TEST(ClosedFormReprojectionCost, WrongSideOfTheGlassFailsLikeTheReference) {
  std::mt19937_64 rng(7);
  // A front camera's pose used for a camera declared to be behind the glass, and vice versa.
  for (Side declared : {Side::kBack, Side::kFront}) {
    const Case geometry{declared == Side::kBack ? Side::kFront : Side::kBack, true, false, 0};
    Fixture f = make_fixture(geometry, rng);
    const bool glass = declared == Side::kBack;
    const ClosedFormReprojectionCost cost(false, true, glass, f.points, f.pixels, declared, f.intrinsics);
    std::vector<double*> blocks{f.board.data(), f.camera.data()};
    if (glass) {
      blocks.push_back(&f.n);
      blocks.push_back(&f.d);
    }
    EXPECT_FALSE(evaluate(cost, blocks).ok);
    std::vector<double> residuals(cost.num_residuals());
    EXPECT_FALSE(cost.Evaluate(blocks.data(), residuals.data(), nullptr));
  }
}

TEST(ClosedFormReprojectionCost, ResidualsWithoutJacobiansEqualThoseWith) {
  std::mt19937_64 rng(9);
  const Case c{Side::kBack, true, true, 200};
  Fixture f = make_fixture(c, rng);
  const ClosedFormReprojectionCost cost(false, true, true, f.points, f.pixels, c.side, f.intrinsics);
  const std::vector<double*> blocks = blocks_of(f, c);
  std::vector<double> plain(cost.num_residuals());
  ASSERT_TRUE(cost.Evaluate(blocks.data(), plain.data(), nullptr));
  const Evaluation full = evaluate(cost, blocks);
  for (std::size_t r = 0; r < plain.size(); ++r)
    EXPECT_NEAR(plain[r], full.residuals[r], 1e-12 * std::abs(plain[r]));
}

}  // namespace
}  // namespace rigcal
