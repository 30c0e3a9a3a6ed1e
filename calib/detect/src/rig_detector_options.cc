#include "rigcal/calib/detect/rig_detector_options.h"

namespace rigcal {

DetectorOptions rig_detector_options(const RigConfig& rig, int camera, SetKind kind) {
  DetectorOptions options;
  options.cols = rig.board.cols;
  options.rows = rig.board.rows;
  options.side = camera >= 0 && camera < static_cast<int>(rig.cameras.size())
                     ? rig.cameras[static_cast<std::size_t>(camera)].side
                     : Side::kFront;
  options.need_unique_orientation = kind == SetKind::kGlobal;
  return options;
}

}  // namespace rigcal
