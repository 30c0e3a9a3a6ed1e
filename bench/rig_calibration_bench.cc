// Wall time of the refractive global solve on one core, from the PnP initialisation to
// convergence:
//   - two-stage (intrinsics fixed): 4 cameras (2 front, 2 back) x 20 views x 182 corners, 0.2 px,
//     n estimated;
//   - the joint problem on the paper rig: the same 4 cameras x (20 global + 15 intrinsic sets),
//     every camera's intrinsics free, n estimated;
//   - the joint problem at scale: 20 front cameras x 100 global sets of a 28 x 17 board, opaque,
//     every camera's intrinsics free; its peak resident memory is reported as max_rss_mb.
// `screen` 0/1: without and with the view screen (view-level robust solve, inconsistent views,
// camera moves: RigSolveOptions::screen_views), its cost.
// The joint solves start as rigcal-run starts them (initialize_intrinsics, Zhang on each camera's
// direct views, not timed: BM_IntrinsicsStart times it), then initialize_rig and the solve.
#include <benchmark/benchmark.h>
#include <sys/resource.h>

#include "rigcal/calib/solve/intrinsics_initialization.h"
#include "rigcal/calib/solve/rig_calibration.h"
#include "rigcal/calib/solve/rig_initialization.h"
#include "support/synthetic_rig.h"

namespace {

void BM_InitialiseAndSolve(benchmark::State& state) {
  const auto rig = rigcal::testing::make_synthetic_rig(rigcal::testing::four_camera_rig(0.2, 1));
  rigcal::RigSolveOptions options;
  options.compute_covariance = state.range(0) != 0;
  options.num_threads = 1;
  int iterations = 0;
  for (auto _ : state) {
    const rigcal::RigSolution s = rigcal::calibrate_rig(rig.problem, options);
    iterations = s.iterations;
    benchmark::DoNotOptimize(s.state.index);
  }
  state.counters["ba_iterations"] = iterations;
}
BENCHMARK(BM_InitialiseAndSolve)->Arg(0)->Arg(1)->ArgName("covariance")->Unit(benchmark::kMillisecond);

void BM_InitialiseOnly(benchmark::State& state) {
  const auto rig = rigcal::testing::make_synthetic_rig(rigcal::testing::four_camera_rig(0.2, 1));
  for (auto _ : state) benchmark::DoNotOptimize(rigcal::initialize_rig(rig.problem));
}
BENCHMARK(BM_InitialiseOnly)->Unit(benchmark::kMillisecond);

void start_intrinsics(rigcal::RigProblem* problem) {
  const auto starts = rigcal::initialize_intrinsics(*problem, rigcal::IntrinsicsInitOptions{});
  for (std::size_t k = 0; k < starts.size(); ++k) problem->cameras[k].intrinsics = starts[k].intrinsics;
}

rigcal::testing::SyntheticRig paper_rig_with_intrinsic_sets() {
  auto opts = rigcal::testing::four_camera_rig(0.2, 1);
  opts.intrinsic_sets = 15;
  opts.intrinsics.p[rigcal::kK1] = -0.05;
  opts.intrinsics.p[rigcal::kK2] = 0.03;
  return rigcal::testing::make_synthetic_rig(opts);
}

void BM_IntrinsicsStart(benchmark::State& state) {
  const auto rig = paper_rig_with_intrinsic_sets();
  for (auto _ : state) {
    benchmark::DoNotOptimize(rigcal::initialize_intrinsics(rig.problem, rigcal::IntrinsicsInitOptions{}));
  }
}
BENCHMARK(BM_IntrinsicsStart)->Unit(benchmark::kMillisecond);

void BM_JointPaperRig(benchmark::State& state) {
  auto rig = paper_rig_with_intrinsic_sets();
  start_intrinsics(&rig.problem);
  rigcal::RigSolveOptions options;
  options.refine_intrinsics = true;
  options.compute_covariance = state.range(0) != 0;
  options.screen_views = state.range(1) != 0;
  options.num_threads = 1;
  int iterations = 0;
  for (auto _ : state) {
    const rigcal::RigSolution s = rigcal::calibrate_rig(rig.problem, options);
    iterations = s.iterations;
    benchmark::DoNotOptimize(s.state.index);
  }
  state.counters["ba_iterations"] = iterations;
  state.counters["corners"] =
      static_cast<double>(4 * 20 * 182 + rig.problem.intrinsic_observations.size() * 182);
}
BENCHMARK(BM_JointPaperRig)
    ->ArgsProduct({{0, 1}, {0, 1}})
    ->ArgNames({"covariance", "screen"})
    ->Unit(benchmark::kMillisecond);

void BM_JointTwentyCamerasHundredSets(benchmark::State& state) {
  rigcal::testing::SyntheticRigOptions o;
  for (int k = 0; k < 20; ++k) {
    // A ring of front cameras 18 deg apart, 15-25 deg off the normal, 1400-1600 mm away.
    o.cameras.push_back({"cam" + std::to_string(k + 1), rigcal::Side::kFront, 15.0 + (k % 3) * 5, 18.0 * k,
                         1400.0 + 10 * k, 0});
  }
  o.cols = 28;
  o.rows = 17;
  o.square_mm = 30;
  o.thickness_mm = 0;
  o.sets = 100;
  o.max_board_tilt_deg = 12;
  o.max_board_shift_mm = 40;
  o.noise_px = 0.1;
  o.intrinsics.width = 1920;
  o.intrinsics.height = 1200;
  o.intrinsics.p = {1050, 1050, 959.5, 599.5, 0, -0.05, 0.03, 0, 0, 0};
  auto rig = rigcal::testing::make_synthetic_rig(o);
  rig.problem.glass.estimate_index = false;
  start_intrinsics(&rig.problem);
  rigcal::RigSolveOptions options;
  options.refine_intrinsics = true;
  options.compute_covariance = state.range(0) != 0;
  options.screen_views = state.range(1) != 0;
  options.num_threads = 1;
  int iterations = 0;
  for (auto _ : state) {
    const rigcal::RigSolution s = rigcal::calibrate_rig(rig.problem, options);
    iterations = s.iterations;
    benchmark::DoNotOptimize(s.state.index);
  }
  std::size_t corners = 0;
  for (const auto& obs : rig.problem.observations) corners += obs.ids.size();
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  state.counters["ba_iterations"] = iterations;
  state.counters["corners"] = static_cast<double>(corners);
  state.counters["max_rss_mb"] = static_cast<double>(usage.ru_maxrss) / 1024.0;
}
BENCHMARK(BM_JointTwentyCamerasHundredSets)
    ->Args({1, 0})
    ->Args({1, 1})
    ->ArgNames({"covariance", "screen"})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
