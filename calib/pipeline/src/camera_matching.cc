#include "rigcal/calib/pipeline/camera_matching.h"

#include <stdexcept>

namespace rigcal {

const CameraCalibration* find_camera(const CalibrationResult& calibration, const std::string& name) {
  for (const CameraCalibration& c : calibration.cameras) {
    if (c.name == name) return &c;
  }
  return nullptr;
}

std::vector<MatchedCamera> match_cameras(const CalibrationResult& a, const CalibrationResult& b,
                                         const std::string& b_role) {
  if (a.master != b.master) {
    throw std::invalid_argument("the master camera is " + a.master + ", " + b_role + "'s " + b.master);
  }
  std::vector<MatchedCamera> out;
  for (const CameraCalibration& ca : a.cameras) {
    const CameraCalibration* cb = find_camera(b, ca.name);
    if (!cb) throw std::invalid_argument("camera " + ca.name + " is not in " + b_role);
    out.push_back({&ca, cb});
  }
  return out;
}

}  // namespace rigcal
