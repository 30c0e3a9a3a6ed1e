#pragma once
// Starting intrinsics for the joint problem (rig_calibration.h with refine_intrinsics;
// docs/method.md, "The joint problem"), for rigs captured with or without intrinsic sets:
//   1. Zhang (zhang_calibration.h) on every direct view a camera has: its intrinsic sets and, for a
//      camera that sees the print directly, its global views;
//   2. a back camera with too few direct views: Zhang on its refracted global views, refraction
//      standing in for a mild distortion (a start only: the joint solve models it exactly);
//   3. a camera whose Zhang cannot be trusted (too few views, parallel views, or a focal length
//      whose 1 sigma exceeds max_relative_focal_sigma of it): from the rig, with the median
//      focal length of the cameras of the same image size that Zhang did determine, the principal
//      point at the image centre and no distortion; initialize_rig then finds its pose by PnP
//      from that start and the joint solve estimates the rest.

#include <string>
#include <vector>

#include "rigcal/calib/solve/rig_calibration.h"
#include "rigcal/calib/solve/zhang_calibration.h"

namespace rigcal {

enum class IntrinsicsStart { kZhangDirect, kZhangRefracted, kFromRig };
const char* to_string(IntrinsicsStart start);

struct IntrinsicsInitOptions {
  ZhangOptions zhang;  // lens model and iterations; `camera` is set per camera
  double max_relative_focal_sigma = 0.02;
  int min_views = 3;  // fewer views than this: no Zhang
};

struct CameraIntrinsicsStart {
  CameraIntrinsics intrinsics;
  IntrinsicsStart how = IntrinsicsStart::kZhangDirect;
  int views = 0;            // the views Zhang used (0 from the rig)
  int intrinsic_views = 0;  // of which from intrinsic sets
  double rms_px = 0;        // Zhang's RMS on them
  std::string note;         // how and why, for the warnings
};

// One start per camera of problem.cameras (whose intrinsics are ignored); glass as in the problem
// (a back camera sees the print directly only when the glass is 0 thick). Throws
// CalibrationInputError naming the camera when no start can be found (a camera without a usable
// Zhang and no other camera of its image size to borrow a focal length from).
std::vector<CameraIntrinsicsStart> initialize_intrinsics(const RigProblem& problem,
                                                         const IntrinsicsInitOptions& options);

}  // namespace rigcal
