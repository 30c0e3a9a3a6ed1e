#include "rigcal/calib/solve/rig_solve_setup.h"

namespace rigcal {

RigBoard rig_board(const RigConfig& rig) {
  RigBoard board;
  board.cols = rig.board.cols;
  board.rows = rig.board.rows;
  board.square_mm = rig.board.square_mm;
  return board;
}

RigProblem rig_problem_frame(const RigConfig& rig) {
  RigProblem problem;
  for (const CameraConfig& cam : rig.cameras) {
    CameraIntrinsics size_only;
    size_only.width = cam.width;
    size_only.height = cam.height;
    problem.cameras.push_back({cam.name, cam.side, size_only});
  }
  problem.master = rig.master_index();
  problem.board = rig_board(rig);
  const GlassConfig& glass = rig.board.glass;
  problem.glass.thickness_mm = glass.thickness_mm;
  problem.glass.index = glass.refractive_index;
  problem.glass.estimate_index = glass.estimate_index && glass.thickness_mm > 0;
  problem.glass.estimate_thickness = glass.estimate_thickness && glass.thickness_mm > 0;
  return problem;
}

LensModel rig_lens_model(const RigConfig& rig) {
  LensModel lens;
  lens.fix_aspect = rig.calibration.fix_aspect_ratio;
  lens.fix_k3 = rig.calibration.fix_k3;
  lens.fix_tangential = rig.calibration.fix_tangential;
  return lens;
}

RigSolveOptions rig_solve_options(const RigConfig& rig, bool refine_intrinsics) {
  RigSolveOptions solve;
  solve.refine_intrinsics = refine_intrinsics;
  solve.lens = rig_lens_model(rig);
  solve.loss = rig.calibration.robust_loss;
  solve.loss_scale_px = rig.calibration.loss_scale_px;
  solve.outlier_sigmas = rig.calibration.outlier_sigmas;
  return solve;
}

IntrinsicsInitOptions rig_intrinsics_init_options(const RigConfig& rig) {
  IntrinsicsInitOptions init;
  init.zhang.lens = rig_lens_model(rig);
  return init;
}

}  // namespace rigcal
