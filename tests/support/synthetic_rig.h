#pragma once
// Synthetic rigs for the rig-solve tests and benchmarks: the paper's section 4.1 camera
// (2592 x 2048, f = 2604, c = (1296.5, 1024.5)), a 14 x 13 board at 12 mm behind 4 mm of n = 1.5
// glass, cameras 300-400 mm from the board on either side, and board poses tilted within +-15 deg.
// Observations come from rigcal's own exact projection, plus Gaussian noise.

#include <Eigen/Geometry>
#include <cmath>
#include <random>
#include <vector>

#include "rigcal/calib/geometry/pose.h"
#include "rigcal/calib/geometry/refractive_projection.h"
#include "rigcal/calib/solve/rig_calibration.h"

namespace rigcal::testing {

inline CameraIntrinsics paper_intrinsics() {
  CameraIntrinsics c;
  c.p = {2604.0, 2604.0, 1296.5, 1024.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
  c.width = 2592;
  c.height = 2048;
  return c;
}

// The same camera with a real lens's distortion.
inline CameraIntrinsics distorted_paper_intrinsics() {
  CameraIntrinsics c = paper_intrinsics();
  c.p[kK1] = -0.08;
  c.p[kK2] = 0.05;
  c.p[kP1] = 0.0005;
  c.p[kP2] = -0.0003;
  return c;
}

// Where a camera sits, in the nominal board frame: looking at the board centre from distance
// `distance_mm`, from a direction `tilt_deg` away from the board normal (front: -z, back: +z) at
// azimuth `azimuth_deg`.
struct CameraPlacement {
  std::string name;
  Side side = Side::kFront;
  double tilt_deg = 0;
  double azimuth_deg = 0;
  double distance_mm = 350;
  double roll_deg = 0;
};

struct SyntheticRigOptions {
  std::vector<CameraPlacement> cameras;
  int master = 0;
  int cols = 14, rows = 13;
  double square_mm = 12;
  double thickness_mm = 4;
  double index = 1.5;
  int sets = 20;
  double max_board_tilt_deg = 15;  // per axis, about the board centre
  double max_board_shift_mm = 20;  // per axis
  double max_board_spin_deg = 0;   // about the board normal, on top of the tilt
  double noise_px = 0;
  unsigned seed = 1;
  unsigned noise_seed = 0;  // 0: the noise comes from `seed`'s stream; else its own (same geometry)
  CameraIntrinsics intrinsics = paper_intrinsics();
  // Per camera, views of the print facing it (RigProblem::intrinsic_observations), tilted by up
  // to max_intrinsic_tilt_deg per axis.
  int intrinsic_sets = 0;
  double max_intrinsic_tilt_deg = 30;
  // A camera knocked mid-session: from set move_after_sets on, camera move_camera's centre is
  // displaced by move_centre_mm (master frame). -1: none.
  int move_camera = -1;
  int move_after_sets = 0;
  Eigen::Vector3d move_centre_mm = Eigen::Vector3d::Zero();
};

struct SyntheticRig {
  RigProblem problem;
  RigState truth;
  RigState truth_after_move;  // the truth of the sets after the move (the same without one)
};

inline Pose look_at(const Eigen::Vector3d& target, const CameraPlacement& c) {
  const double tilt = c.tilt_deg * M_PI / 180, az = c.azimuth_deg * M_PI / 180;
  const double sign = c.side == Side::kFront ? -1 : 1;
  const Eigen::Vector3d dir(std::sin(tilt) * std::cos(az), std::sin(tilt) * std::sin(az),
                            sign * std::cos(tilt));
  const Eigen::Vector3d C = target + c.distance_mm * dir;
  const Eigen::Vector3d z = (target - C).normalized();
  Eigen::Vector3d x = z.cross(Eigen::Vector3d(0, 1, 0));
  if (x.norm() < 1e-6) x = Eigen::Vector3d(1, 0, 0);
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d R;
  R.row(0) = x.transpose();
  R.row(1) = y.transpose();
  R.row(2) = z.transpose();
  R = angle_axis_to_rotation(Eigen::Vector3d(0, 0, c.roll_deg * M_PI / 180)) * R;
  return {R, -(R * C)};
}

inline std::vector<CameraPlacement> four_camera_placements() {
  return {{"front1", Side::kFront, 20, 0, 350, 0},
          {"front2", Side::kFront, 25, 180, 380, 5},
          {"back1", Side::kBack, 20, 90, 330, -3},
          {"back2", Side::kBack, 30, -90, 400, 2}};
}

// Truth poses and noisy observations; every corner of every view projects inside the image (or
// the view is dropped, which the placements above never cause).
inline SyntheticRig make_synthetic_rig(const SyntheticRigOptions& o) {
  SyntheticRig rig;
  RigProblem& p = rig.problem;
  p.master = o.master;
  p.board = {o.cols, o.rows, o.square_mm};
  p.glass.thickness_mm = o.thickness_mm;
  p.glass.index = o.index;
  const Eigen::Vector3d centre((o.cols - 1) * o.square_mm / 2, (o.rows - 1) * o.square_mm / 2, 0);
  std::vector<Pose> world_to_camera;  // world = the nominal board frame
  for (const CameraPlacement& c : o.cameras) {
    p.cameras.push_back({c.name, c.side, o.intrinsics});
    world_to_camera.push_back(look_at(centre, c));
  }
  const Pose master_from_world = world_to_camera[o.master];
  for (const Pose& w : world_to_camera)
    rig.truth.camera_from_master.push_back(w * master_from_world.inverse());
  for (std::size_t k = 0; k < o.cameras.size(); ++k) rig.truth.intrinsics.push_back(o.intrinsics);
  rig.truth.index = o.index;
  rig.truth.thickness_mm = o.thickness_mm;
  std::vector<Pose> moved_world_to_camera = world_to_camera;
  if (o.move_camera >= 0) {
    Pose& w = moved_world_to_camera[static_cast<std::size_t>(o.move_camera)];
    const Eigen::Vector3d centre_world = w.inverse().t + master_from_world.R.transpose() * o.move_centre_mm;
    w.t = -(w.R * centre_world);
  }

  std::mt19937 rng(o.seed);
  std::uniform_real_distribution<double> tilt(-o.max_board_tilt_deg, o.max_board_tilt_deg),
      shift(-o.max_board_shift_mm, o.max_board_shift_mm);
  std::normal_distribution<double> unit_noise(0, 1);
  std::mt19937 noise_rng(o.noise_seed);
  auto noise = [&](std::mt19937&) { return o.noise_seed ? unit_noise(noise_rng) : unit_noise(rng); };
  for (int s = 0; s < o.sets; ++s) {
    // Board -> world: a rotation about the board centre and a shift.
    const Eigen::Vector3d aa(tilt(rng) * M_PI / 180, tilt(rng) * M_PI / 180, tilt(rng) * M_PI / 180);
    const double spin =
        std::uniform_real_distribution<double>(-1, 1)(rng) * o.max_board_spin_deg * M_PI / 180;
    const Eigen::Matrix3d R =
        angle_axis_to_rotation(aa) * angle_axis_to_rotation(Eigen::Vector3d(0, 0, spin));
    const Pose board_to_world{R,
                              centre - R * centre + Eigen::Vector3d(shift(rng), shift(rng), shift(rng) / 2)};
    rig.truth.set_ids.push_back(s);
    rig.truth.master_from_board.push_back(master_from_world * board_to_world);
    for (std::size_t k = 0; k < o.cameras.size(); ++k) {
      const Pose& camera = s >= o.move_after_sets ? moved_world_to_camera[k] : world_to_camera[k];
      const auto pose = pose_to_params(camera * board_to_world);
      RigObservation obs;
      obs.set = s;
      obs.camera = static_cast<int>(k);
      for (int id = 0; id < o.cols * o.rows; ++id) {
        Eigen::Vector2d px;
        if (!project_board_point<double>(o.intrinsics.p.data(), pose.data(), o.cameras[k].side, o.index,
                                         o.thickness_mm, p.board.corner(id), &px)) {
          continue;
        }
        px += o.noise_px * Eigen::Vector2d(noise(rng), noise(rng));
        if (px.x() < 0 || px.y() < 0 || px.x() > o.intrinsics.width - 1 || px.y() > o.intrinsics.height - 1)
          continue;
        obs.ids.push_back(id);
        obs.pixels.push_back(px);
      }
      if (!obs.ids.empty()) p.observations.push_back(std::move(obs));
    }
  }
  rig.truth_after_move = rig.truth;
  for (std::size_t k = 0; k < o.cameras.size(); ++k)
    rig.truth_after_move.camera_from_master[k] = moved_world_to_camera[k] * master_from_world.inverse();
  std::uniform_real_distribution<double> itilt(-o.max_intrinsic_tilt_deg, o.max_intrinsic_tilt_deg),
      unit(-1, 1);
  for (std::size_t k = 0; k < o.cameras.size(); ++k) {
    for (int v = 0; v < o.intrinsic_sets; ++v) {
      // The board centre on the optical axis near the camera's rig distance, facing the camera.
      // A back camera's corners are numbered as through the glass (board_detector.h), so its
      // view of the turned-round print is that of a camera beyond it, at z > 0.
      const Eigen::Vector3d aa(itilt(rng) * M_PI / 180, itilt(rng) * M_PI / 180, unit(rng) * 0.3);
      const Eigen::Matrix3d flip = o.cameras[k].side == Side::kBack
                                       ? angle_axis_to_rotation(Eigen::Vector3d(M_PI, 0, 0))
                                       : Eigen::Matrix3d::Identity();
      const Eigen::Matrix3d R = angle_axis_to_rotation(aa) * flip;
      const Eigen::Vector3d at(15 * unit(rng), 15 * unit(rng),
                               o.cameras[k].distance_mm * (1 + 0.1 * unit(rng)));
      const Pose camera_from_board{R, at - R * centre};
      RigObservation obs;
      obs.set = 1000 + v;
      obs.camera = static_cast<int>(k);
      for (int id = 0; id < o.cols * o.rows; ++id) {
        Eigen::Vector2d px;
        if (!project_camera_point<double>(o.intrinsics.p.data(), camera_from_board * p.board.corner(id), &px))
          continue;
        px += o.noise_px * Eigen::Vector2d(noise(rng), noise(rng));
        if (px.x() < 0 || px.y() < 0 || px.x() > o.intrinsics.width - 1 || px.y() > o.intrinsics.height - 1)
          continue;
        obs.ids.push_back(id);
        obs.pixels.push_back(px);
      }
      if (obs.ids.size() < 6) continue;
      p.intrinsic_observations.push_back(std::move(obs));
      rig.truth.intrinsic_camera_from_board.push_back(camera_from_board);
    }
  }
  return rig;
}

inline SyntheticRigOptions four_camera_rig(double noise_px = 0, unsigned seed = 1) {
  SyntheticRigOptions o;
  o.cameras = four_camera_placements();
  o.noise_px = noise_px;
  o.seed = seed;
  return o;
}

// Relative errors of a camera pose as the paper measures them (|dv| / |v|, |dT| / |T|).
inline double relative_rotation_error(const Pose& estimate, const Pose& truth) {
  const Eigen::Vector3d v = rotation_to_angle_axis(truth.R);
  return (rotation_to_angle_axis(estimate.R) - v).norm() / v.norm();
}
inline double relative_translation_error(const Pose& estimate, const Pose& truth) {
  return (estimate.t - truth.t).norm() / truth.t.norm();
}

}  // namespace rigcal::testing
