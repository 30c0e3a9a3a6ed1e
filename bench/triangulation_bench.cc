// Triangulation's cost per observation (4 cameras, two through the board's glass), with and
// without the covariance, and the 3D acceptance test's cost on the paper rig against its solve:
// the figures of docs/measurement.md.
#include <benchmark/benchmark.h>

#include "rigcal/calib/measure/triangulation.h"
#include "rigcal/calib/measure/validation_3d.h"
#include "support/solved_rig.h"

namespace {

using namespace rigcal;

const testing::SolvedRig& solved() {
  static const testing::SolvedRig rig =
      testing::solve_rig_jointly(testing::distorted_four_camera_rig(0.1, 1));
  return rig;
}

// Every corner of the first set as four observations through the board (the solve's own pixels).
struct Points {
  GlassPlate plate;
  std::vector<std::vector<PointObservation>> observations;
};

Points board_points() {
  const testing::SolvedRig& s = solved();
  Points out{{s.solution.state.master_from_board[0].inverse(), 4, s.solution.state.index, true}, {}};
  std::map<int, std::vector<PointObservation>> by_id;
  for (const RigObservation& o : s.rig.problem.observations) {
    if (o.set != s.solution.state.set_ids[0]) continue;
    for (std::size_t k = 0; k < o.ids.size(); ++k) by_id[o.ids[k]].push_back({o.camera, o.pixels[k]});
  }
  for (auto& [id, obs] : by_id) {
    if (obs.size() == 4) out.observations.push_back(obs);
  }
  return out;
}

void BM_Triangulate(benchmark::State& state) {
  const MeasurementRig rig = measurement_rig(solved().calibration, "bench");
  const Points points = board_points();
  TriangulationOptions options;
  options.plate = &points.plate;
  options.calibration_uncertainty = state.range(0) != 0;
  std::size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(
        triangulate_point(rig, points.observations[k++ % points.observations.size()], options));
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()) * 4);  // observations
}
BENCHMARK(BM_Triangulate)->Arg(0)->Arg(1)->ArgName("covariance")->Unit(benchmark::kMicrosecond);

void BM_AcceptanceTest(benchmark::State& state) {
  const testing::SolvedRig& s = solved();
  const MeasurementRig rig = measurement_rig(s.calibration, "bench");
  const std::vector<BoardSet> sets = board_sets(s.rig.problem, s.solution);
  const BoardGrid grid{s.rig.problem.board.cols, s.rig.problem.board.rows, s.rig.problem.board.square_mm};
  for (auto _ : state) benchmark::DoNotOptimize(validate_3d(rig, grid, sets));
}
BENCHMARK(BM_AcceptanceTest)->Unit(benchmark::kMillisecond);

// The same rig's joint solve, for the share of the acceptance test in rigcal-run's calibration.
void BM_JointSolve(benchmark::State& state) {
  for (auto _ : state)
    benchmark::DoNotOptimize(testing::solve_rig_jointly(testing::distorted_four_camera_rig(0.1, 1)));
}
BENCHMARK(BM_JointSolve)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
