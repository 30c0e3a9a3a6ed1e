#pragma once
// What the rig file decides about a solve, shared by rigcal-run's pipeline
// (calibration_pipeline.h) and the live estimate (live_estimate.h), so that both solve the same
// problem: the board, the cameras with their image sizes, the glass and which of n and d are
// estimated; the lens model, robust loss and outlier rejection of the solve; the lens model of the
// intrinsics' start (intrinsics_initialization.h).

#include "rigcal/calib/formats/rig_config.h"
#include "rigcal/calib/solve/intrinsics_initialization.h"
#include "rigcal/calib/solve/rig_calibration.h"

namespace rigcal {

RigBoard rig_board(const RigConfig& rig);

// The problem without observations: cameras (intrinsics zero but for the image size), master,
// board and glass (n and d estimated only when the glass has a thickness).
RigProblem rig_problem_frame(const RigConfig& rig);

// The lens model of calibration.fix_aspect_ratio, fix_k3 and fix_tangential: the one the
// intrinsics' start (Zhang) and the solve share.
LensModel rig_lens_model(const RigConfig& rig);

// The solve's options from calibration.*: lens model, loss, outlier rejection; refine_intrinsics
// as given (the joint problem, or the two-stage method's calibration.refine_intrinsics).
RigSolveOptions rig_solve_options(const RigConfig& rig, bool refine_intrinsics);

IntrinsicsInitOptions rig_intrinsics_init_options(const RigConfig& rig);

}  // namespace rigcal
