// ns per projection of one board corner into a back camera: the exact solution (double, and the
// Jet type Ceres' autodiff uses in the rig solve) against the paper's iterative ray tracing.
#include <benchmark/benchmark.h>
#include <ceres/jet.h>

#include <random>
#include <vector>

#include "rigcal/calib/geometry/refractive_projection.h"
#include "support/synthetic_rig.h"

namespace {

struct View {
  std::array<double, 6> pose;
  Eigen::Vector3d P;
};

std::vector<View> views() {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> tilt(0, 60), az(-180, 180), dist(300, 400), c(0, 150);
  std::vector<View> out;
  for (int k = 0; k < 1024; ++k) {
    rigcal::testing::CameraPlacement place{"b", rigcal::Side::kBack, tilt(rng), az(rng), dist(rng), 0};
    out.push_back({rigcal::pose_to_params(rigcal::testing::look_at(Eigen::Vector3d(78, 72, 0), place)),
                   Eigen::Vector3d(c(rng), c(rng), 0)});
  }
  return out;
}

const auto kIntrinsics = rigcal::testing::paper_intrinsics().p;

void BM_ExactDouble(benchmark::State& state) {
  const auto vs = views();
  std::size_t k = 0;
  for (auto _ : state) {
    const View& v = vs[k++ & 1023];
    Eigen::Vector2d px;
    benchmark::DoNotOptimize(rigcal::project_board_point<double>(kIntrinsics.data(), v.pose.data(),
                                                                 rigcal::Side::kBack, 1.5, 4.0, v.P, &px));
    benchmark::DoNotOptimize(px);
  }
}
BENCHMARK(BM_ExactDouble);

void BM_ExactJet14(benchmark::State& state) {
  using Jet = ceres::Jet<double, 14>;  // board pose, camera pose, n, d: the rig solve's Jet
  const auto vs = views();
  std::array<Jet, rigcal::kNumIntrinsics> intr;
  for (int i = 0; i < rigcal::kNumIntrinsics; ++i) intr[i] = Jet(kIntrinsics[i]);
  std::size_t k = 0;
  for (auto _ : state) {
    const View& v = vs[k++ & 1023];
    std::array<Jet, 6> pose;
    for (int i = 0; i < 6; ++i) pose[i] = Jet(v.pose[i], i);
    Eigen::Matrix<Jet, 2, 1> px;
    benchmark::DoNotOptimize(rigcal::project_board_point<Jet>(
        intr.data(), pose.data(), rigcal::Side::kBack, Jet(1.5, 12), Jet(4.0, 13), v.P.cast<Jet>(), &px));
    benchmark::DoNotOptimize(px);
  }
}
BENCHMARK(BM_ExactJet14);

void BM_PaperIteration(benchmark::State& state) {
  const auto vs = views();
  std::size_t k = 0;
  for (auto _ : state) {
    const View& v = vs[k++ & 1023];
    Eigen::Vector2d px;
    benchmark::DoNotOptimize(rigcal::project_board_point_paper(kIntrinsics.data(), v.pose.data(),
                                                               rigcal::Side::kBack, 1.5, 4.0, v.P, &px));
    benchmark::DoNotOptimize(px);
  }
}
BENCHMARK(BM_PaperIteration);

void BM_DirectPinhole(benchmark::State& state) {
  const auto vs = views();
  std::size_t k = 0;
  for (auto _ : state) {
    const View& v = vs[k++ & 1023];
    Eigen::Vector2d px;
    benchmark::DoNotOptimize(rigcal::project_board_point<double>(kIntrinsics.data(), v.pose.data(),
                                                                 rigcal::Side::kBack, 1.5, 0.0, v.P, &px));
    benchmark::DoNotOptimize(px);
  }
}
BENCHMARK(BM_DirectPinhole);

}  // namespace

BENCHMARK_MAIN();
