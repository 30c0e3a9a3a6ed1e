#pragma once
// The one place that decides how a rig's frame is searched for the board: rigcal-run,
// rigcal-detect --session, the daemon's capture check and preview overlay and the GUI's set
// analysis all build their DetectorOptions here, so they agree on which images have a board
// (docs/detection.md, "One decision everywhere").

#include "rigcal/calib/detect/board_detector.h"
#include "rigcal/calib/formats/rig_config.h"
#include "rigcal/calib/formats/session.h"

namespace rigcal {

// The board and camera side from the rig file; the orientation demand from the set kind (a global
// set needs ids in the board frame, an intrinsic set only ids consistent within the view); every
// quality gate at DetectorOptions' defaults. camera is an index into rig.cameras; -1 (a frame of a
// camera the rig file does not have) is taken as a front camera.
DetectorOptions rig_detector_options(const RigConfig& rig, int camera, SetKind kind);

}  // namespace rigcal
