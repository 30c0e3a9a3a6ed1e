// A simulator source that reaches into the detector for the square colours (the crossing the tree
// once had): rigcal_calib_sim does not link rigcal_calib_detect, so the check must refuse it.
#include "rigcal/calib/detect/board_detector.h"
#include "rigcal/calib/geometry/board_numbering.h"
