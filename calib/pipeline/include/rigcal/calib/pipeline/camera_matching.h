#pragma once
// Two calibrations of the same rig, camera by camera: the one rule by which rigcal-run --compare
// (calibration_difference.h), --truth (calibration_comparison.h) and --intrinsics pair cameras.
// Cameras are matched by name (unique within a calibration.yaml), never by position, since two
// files of the same rig may list them in another order.

#include <string>
#include <vector>

#include "rigcal/calib/formats/calibration_file.h"

namespace rigcal {

// The camera called `name`; nullptr when there is none.
const CameraCalibration* find_camera(const CalibrationResult& calibration, const std::string& name);

struct MatchedCamera {
  const CameraCalibration* a = nullptr;
  const CameraCalibration* b = nullptr;
};

// Every camera of `a`, in a's order, with the camera of the same name in `b` (cameras of b that a
// lacks are left out). Throws std::invalid_argument when the masters differ or a camera of `a` is
// not in `b`, naming the camera and calling b `b_role` ("the truth", "the other calibration").
std::vector<MatchedCamera> match_cameras(const CalibrationResult& a, const CalibrationResult& b,
                                         const std::string& b_role);

}  // namespace rigcal
