// The 20-camera linear array of config/linear-array.yaml, captured with global sets only
// (sim_scenario.h: 5 nearly fronto-parallel board positions, the last camera seeing only 3 of
// them), rendered by the simulator at full size and calibrated by rigcal-run as a user would run
// it: the joint problem starting from nothing but the image sizes. Against the truth: the 3-view
// camera's focal length within 1 %, the estimated camera centres on a straight line within
// 0.1 mm (the truth's centres lie on one), none further than 0.1 mm across the true rail, and
// every pose error within 4 of the 1 sigma calibration.yaml reports for it.
//
// Along the view the centres cannot be held to 0.1 mm of the true rail by themselves: with boards
// this close to fronto-parallel a camera's distance is tied to its focal length
// (sigma_Z / Z = sigma_f / f), 0.03-0.08 mm at this corner noise, and the master's share of it moves
// every other camera together. A common shift keeps the centres collinear; the 4 sigma check holds
// each camera to what the covariance says of it.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "rigcal/calib/formats/calibration_file.h"
#include "rigcal/calib/formats/camera_centre.h"
#include "rigcal/calib/formats/rig_config.h"
#include "rigcal/calib/pipeline/calibration_comparison.h"
#include "rigcal/calib/sim/sim_scenario.h"
#include "rigcal/calib/sim/sim_session.h"
#include "support/child_process.h"
#include "support/scratch_dir.h"

namespace rigcal {
namespace {

namespace fs = std::filesystem;

// The largest distance of the points from their total-least-squares line.
double distance_from_own_line(const std::vector<Eigen::Vector3d>& points) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& p : points) mean += p;
  mean /= static_cast<double>(points.size());
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const Eigen::Vector3d& p : points) scatter += (p - mean) * (p - mean).transpose();
  const Eigen::Vector3d dir = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(scatter).eigenvectors().col(2);
  double worst = 0;
  for (const Eigen::Vector3d& p : points) {
    const Eigen::Vector3d d = p - mean;
    worst = std::max(worst, (d - d.dot(dir) * dir).norm());
  }
  return worst;
}

TEST(RenderedLinearArray, GlobalSetsOnlyCalibrateEveryCameraOnAStraightRail) {
  const test::ScratchDir scratch("rendered-linear-array");
  const fs::path dir = scratch.path();
  const std::string rig_path = std::string(RIGCAL_SOURCE_DIR) + "/config/linear-array.yaml";
  constexpr std::uint64_t kSeed = 1;

  // The premise: one camera sees 3 of the 5 board positions, too few for Zhang on its own.
  const SimScenario scenario = linear_array_scenario(load_rig_config(rig_path), kSeed);
  std::vector<int> views(scenario.rig.cameras.size(), 0);
  for (const std::vector<bool>& seen : scenario.seen)
    for (std::size_t k = 0; k < seen.size(); ++k) views[k] += seen[k];
  const std::size_t few =
      static_cast<std::size_t>(std::min_element(views.begin(), views.end()) - views.begin());
  ASSERT_EQ(views[few], 3);
  ASSERT_EQ(scenario.sets.size(), 5u);

  SimSessionOptions sim;
  sim.rig_path = rig_path;
  sim.out_dir = (dir / "session").string();
  sim.scenario = "linear-array";
  sim.global_sets = 5;
  sim.intrinsic_sets = 0;
  sim.seed = kSeed;
  const CalibrationResult truth = render_session(sim);

  const test::RunResult run = test::run_program(
      {RIGCAL_RUN_EXE, sim.out_dir, "--out", (dir / "out").string(), "--no-report"}, dir.string());
  ASSERT_EQ(run.code, 0) << run.out << run.err;
  const CalibrationResult estimate = load_calibration((dir / "out" / "calibration.yaml").string());
  ASSERT_EQ(estimate.cameras.size(), truth.cameras.size());
  // A clean session: no view taken out, no camera moved (the false-alarm check of the screen).
  EXPECT_TRUE(estimate.rejected_views.empty()) << estimate.rejected_views[0].reason;
  EXPECT_TRUE(estimate.camera_moves.empty());

  const CameraCalibration& cam = estimate.cameras[few];
  const CameraCalibration& cam_truth = truth.cameras[few];
  ASSERT_EQ(cam.name, cam_truth.name);
  EXPECT_NEAR(cam.K(0, 0), cam_truth.K(0, 0), 0.01 * cam_truth.K(0, 0)) << cam.name;
  EXPECT_NEAR(cam.K(1, 1), cam_truth.K(1, 1), 0.01 * cam_truth.K(1, 1)) << cam.name;
  std::printf("%s (3 views): fx %.3f, truth %.3f\n", cam.name.c_str(), cam.K(0, 0), cam_truth.K(0, 0));

  std::vector<Eigen::Vector3d> centres, true_centres;
  for (std::size_t k = 0; k < estimate.cameras.size(); ++k) {
    ASSERT_EQ(estimate.cameras[k].name, truth.cameras[k].name);
    centres.push_back(camera_centre_mm(estimate.cameras[k]));
    true_centres.push_back(camera_centre_mm(truth.cameras[k]));
  }
  const double truth_straightness = distance_from_own_line(true_centres);
  const double straightness = distance_from_own_line(centres);
  std::printf("centres from their own best-fit line: at most %.4f mm (truth %.4f mm)\n", straightness,
              truth_straightness);
  EXPECT_LT(straightness, truth_straightness + 0.1);

  const Eigen::Vector3d rail = (true_centres.back() - true_centres.front()).normalized();
  const Eigen::Vector3d view = Eigen::Vector3d::UnitZ();  // the master's optical axis
  const Eigen::Vector3d across = view.cross(rail).normalized();
  const CalibrationComparison cmp = compare_calibrations(estimate, truth);
  for (std::size_t k = 0; k < centres.size(); ++k) {
    const Eigen::Vector3d off = centres[k] - true_centres.front();
    const Eigen::Vector3d from_rail = off - off.dot(rail) * rail;
    std::printf(
        "%s: from the true rail %+.4f mm across, %+.4f mm along the view; pose error %.4f mm, "
        "1 sigma %.4f mm\n",
        cmp.cameras[k].name.c_str(), from_rail.dot(across), from_rail.dot(across.cross(rail)),
        cmp.cameras[k].translation_mm, cmp.cameras[k].translation_sigma_mm);
    EXPECT_LT(std::abs(from_rail.dot(across)), 0.1) << cmp.cameras[k].name;
    if (estimate.cameras[k].name == estimate.master) continue;
    EXPECT_LT(cmp.cameras[k].translation_mm, 4 * cmp.cameras[k].translation_sigma_mm) << cmp.cameras[k].name;
  }
}

}  // namespace
}  // namespace rigcal
