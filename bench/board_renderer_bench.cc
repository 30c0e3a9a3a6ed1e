// Speed of the board renderer on the paper's full-size frame (2592x2048, f ~ 2604 px): the
// per-frame cost after the camera's rays are precomputed, for a front view (print seen
// directly) and a back view (refracted through 4 mm of glass), and the one-off ray precompute.
// Wall time (UseRealTime): the renderer is multi-threaded.

#include <benchmark/benchmark.h>
#include <tbb/task_arena.h>

#include <string>

#include "rigcal/calib/sim/board_pose_sampler.h"
#include "rigcal/calib/sim/board_renderer.h"
#include "rigcal/calib/sim/rig_generator.h"

namespace {

rigcal::RigConfig paper_rig() {
  rigcal::RigConfig rig;
  rig.name = "bench";
  rig.master = "cam1";
  for (int k = 0; k < 2; ++k) {
    rigcal::CameraConfig cam;
    cam.name = k == 0 ? "cam1" : "cam3";
    cam.side = k == 0 ? rigcal::Side::kFront : rigcal::Side::kBack;
    cam.width = 2592;
    cam.height = 2048;
    rig.cameras.push_back(cam);
  }
  rig.board.cols = 14;
  rig.board.rows = 13;
  rig.board.square_mm = 12;
  rig.board.glass.thickness_mm = 4;
  rig.board.glass.refractive_index = 1.5;
  return rig;
}

struct Scene {
  rigcal::SimRig rig = rigcal::generate_sim_rig(paper_rig(), 7);
  rigcal::BoardAppearance board = rigcal::board_appearance(rig);
};

void BM_RenderFrame(benchmark::State& state) {
  static const Scene scene;
  const int camera = static_cast<int>(state.range(0));
  const rigcal::PixelRays rays(scene.rig.cameras[camera].intrinsics);
  rigcal::SimRng rng(11);
  const rigcal::Pose master_from_board = rigcal::sample_global_board_poses(scene.rig, 1, rng)[0];
  const rigcal::Pose camera_from_board = scene.rig.cameras[camera].camera_from_master * master_from_board;
  rigcal::SensorOptions sensor;
  std::uint64_t seed = 1;
  tbb::task_arena arena(static_cast<int>(state.range(1)));
  for (auto _ : state) {
    arena.execute([&] {
      cv::Mat img = rigcal::render_board(rays, camera_from_board, scene.board, sensor, seed++);
      benchmark::DoNotOptimize(img.data);
    });
  }
  state.SetLabel(std::string(camera == 0 ? "front" : "back, through 4 mm glass") + ", 2592x2048, " +
                 std::to_string(state.range(1)) + " thread(s)");
}
// Args: camera (0 front, 1 back), threads.
BENCHMARK(BM_RenderFrame)
    ->Args({0, 1})
    ->Args({0, 2})
    ->Args({1, 1})
    ->Args({1, 2})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_PixelRays(benchmark::State& state) {
  static const Scene scene;
  for (auto _ : state) {
    rigcal::PixelRays rays(scene.rig.cameras[0].intrinsics);
    benchmark::DoNotOptimize(&rays);
  }
  state.SetLabel("undistorted rays of a 2592x2048 camera, once per camera");
}
BENCHMARK(BM_PixelRays)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
