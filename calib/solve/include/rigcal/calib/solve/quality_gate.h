#pragma once
// What a rig solution must show before anyone is told it is a calibration: rigcal-run exits 3
// without it, the live guidance shows "rejected" (never a 1 sigma, never "met"). One gate for both,
// so that the operator at the rig and the engineer running rigcal-run hear the same verdict:
//   - at least quality.min_global_sets global sets solved;
//   - the bundle adjustment converged;
//   - the overall RMS and every camera's within quality.max_rms_px;
//   - n within kMinPhysicalIndex..kMaxPhysicalIndex when it was estimated (every optical glass and
//     plastic lies there; outside it, the solve has diverged);
//   - no camera moved during the session (camera_move_detection.h): its pose is two poses, and
//     the solution is neither; the user chooses the sets of one (rigcal-run --sets);
//   - every camera keeps at least 3 consistent global views after the view screen.
// `sets` names what to look at: the sets either side of a move, the sets of the views taken out,
// and the sets whose RMS exceeds quality.max_rms_px (worst first).

#include <string>
#include <vector>

#include "rigcal/calib/formats/rig_config.h"
#include "rigcal/calib/solve/rig_calibration.h"

namespace rigcal {

inline constexpr double kMinPhysicalIndex = 1.2;
inline constexpr double kMaxPhysicalIndex = 2.5;

struct QualityVerdict {
  bool ok = true;
  std::string reason;                // why it failed (the first failure), empty when ok
  std::vector<int> sets;             // ascending
  std::vector<std::string> cameras;  // the cameras concerned
};

QualityVerdict check_rig_quality(const RigProblem& problem, const RigSolution& solution,
                                 const QualityConfig& quality);

}  // namespace rigcal
