#include "rigcal/calib/sim/rig_generator.h"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "rigcal/calib/geometry/angles.h"
#include "rigcal/calib/sim/board_pose_sampler.h"
#include "rigcal/calib/sim/sim_random.h"

namespace rigcal {

namespace {

// Board-to-camera pose of a camera at centre C (board frame) looking at `target`, its image y
// axis along the board's +y as far as the view allows, then rolled about the optical axis.
Pose look_at(const Eigen::Vector3d& C, const Eigen::Vector3d& target, double roll_rad) {
  const Eigen::Vector3d z = (target - C).normalized();
  Eigen::Vector3d y = Eigen::Vector3d::UnitY() - Eigen::Vector3d::UnitY().dot(z) * z;
  if (y.norm() < 1e-6) y = Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitX().dot(z) * z;
  y.normalize();
  const Eigen::Vector3d x = y.cross(z);
  Eigen::Matrix3d R;  // rows: the camera axes in board coordinates
  R.row(0) = x.transpose();
  R.row(1) = y.transpose();
  R.row(2) = z.transpose();
  R = Eigen::AngleAxisd(roll_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix() * R;
  return {R, -(R * C)};
}

}  // namespace

Eigen::Vector3d SimRig::board_centre() const {
  return {0.5 * (cols - 1) * square_mm, 0.5 * (rows - 1) * square_mm, 0.0};
}

CameraIntrinsics generate_intrinsics(int width, int height, std::uint64_t seed,
                                     const RigGeneratorOptions& options) {
  if (width <= 0 || height <= 0)
    throw std::invalid_argument("image size must be positive, got " + std::to_string(width) + "x" +
                                std::to_string(height));
  SimRng rng(seed);
  CameraIntrinsics c;
  c.width = width;
  c.height = height;
  const double f = options.reference_focal_px * width / options.reference_width_px *
                   (1 + rng.uniform(-options.focal_spread, options.focal_spread));
  c.p[kFx] = f;
  c.p[kFy] = f * (1 + rng.uniform(-1e-3, 1e-3));
  c.p[kCx] = 0.5 * (width - 1) + width * rng.uniform(-options.principal_spread, options.principal_spread);
  c.p[kCy] = 0.5 * (height - 1) + height * rng.uniform(-options.principal_spread, options.principal_spread);
  c.p[kSkew] = 0;
  // A 12 mm machine-vision lens: mild barrel distortion, monotonic over the whole image.
  c.p[kK1] = rng.uniform(-0.08, -0.02);
  c.p[kK2] = rng.uniform(0.0, 0.08);
  c.p[kP1] = rng.uniform(-5e-4, 5e-4);
  c.p[kP2] = rng.uniform(-5e-4, 5e-4);
  c.p[kK3] = 0;
  return c;
}

SimRig generate_sim_rig(const RigConfig& rig, std::uint64_t seed, const RigGeneratorOptions& options) {
  if (rig.cameras.empty()) throw std::invalid_argument("the rig has no cameras");
  const int master = rig.master_index();
  if (master < 0)
    throw std::invalid_argument("the rig's master camera '" + rig.master + "' is not one of its cameras");
  SimRig out;
  out.master = master;
  out.cols = rig.board.cols;
  out.rows = rig.board.rows;
  out.square_mm = rig.board.square_mm;
  out.margin_mm = options.margin_squares * rig.board.square_mm;
  out.thickness_mm = rig.board.glass.thickness_mm;
  out.refractive_index = rig.board.glass.refractive_index;
  const Eigen::Vector3d centre = out.board_centre();

  int count[2] = {0, 0};
  for (const CameraConfig& cam : rig.cameras) ++count[cam.side == Side::kBack];
  // Every camera placed at `distance_scale` times its drawn distance; the same draws at any scale.
  std::vector<Pose> from_board;
  auto place = [&](double distance_scale) {
    from_board.clear();
    out.cameras.clear();
    int index[2] = {0, 0};
    for (std::size_t k = 0; k < rig.cameras.size(); ++k) {
      const CameraConfig& cfg = rig.cameras[k];
      const int side = cfg.side == Side::kBack;
      SimRng rng(mix_seed(seed, 1000 + k));
      SimCamera cam;
      cam.name = cfg.name;
      cam.side = cfg.side;
      cam.intrinsics = generate_intrinsics(cfg.width, cfg.height, mix_seed(seed, 2000 + k), options);
      const double distance = distance_scale * rng.uniform(options.min_distance_mm, options.max_distance_mm);
      const double off_axis = count[side] == 1
                                  ? rng.uniform(0.0, options.max_single_off_axis_deg)
                                  : rng.uniform(options.min_off_axis_deg, options.max_off_axis_deg);
      // Back cameras are offset half a step in azimuth so that the two sides do not line up.
      const double azimuth = 360.0 * (index[side] + 0.5 * side) / count[side] +
                             rng.uniform(-options.azimuth_jitter_deg, options.azimuth_jitter_deg);
      const double roll = rng.uniform(-options.max_roll_deg, options.max_roll_deg);
      ++index[side];
      const Eigen::Vector3d dir(std::sin(off_axis * kDeg) * std::cos(azimuth * kDeg),
                                std::sin(off_axis * kDeg) * std::sin(azimuth * kDeg),
                                (side ? 1.0 : -1.0) * std::cos(off_axis * kDeg));
      const Eigen::Vector3d face =
          side ? Eigen::Vector3d(centre + Eigen::Vector3d(0, 0, out.thickness_mm)) : centre;
      const Eigen::Vector3d C = face + distance * dir;
      from_board.push_back(look_at(C, centre, roll * kDeg));
      out.cameras.push_back(cam);
    }
  };
  // A board too large for the distance range moves every camera out, in 5 % steps, until each
  // sees it at rest with room to tilt and shift: the print with its margin widened by
  // rest_headroom of the board's larger side on every side.
  SimRig roomy = out;
  roomy.margin_mm += options.rest_headroom * std::max(out.cols + 1, out.rows + 1) * out.square_mm;
  double distance_scale = 1;
  for (int step = 0;; ++step) {
    place(distance_scale);
    roomy.cameras = out.cameras;
    bool fits = true;
    for (std::size_t k = 0; k < out.cameras.size() && fits; ++k) {
      fits = print_fully_visible(roomy, static_cast<int>(k), from_board[k], 0, 90, &out.cameras[k].side);
    }
    if (fits || step == 100) break;  // beyond 130x: the sampler names the camera that cannot see it
    distance_scale *= 1.05;
  }
  // The master's frame is the reference: the board's rest pose is where the master sees it.
  out.rest_master_from_board = from_board[master];
  const Pose master_from_board = from_board[master];
  for (std::size_t k = 0; k < out.cameras.size(); ++k)
    out.cameras[k].camera_from_master = from_board[k] * master_from_board.inverse();
  out.cameras[master].camera_from_master = Pose{};  // exactly, not up to round-off
  return out;
}

SimRig sim_rig_from_truth(const RigConfig& rig, const CalibrationResult& truth,
                          const RigGeneratorOptions& options) {
  if (rig.cameras.empty()) throw std::invalid_argument("the rig has no cameras");
  const int master = rig.master_index();
  if (master < 0)
    throw std::invalid_argument("the rig's master camera '" + rig.master + "' is not one of its cameras");
  SimRig out;
  out.master = master;
  out.cols = rig.board.cols;
  out.rows = rig.board.rows;
  out.square_mm = rig.board.square_mm;
  out.margin_mm = options.margin_squares * rig.board.square_mm;
  out.thickness_mm = truth.thickness_mm.value;
  out.refractive_index = truth.refractive_index.value;
  for (const CameraConfig& cfg : rig.cameras) {
    const CameraCalibration* found = nullptr;
    for (const CameraCalibration& c : truth.cameras)
      if (c.name == cfg.name) found = &c;
    if (!found)
      throw std::invalid_argument("camera " + cfg.name + " of the rig is missing from the truth file");
    if (found->width != cfg.width || found->height != cfg.height)
      throw std::invalid_argument("camera " + cfg.name + ": the truth file's image size " +
                                  std::to_string(found->width) + "x" + std::to_string(found->height) +
                                  " differs from the rig's " + std::to_string(cfg.width) + "x" +
                                  std::to_string(cfg.height));
    SimCamera cam;
    cam.name = cfg.name;
    cam.side = cfg.side;
    cam.intrinsics = CameraIntrinsics::from_K_dist(found->K, found->dist, found->width, found->height);
    cam.camera_from_master = {found->R, found->t_mm};
    out.cameras.push_back(cam);
  }
  // Made relative to the rig's master, whatever the truth file's reference was.
  const Pose master_from_ref = out.cameras[master].camera_from_master;
  for (SimCamera& cam : out.cameras)
    cam.camera_from_master = cam.camera_from_master * master_from_ref.inverse();
  out.cameras[master].camera_from_master = Pose{};

  // Rest pose: the truth's first board pose when it has sets; otherwise the board centre where
  // the optical axes pass closest (least squares), its normal along the front cameras' view and
  // against the back cameras'.
  if (!truth.sets.empty()) {
    const Pose board_to_ref{truth.sets.front().board_R, truth.sets.front().board_t_mm};
    out.rest_master_from_board = master_from_ref * board_to_ref;
    return out;
  }
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
  Eigen::Vector3d x_axis = Eigen::Vector3d::Zero();
  for (const SimCamera& cam : out.cameras) {
    const Pose to_master = cam.camera_from_master.inverse();
    const Eigen::Vector3d C = to_master.t;
    const Eigen::Vector3d z = to_master.R.col(2);
    const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - z * z.transpose();
    A += P;
    b += P * C;
    const double s = cam.side == Side::kBack ? -1.0 : 1.0;
    normal += s * z;
    if (x_axis.isZero()) x_axis = s * to_master.R.col(0);
  }
  const Pose master_to_master = out.cameras[master].camera_from_master.inverse();
  Eigen::Vector3d centre = master_to_master.t + options.min_distance_mm * master_to_master.R.col(2);
  if (std::abs(A.determinant()) > 1e-9) centre = A.partialPivLu().solve(b);
  if (normal.norm() < 1e-9) normal = master_to_master.R.col(2);
  normal.normalize();
  x_axis = (x_axis - x_axis.dot(normal) * normal);
  if (x_axis.norm() < 1e-9) x_axis = normal.unitOrthogonal();
  x_axis.normalize();
  Eigen::Matrix3d R;
  R.col(0) = x_axis;
  R.col(1) = normal.cross(x_axis);
  R.col(2) = normal;
  out.rest_master_from_board = {R, centre - R * out.board_centre()};
  return out;
}

Eigen::Vector3d camera_centre_in_board(const SimCamera& camera, const Pose& master_from_board) {
  const Pose camera_from_board = camera.camera_from_master * master_from_board;
  return camera_from_board.inverse().t;
}

CalibrationResult sim_rig_to_calibration(const SimRig& rig, const std::vector<int>& set_ids,
                                         const std::vector<Pose>& master_from_board) {
  CalibrationResult out;
  out.master = rig.cameras[rig.master].name;
  out.thickness_mm = {rig.thickness_mm, 0, false};
  out.refractive_index = {rig.refractive_index, 0, false};
  for (const SimCamera& cam : rig.cameras) {
    CameraCalibration c;
    c.name = cam.name;
    c.side = cam.side;
    c.width = cam.intrinsics.width;
    c.height = cam.intrinsics.height;
    c.K = cam.intrinsics.K();
    c.dist = cam.intrinsics.dist();
    c.R = cam.camera_from_master.R;
    c.t_mm = cam.camera_from_master.t;
    out.cameras.push_back(c);
  }
  for (std::size_t k = 0; k < set_ids.size() && k < master_from_board.size(); ++k) {
    SetResult s;
    s.id = set_ids[k];
    s.board_R = master_from_board[k].R;
    s.board_t_mm = master_from_board[k].t;
    out.sets.push_back(s);
  }
  return out;
}

}  // namespace rigcal
