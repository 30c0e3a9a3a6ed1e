#include "rigcal/calib/sim/sim_scenario.h"

#include <Eigen/Geometry>
#include <cmath>
#include <stdexcept>

#include "rigcal/calib/geometry/angles.h"
#include "rigcal/calib/sim/board_pose_sampler.h"
#include "rigcal/calib/sim/sim_random.h"

namespace rigcal {

namespace {}  // namespace

const std::vector<std::string>& sim_scenario_names() {
  static const std::vector<std::string> names{"linear-array"};
  return names;
}

SimScenario linear_array_scenario(const RigConfig& rig, std::uint64_t seed,
                                  const LinearArrayOptions& options) {
  const int ncam = static_cast<int>(rig.cameras.size());
  if (ncam < 2) throw std::invalid_argument("the linear-array scenario needs at least two cameras");
  if (rig.board.glass.thickness_mm != 0) {
    throw std::invalid_argument(
        "the linear-array scenario is an opaque-board rig: set board.glass.thickness_mm: 0");
  }
  for (const CameraConfig& cam : rig.cameras) {
    if (cam.side != Side::kFront)
      throw std::invalid_argument("camera " + cam.name + ": the linear array has front cameras only");
  }
  const int master = rig.master_index();
  if (master < 0)
    throw std::invalid_argument("the rig's master camera '" + rig.master + "' is not one of its cameras");
  const int sparse = options.sparse_camera >= 0 ? options.sparse_camera : ncam - 1;
  if (sparse >= ncam || options.sparse_views < 1 || options.sparse_views > options.positions) {
    throw std::invalid_argument("linear-array: sparse camera or views out of range");
  }

  SimScenario out;
  SimRig& sim = out.rig;
  sim.master = master;
  sim.cols = rig.board.cols;
  sim.rows = rig.board.rows;
  sim.square_mm = rig.board.square_mm;
  sim.margin_mm = rig.board.square_mm;
  sim.thickness_mm = 0;
  sim.refractive_index = rig.board.glass.refractive_index;
  const Eigen::Vector3d centre = sim.board_centre();

  // Board frame at rest: the rail along +x at z = -distance, every camera looking along +z with
  // its image axes along the board's (a front camera sees the print right-handed).
  std::vector<Pose> from_board;
  for (int k = 0; k < ncam; ++k) {
    const CameraConfig& cfg = rig.cameras[static_cast<std::size_t>(k)];
    SimRng rng(mix_seed(seed, 3000 + static_cast<std::uint64_t>(k)));
    RigGeneratorOptions g;
    g.reference_width_px = options.reference_width_px;
    g.reference_focal_px = options.focal_px;
    SimCamera cam;
    cam.name = cfg.name;
    cam.side = Side::kFront;
    cam.intrinsics =
        generate_intrinsics(cfg.width, cfg.height, mix_seed(seed, 2000 + static_cast<std::uint64_t>(k)), g);
    const Eigen::Vector3d C =
        centre + Eigen::Vector3d((k - 0.5 * (ncam - 1)) * options.spacing_mm, 0, -options.distance_mm);
    const Eigen::Matrix3d R = (Eigen::AngleAxisd(rng.uniform(-2, 2) * kDeg, Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(rng.uniform(-1, 1) * kDeg, Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(rng.uniform(-1, 1) * kDeg, Eigen::Vector3d::UnitX()))
                                  .toRotationMatrix();
    from_board.push_back({R, -(R * C)});
    sim.cameras.push_back(cam);
  }
  sim.rest_master_from_board = from_board[static_cast<std::size_t>(master)];
  const Pose master_from_board = from_board[static_cast<std::size_t>(master)];
  for (int k = 0; k < ncam; ++k) {
    sim.cameras[static_cast<std::size_t>(k)].camera_from_master =
        from_board[static_cast<std::size_t>(k)] * master_from_board.inverse();
  }
  sim.cameras[static_cast<std::size_t>(master)].camera_from_master = Pose{};

  // Positions stratified along the rail and in depth, so that the views are not all at one
  // distance (which, nearly fronto-parallel, is what leaves a lone camera's focal length free).
  SimRng rng(mix_seed(seed, 1));
  BoardPoseSamplerOptions visible;
  for (int s = 0; s < options.positions; ++s) {
    const double a = options.positions > 1 ? static_cast<double>(s) / (options.positions - 1) : 0.5;
    bool placed = false;
    std::string why;
    for (int attempt = 0; attempt < options.max_attempts && !placed; ++attempt) {
      // A pose that leaves some camera's view is tried again less tilted and further away.
      const double retry = static_cast<double>(attempt) / options.max_attempts;
      const double psi = rng.uniform(0, 2 * 3.14159265358979323846);
      const double tilt = rng.uniform(0.3, 1.0) * options.max_tilt_deg * (1 - 0.7 * retry);
      const Eigen::Matrix3d R =
          Eigen::AngleAxisd(tilt * kDeg, Eigen::Vector3d(std::cos(psi), std::sin(psi), 0)).toRotationMatrix();
      // Depths in another order than the positions along the rail: 0, 3/4, 1/4, 1, 1/2 of the
      // range for five.
      const double depth =
          options.positions > 1
              ? static_cast<double>((3 * s) % options.positions) / (options.positions - 1) - 0.5
              : 0.0;
      const Eigen::Vector3d shift((2 * a - 1) * options.max_shift_mm + rng.uniform(-10, 10),
                                  rng.uniform(-30, 30),
                                  options.max_depth_shift_mm * (depth + retry) + rng.uniform(-20, 20));
      const Pose rest_from_board{R, centre + shift - R * centre};
      const Pose master_from_board = sim.rest_master_from_board * rest_from_board;
      placed = true;
      for (int c = 0; c < ncam && placed; ++c) {
        const Side front = Side::kFront;
        placed = print_fully_visible(
            sim, c, sim.cameras[static_cast<std::size_t>(c)].camera_from_master * master_from_board,
            visible.margin_px, visible.max_view_angle_deg, &front, &why);
        if (!placed) why = "camera " + sim.cameras[static_cast<std::size_t>(c)].name + ": " + why;
      }
      if (placed) out.sets.push_back({SetKind::kGlobal, -1, master_from_board});
    }
    if (!placed) {
      throw std::invalid_argument("linear-array: cannot place board position " + std::to_string(s + 1) +
                                  " in view of every camera (" + why + "); move the board further away");
    }
    std::vector<bool> seen(static_cast<std::size_t>(ncam), true);
    // The sparse camera sees the last sparse_views positions only.
    if (s < options.positions - options.sparse_views) seen[static_cast<std::size_t>(sparse)] = false;
    out.seen.push_back(seen);
  }
  return out;
}

}  // namespace rigcal
