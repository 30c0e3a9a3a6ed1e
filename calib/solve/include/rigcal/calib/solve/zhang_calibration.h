#pragma once
// Zhang's intrinsic calibration of one camera from direct (unrefracted) views of the planar print:
// normalised-DLT homographies, the closed form for B = K^-T K^-1 (with skew), then a Ceres
// refinement of K, the distortion [k1, k2, p1, p2, k3] and every view's pose, with the 1 sigma of
// each parameter from the covariance scaled by the residual variance (Zhang, PAMI 2000; the
// paper's section 3.2).

#include <Eigen/Core>
#include <array>
#include <stdexcept>
#include <string>
#include <vector>

#include "rigcal/calib/geometry/camera_model.h"
#include "rigcal/calib/geometry/lens_model.h"
#include "rigcal/calib/geometry/pose.h"

namespace rigcal {

// Bad or degenerate input to a calibration (too few views, parallel views, NaN); the message
// names the camera and the view.
class CalibrationInputError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

// One image of the board: board points (z = 0, mm) and the pixels where they were seen.
struct PlanarView {
  std::vector<Eigen::Vector3d> board;
  std::vector<Eigen::Vector2d> pixels;
};

struct ZhangOptions {
  std::string camera = "camera";  // named in error messages
  // Which intrinsics are free. The defaults are cv::calibrateCamera's (no skew); fix_aspect is its
  // CALIB_FIX_ASPECT_RATIO with ratio 1, fix_k3 CALIB_FIX_K3, fix_tangential CALIB_ZERO_TANGENT_DIST.
  LensModel lens{};
  bool fix_distortion = false;  // all five coefficients stay zero
  int max_iterations = 200;
};

struct ZhangResult {
  CameraIntrinsics intrinsics;
  std::array<double, kNumIntrinsics> sigma{};  // 1 sigma, same layout; 0 for fixed parameters
  Eigen::MatrixXd
      covariance;  // 10x10, same layout, at residual_sigma_px; fy's row is fx's with a fixed aspect
  std::vector<Pose> camera_from_board;            // per view
  std::vector<std::array<double, 6>> pose_sigma;  // per view, [angle-axis (rad), t (mm)]
  double rms_px = 0;                              // sqrt(mean squared reprojection distance), as OpenCV
  std::vector<double> view_rms_px;                // per view
  double residual_sigma_px = 0;                   // per-coordinate noise estimate, sqrt(SSR / (2N - p))
  int iterations = 0;
};

// Homography mapping board (x, y) in mm to pixels by the normalised DLT (Hartley & Zisserman
// 4.4); needs >= 4 points in general position. Pixels should be undistorted for exactness.
Eigen::Matrix3d estimate_homography(const std::vector<Eigen::Vector3d>& board,
                                    const std::vector<Eigen::Vector2d>& pixels);

// Zhang's closed form: K from >= 3 homographies (>= 2 with fix_skew). Throws
// CalibrationInputError when the constraints do not determine K (parallel views).
Eigen::Matrix3d zhang_closed_form(const std::vector<Eigen::Matrix3d>& homographies, bool fix_skew, int width,
                                  int height, const std::string& camera = "camera");

// Board pose from a homography and K (Zhang section 3.1), rotation projected onto SO(3).
Pose pose_from_homography(const Eigen::Matrix3d& H, const Eigen::Matrix3d& K);

// The whole calibration. Throws CalibrationInputError on bad input: fewer than 3 views, a view
// with fewer than 6 points or mismatched sizes, non-finite values, board points off z = 0, all
// views parallel, or a refinement whose covariance is singular.
ZhangResult calibrate_zhang(const std::vector<PlanarView>& views, int width, int height,
                            const ZhangOptions& options = {});

}  // namespace rigcal
