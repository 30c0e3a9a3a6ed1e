#include "rigcal/calib/sim/board_pose_sampler.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "rigcal/calib/formats/string_join.h"
#include "rigcal/calib/geometry/angles.h"

namespace rigcal {

namespace {

// Points along the outline of the print (checker plus margin): its edges bend under distortion
// and refraction, so corners alone do not tell whether it fits the image.
std::vector<Eigen::Vector2d> print_outline(const SimRig& rig) {
  const double s = rig.square_mm, m = rig.margin_mm;
  const double x0 = -s - m, x1 = rig.cols * s + m, y0 = -s - m, y1 = rig.rows * s + m;
  constexpr int kPerEdge = 16;
  std::vector<Eigen::Vector2d> pts;
  for (int k = 0; k < kPerEdge; ++k) {
    const double a = static_cast<double>(k) / kPerEdge;
    pts.emplace_back(x0 + a * (x1 - x0), y0);
    pts.emplace_back(x1, y0 + a * (y1 - y0));
    pts.emplace_back(x1 - a * (x1 - x0), y1);
    pts.emplace_back(x0, y1 - a * (y1 - y0));
  }
  return pts;
}

}  // namespace

bool project_print_point(const CameraIntrinsics& intrinsics, const Pose& camera_from_board,
                         double thickness_mm, double refractive_index, const Eigen::Vector2d& board_xy,
                         Eigen::Vector2d* px) {
  const Eigen::Vector3d C = camera_from_board.inverse().t;
  const double d = thickness_mm;
  Eigen::Vector3d target(board_xy.x(), board_xy.y(), 0.0);
  if (C.z() >= 0 && C.z() <= d) return false;
  if (C.z() > d && d > 0) {
    // Refraction point Q on the face z = d, at horizontal distance x from the print point towards
    // the camera: n sin(theta_glass) = sin(theta_air), monotonic in x on [0, rho].
    const Eigen::Vector2d horizontal = C.head<2>() - board_xy;
    const double rho = horizontal.norm();
    const double h = C.z() - d;
    double x = 0;
    if (rho > 1e-12) {
      double lo = 0, hi = rho;
      for (int it = 0; it < 100; ++it) {
        const double mid = 0.5 * (lo + hi);
        const double f = refractive_index * mid / std::hypot(mid, d) - (rho - mid) / std::hypot(rho - mid, h);
        (f < 0 ? lo : hi) = mid;
      }
      x = 0.5 * (lo + hi);
    }
    const Eigen::Vector2d q = rho > 1e-12 ? Eigen::Vector2d(board_xy + x * horizontal / rho) : board_xy;
    target = {q.x(), q.y(), d};
  }
  const Eigen::Vector3d Xc = camera_from_board * target;
  Eigen::Vector2d p;
  if (!project_camera_point(intrinsics.p.data(), Xc, &p)) return false;
  // Far outside the view the distortion polynomial folds back: reject, do not trust it.
  const Eigen::Vector2d xn(Xc.x() / Xc.z(), Xc.y() / Xc.z());
  if (xn.squaredNorm() > 4.0) return false;
  *px = p;
  return true;
}

bool print_fully_visible(const SimRig& rig, int camera, const Pose& camera_from_board, double margin_px,
                         double max_view_angle_deg, const Side* required_side, std::string* why) {
  const SimCamera& cam = rig.cameras[camera];
  const Eigen::Vector3d C = camera_from_board.inverse().t;
  auto fail = [&](const std::string& reason) {
    if (why) *why = reason;
    return false;
  };
  const bool behind = C.z() > rig.thickness_mm;
  if (!behind && C.z() >= 0) return fail("inside the glass");
  if (required_side) {
    if (*required_side == Side::kFront && behind)
      return fail("on the wrong side of the glass (a front camera beyond it)");
    if (*required_side == Side::kBack && !behind)
      return fail("on the wrong side of the glass (a back camera on the print side)");
  }
  const Eigen::Vector3d view = C - rig.board_centre();
  const double angle = std::acos(std::min(1.0, std::abs(view.z()) / view.norm())) / kDeg;
  if (angle > max_view_angle_deg)
    return fail("views the board at " + std::to_string(angle) + " deg, too obliquely");
  const int w = cam.intrinsics.width, h = cam.intrinsics.height;
  for (const Eigen::Vector2d& pt : print_outline(rig)) {
    Eigen::Vector2d px;
    if (!project_print_point(cam.intrinsics, camera_from_board, rig.thickness_mm, rig.refractive_index, pt,
                             &px))
      return fail("the board is behind the camera or far outside its view");
    if (px.x() < margin_px || px.y() < margin_px || px.x() > w - 1 - margin_px || px.y() > h - 1 - margin_px)
      return fail("the board leaves the image");
  }
  return true;
}

std::vector<Pose> sample_global_board_poses(const SimRig& rig, int count, SimRng& rng,
                                            const BoardPoseSamplerOptions& options) {
  std::vector<Pose> poses;
  const Eigen::Vector3d c0 = rig.board_centre();
  const int ncam = static_cast<int>(rig.cameras.size());
  for (int k = 0; k < count; ++k) {
    std::vector<int> failures(ncam, 0);
    std::vector<std::string> last_why(ncam);
    bool placed = false;
    for (int attempt = 0; attempt < options.max_attempts && !placed; ++attempt) {
      // Later attempts stay closer to the rest pose, so a tight rig still gets its sets.
      const double scale = 1.0 - static_cast<double>(attempt) / options.max_attempts;
      const double psi = 2 * kPi * (k + rng.uniform()) / std::max(count, 1);
      const double tilt = rng.uniform(options.min_tilt_deg, options.max_tilt_deg) * scale;
      const double spin = rng.uniform(-options.max_spin_deg, options.max_spin_deg) * scale;
      const Eigen::Vector3d shift(rng.uniform(-1, 1) * options.max_shift_mm * scale,
                                  rng.uniform(-1, 1) * options.max_shift_mm * scale,
                                  rng.uniform(-1, 1) * options.max_depth_shift_mm * scale);
      const Eigen::Matrix3d R =
          (Eigen::AngleAxisd(tilt * kDeg, Eigen::Vector3d(std::cos(psi), std::sin(psi), 0)) *
           Eigen::AngleAxisd(spin * kDeg, Eigen::Vector3d::UnitZ()))
              .toRotationMatrix();
      const Pose rest_from_board{R, c0 + shift - R * c0};
      const Pose master_from_board = rig.rest_master_from_board * rest_from_board;
      placed = true;
      for (int c = 0; c < ncam; ++c) {
        const Pose camera_from_board = rig.cameras[c].camera_from_master * master_from_board;
        if (!print_fully_visible(rig, c, camera_from_board, options.margin_px, options.max_view_angle_deg,
                                 &rig.cameras[c].side, &last_why[c])) {
          ++failures[c];
          placed = false;
        }
      }
      if (placed) poses.push_back(master_from_board);
    }
    if (!placed) {
      std::vector<std::string> blind;
      for (int c = 0; c < ncam; ++c)
        if (failures[c] == options.max_attempts)
          blind.push_back("camera " + rig.cameras[c].name +
                          " cannot see the board in any sampled pose (is it pointing away?): " + last_why[c]);
      if (!blind.empty()) throw std::invalid_argument(join(blind, "; "));
      const int worst =
          static_cast<int>(std::max_element(failures.begin(), failures.end()) - failures.begin());
      throw std::invalid_argument("cannot place global set " + std::to_string(k + 1) +
                                  " so that every camera sees the whole board: camera " +
                                  rig.cameras[worst].name + " failed " + std::to_string(failures[worst]) +
                                  " of " + std::to_string(options.max_attempts) + " attempts (" +
                                  last_why[worst] + ")");
    }
  }
  return poses;
}

std::vector<Pose> sample_intrinsic_board_poses(const SimRig& rig, int camera, int count, SimRng& rng,
                                               const BoardPoseSamplerOptions& options) {
  const SimCamera& cam = rig.cameras[camera];
  const Eigen::Vector3d c0 = rig.board_centre();
  const double rest_distance = (cam.camera_from_master * rig.rest_master_from_board * c0).norm();
  const Pose camera_to_master = cam.camera_from_master.inverse();
  const int w = cam.intrinsics.width, h = cam.intrinsics.height;
  const Side front = Side::kFront;
  std::vector<Pose> poses;
  for (int k = 0; k < count; ++k) {
    bool placed = false;
    std::string why;
    for (int attempt = 0; attempt < options.max_attempts && !placed; ++attempt) {
      const double scale = 1.0 - static_cast<double>(attempt) / options.max_attempts;
      const double distance = rest_distance * rng.uniform(0.8, 1.1) * (1.0 + 0.3 * (1.0 - scale));
      const Eigen::Vector2d target(0.5 * (w - 1) + rng.uniform(-0.2, 0.2) * w * scale,
                                   0.5 * (h - 1) + rng.uniform(-0.2, 0.2) * h * scale);
      Eigen::Vector2d xn;
      if (!pixel_to_normalized(cam.intrinsics.p.data(), target, &xn)) continue;
      const Eigen::Vector3d r = Eigen::Vector3d(xn.x(), xn.y(), 1.0).normalized();
      // Facing the camera: board +z along the view, board +x along the image's x.
      Eigen::Matrix3d R0;
      Eigen::Vector3d bx = Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitX().dot(r) * r;
      bx.normalize();
      R0.col(0) = bx;
      R0.col(1) = r.cross(bx);
      R0.col(2) = r;
      const double psi = 2 * kPi * (k + rng.uniform()) / std::max(count, 1);
      const Eigen::Vector3d axis = std::cos(psi) * R0.col(0) + std::sin(psi) * R0.col(1);
      const double tilt = rng.uniform(0.2, 1.0) * options.max_intrinsic_tilt_deg * scale;
      const double spin = rng.uniform(-2, 2) * options.max_spin_deg * scale;
      const Eigen::Matrix3d R =
          (Eigen::AngleAxisd(tilt * kDeg, axis) * Eigen::AngleAxisd(spin * kDeg, r)).toRotationMatrix() * R0;
      const Pose camera_from_board{R, distance * r - R * c0};
      placed = print_fully_visible(rig, camera, camera_from_board, options.margin_px,
                                   options.max_view_angle_deg, &front, &why);
      if (placed) poses.push_back(camera_to_master * camera_from_board);
    }
    if (!placed)
      throw std::invalid_argument("cannot place intrinsic set " + std::to_string(k + 1) + " of camera " +
                                  cam.name + " with the whole board in view (" + why + ")");
  }
  return poses;
}

}  // namespace rigcal
