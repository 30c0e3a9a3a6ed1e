#pragma once
// A synthetic rig (synthetic_rig.h) solved jointly and written the way rigcal-run writes it: the
// calibration.yaml shape with the measurement covariance, for the measurement tests.

#include <optional>
#include <string>
#include <vector>

#include "rigcal/calib/formats/calibration_file.h"
#include "rigcal/calib/pipeline/measurement_from_solution.h"
#include "rigcal/calib/solve/intrinsics_initialization.h"
#include "support/synthetic_rig.h"

namespace rigcal::testing {

// The rig's cameras at state, in the calibration.yaml shape (intrinsics from the state when it
// has them, else the problem's).
inline CalibrationResult calibration_at(const RigProblem& problem, const RigState& state) {
  CalibrationResult cal;
  cal.master = problem.cameras[static_cast<std::size_t>(problem.master)].name;
  cal.refractive_index = {state.index, 0, true};
  cal.thickness_mm = {state.thickness_mm, 0, false};
  for (std::size_t k = 0; k < problem.cameras.size(); ++k) {
    const CameraIntrinsics& in =
        state.intrinsics.empty() ? problem.cameras[k].intrinsics : state.intrinsics[k];
    CameraCalibration c;
    c.name = problem.cameras[k].name;
    c.side = problem.cameras[k].side;
    c.width = in.width;
    c.height = in.height;
    c.K = in.K();
    c.dist = in.dist();
    c.R = state.camera_from_master[k].R;
    c.t_mm = state.camera_from_master[k].t;
    cal.cameras.push_back(c);
  }
  for (std::size_t s = 0; s < state.set_ids.size(); ++s) {
    SetResult r;
    r.id = state.set_ids[s];
    r.board_R = state.master_from_board[s].R;
    r.board_t_mm = state.master_from_board[s].t;
    cal.sets.push_back(r);
  }
  return cal;
}

struct SolvedRig {
  SyntheticRig rig;
  RigSolution solution;
  CalibrationResult calibration;  // with the measurement covariance
};

// The joint solve (intrinsics refined) of a synthetic rig, as rigcal-run does it.
inline SolvedRig solve_rig_jointly(const SyntheticRigOptions& options) {
  SolvedRig out{make_synthetic_rig(options), {}, {}};
  const std::vector<CameraIntrinsicsStart> starts =
      initialize_intrinsics(out.rig.problem, IntrinsicsInitOptions{});
  for (std::size_t k = 0; k < starts.size(); ++k)
    out.rig.problem.cameras[k].intrinsics = starts[k].intrinsics;
  RigSolveOptions solve;
  solve.refine_intrinsics = true;
  out.solution = calibrate_rig(out.rig.problem, solve);
  out.calibration = calibration_at(out.rig.problem, out.solution.state);
  out.calibration.residuals = out.solution.overall;
  std::vector<std::string> names;
  for (const RigCamera& c : out.rig.problem.cameras) names.push_back(c.name);
  out.calibration.covariance = measurement_covariance(out.solution, names, {}, true);
  return out;
}

// The paper-like four-camera rig with a real lens's distortion.
inline SyntheticRigOptions distorted_four_camera_rig(double noise_px, unsigned seed) {
  SyntheticRigOptions o;
  o.cameras = four_camera_placements();
  o.intrinsic_sets = 6;
  o.noise_px = noise_px;
  o.seed = seed;
  o.intrinsics = distorted_paper_intrinsics();
  return o;
}

}  // namespace rigcal::testing
