#pragma once
// Simulated rigs that the generator (rig_generator.h) does not lay out, with their sets
// (docs/simulator.md, "Scenarios"; rigcal-sim render --scenario NAME).
//
// linear-array: the rig file's cameras side by side on a straight rail `spacing_mm` apart, all
// on the print side looking the same way (small random pitch, yaw and roll), `distance_mm` from
// the board; global sets only: `positions` board poses, nearly fronto-parallel (tilted by up to
// max_tilt_deg, shifted along the rail and to depths spread evenly over max_depth_shift_mm,
// in another order), each seen whole by every camera, except the
// `sparse_camera` (by default the last one), which sees only `sparse_views` of them (in the
// others it is occluded and records no frame). The camera model is the generator's with the
// focal length `focal_px` at 1920 px width: the multi-camera rig captured without intrinsic
// sets that per-camera Zhang cannot calibrate.

#include <cstdint>
#include <string>
#include <vector>

#include "rigcal/calib/formats/rig_config.h"
#include "rigcal/calib/sim/rig_generator.h"
#include "rigcal/calib/sim/sim_session.h"

namespace rigcal {

struct LinearArrayOptions {
  double spacing_mm = 70;
  double distance_mm = 1500;
  double focal_px = 1050;  // at reference_width_px, scaled to the image width
  double reference_width_px = 1920;
  int positions = 5;
  double max_tilt_deg = 10;
  double max_shift_mm = 150;        // along the rail
  double max_depth_shift_mm = 500;  // the spread of depths
  int sparse_camera = -1;           // -1: the last camera
  int sparse_views = 3;
  int max_attempts = 2000;
};

struct SimScenario {
  SimRig rig;
  std::vector<PlannedSet> sets;
  std::vector<std::vector<bool>> seen;  // per set, per camera: whether the camera records a frame
};

const std::vector<std::string>& sim_scenario_names();  // "linear-array"

// Throws std::invalid_argument for a rig the scenario cannot use (glass, back cameras, fewer than
// two cameras, board positions that cannot be placed).
SimScenario linear_array_scenario(const RigConfig& rig, std::uint64_t seed,
                                  const LinearArrayOptions& options = {});

}  // namespace rigcal
