// The smallest camera move the solve finds (camera_move_detection.h) on the paper rig's geometry
// (synthetic_rig.h: 4 cameras, 20 global sets, 14 x 13 corners at 12 mm behind 4 mm of glass) at
// the paper's pixel noise: one back camera's centre moved by D mm along x (or y, or z) after set
// 10, D from 0 up; per D the share of seeds in which the move is found at the right set, and the
// mean size reported. D = 0 gives the false-alarm rate. Prints a table; no timing.
//
//   camera_move_bench [--seeds N] [--noise PX]
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "rigcal/calib/solve/rig_calibration.h"
#include "support/synthetic_rig.h"

int main(int argc, char** argv) {
  int seeds = 20;
  double noise = 0.1;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--seeds")) seeds = std::atoi(argv[i + 1]);
    if (!std::strcmp(argv[i], "--noise")) noise = std::atof(argv[i + 1]);
  }
  const double moves_mm[] = {0, 0.005, 0.01, 0.02, 0.03, 0.05, 0.1, 0.3};
  const char* axes = "xyz";
  std::printf("paper rig, back camera back1 moved after set 10 of 20, %.2f px noise, %d seeds\n", noise,
              seeds);
  std::printf("%-6s %9s %10s %14s %12s\n", "axis", "move mm", "found", "at right set", "mean mm");
  for (int axis = 0; axis < 3; ++axis) {
    for (double d : moves_mm) {
      if (d == 0 && axis > 0) continue;
      int found = 0, right_set = 0;
      double sum = 0;
      for (int seed = 1; seed <= seeds; ++seed) {
        auto o = rigcal::testing::four_camera_rig(noise, static_cast<unsigned>(seed));
        o.move_camera = 2;
        o.move_after_sets = 10;
        o.move_centre_mm = Eigen::Vector3d::Zero();
        o.move_centre_mm(axis) = d;
        const auto rig = rigcal::testing::make_synthetic_rig(o);
        const rigcal::RigSolution s = rigcal::calibrate_rig(rig.problem, rigcal::RigSolveOptions{});
        if (s.camera_moves.empty()) continue;
        ++found;
        const rigcal::CameraMove& m = s.camera_moves[0];
        right_set += m.camera == 2 && m.first_set_after == 10;
        sum += m.translation_mm;
      }
      std::printf("%-6c %9.3f %9.0f%% %13.0f%% %12.4f\n", d == 0 ? '-' : axes[axis], d, 100.0 * found / seeds,
                  100.0 * right_set / seeds, found ? sum / found : 0.0);
    }
  }
  return 0;
}
