// The 20-camera linear array captured with global sets only (sim_scenario.h): 5 nearly
// fronto-parallel board positions, one camera seeing only 3 of them. Its corners, exactly
// projected with 0.1 px of noise, go through what rigcal-run does with them: the intrinsics'
// start (initialize_intrinsics) and the joint solve. Per-camera Zhang on 3 such views is
// unreliable; jointly the camera's focal length is recovered and the rail comes out straight.
#include <gtest/gtest.h>

#include <random>

#include "rigcal/calib/formats/rig_config.h"
#include "rigcal/calib/sim/sim_scenario.h"
#include "rigcal/calib/solve/intrinsics_initialization.h"
#include "rigcal/calib/solve/rig_calibration.h"

namespace rigcal {
namespace {

TEST(LinearArrayCalibration, GlobalSetsOnlyCalibrateEveryCameraAndAStraightRail) {
  const RigConfig cfg = load_rig_config(std::string(RIGCAL_SOURCE_DIR) + "/config/linear-array.yaml");
  const SimScenario sc = linear_array_scenario(cfg, 3);
  const int ncam = static_cast<int>(sc.rig.cameras.size());
  ASSERT_EQ(ncam, 20);

  RigProblem problem;
  for (const SimCamera& cam : sc.rig.cameras) {
    CameraIntrinsics size_only;
    size_only.width = cam.intrinsics.width;
    size_only.height = cam.intrinsics.height;
    problem.cameras.push_back({cam.name, Side::kFront, size_only});
  }
  problem.master = sc.rig.master;
  problem.board = {sc.rig.cols, sc.rig.rows, sc.rig.square_mm};
  problem.glass.thickness_mm = 0;
  problem.glass.estimate_index = false;
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0, 0.1);
  for (std::size_t s = 0; s < sc.sets.size(); ++s) {
    for (int k = 0; k < ncam; ++k) {
      if (!sc.seen[s][static_cast<std::size_t>(k)]) continue;
      const SimCamera& cam = sc.rig.cameras[static_cast<std::size_t>(k)];
      const Pose A = cam.camera_from_master * sc.sets[s].master_from_board;
      RigObservation obs;
      obs.set = static_cast<int>(s) + 1;
      obs.camera = k;
      for (int id = 0; id < problem.board.num_corners(); ++id) {
        Eigen::Vector2d px;
        ASSERT_TRUE(project_camera_point<double>(cam.intrinsics.p.data(), A * problem.board.corner(id), &px));
        obs.ids.push_back(id);
        obs.pixels.push_back(px + Eigen::Vector2d(noise(rng), noise(rng)));
      }
      problem.observations.push_back(std::move(obs));
    }
  }

  const std::vector<CameraIntrinsicsStart> starts = initialize_intrinsics(problem, IntrinsicsInitOptions{});
  for (int k = 0; k < ncam; ++k)
    problem.cameras[static_cast<std::size_t>(k)].intrinsics = starts[static_cast<std::size_t>(k)].intrinsics;
  RigSolveOptions options;
  options.refine_intrinsics = true;
  const RigSolution s = calibrate_rig(problem, options);
  EXPECT_TRUE(s.converged);
  EXPECT_LT(s.final_rms_px, 0.2);

  const double f_true = sc.rig.cameras[19].intrinsics.p[kFx];
  EXPECT_NEAR(s.state.intrinsics[19].p[kFx], f_true, 0.01 * f_true);
  // Camera centres in the master frame against the true rail (a straight line). Across the rail
  // and the view they lie within 0.1 mm of it. Along the view a camera's distance is tied to its
  // focal length (sigma_Z / Z = sigma_f / f, some 0.3 mm here at 0.1 px): there the error must be
  // what the joint covariance says, within 4 sigma for each of the 20.
  ASSERT_TRUE(s.covariance.valid);
  const Eigen::Vector3d view = Eigen::Vector3d::UnitZ();  // the master's optical axis, the rail's too
  std::vector<Eigen::Vector3d> truth;
  for (const SimCamera& cam : sc.rig.cameras) truth.push_back(cam.camera_from_master.inverse().t);
  const Eigen::Vector3d dir = (truth.back() - truth.front()).normalized();
  const Eigen::Vector3d across = view.cross(dir).normalized();
  for (int k = 0; k < ncam; ++k) {
    const std::size_t i = static_cast<std::size_t>(k);
    const Pose est_pose = s.state.camera_from_master[i];
    const Eigen::Vector3d off = est_pose.inverse().t - truth.front();
    const Eigen::Vector3d from_rail = off - off.dot(dir) * dir;
    EXPECT_LT(std::abs(from_rail.dot(across)), 0.1) << sc.rig.cameras[i].name;
    if (k == problem.master) continue;
    // The centre C = -R^T t; its variance along the view from the pose covariance (translation
    // block; the rotation's share at the centre is R^T [t]x, small for a camera 70-700 mm away).
    const Eigen::Matrix<double, 6, 6> P = s.covariance.camera_pose(k);
    Eigen::Matrix<double, 3, 6> J;
    const Eigen::Matrix3d Rt = est_pose.R.transpose();
    const Eigen::Vector3d t = est_pose.t;
    Eigen::Matrix3d tx;
    tx << 0, -t.z(), t.y(), t.z(), 0, -t.x(), -t.y(), t.x(), 0;
    J << -Rt * tx, -Rt;  // d C / d (rotation, translation), rotation to first order
    const double var_view = view.transpose() * (J * P * J.transpose()) * view;
    EXPECT_LT(std::abs(from_rail.dot(view)), 4 * std::sqrt(var_view)) << sc.rig.cameras[i].name;
  }
}

}  // namespace
}  // namespace rigcal
