// rigcal-run --validate on rendered sessions (the pipeline's validation, cross_validation.h): a
// three-camera glass rig (front master, two back cameras; 640 x 512, the paper's board behind
// 4 mm of glass), 20 global + 10 intrinsic sets, 10 folds (2 global and 1 intrinsic set each, so
// 54 degrees of freedom: a ratio of 1 +- 0.1; over 60 corner-level trials it was 1.04 +- 0.11,
// range 0.78-1.26). Rendered with the model the calibration assumes, the held-out RMS is within
// 10 % of the in-sample RMS and the pose spread within 0.7-1.4 of the 1 sigma; rendered through a
// glass wedge (the far face tilted by 0.1 deg, which the model does not know of) the back
// cameras' spread rises beyond that range (1.76 and 2.05 here; 0.05 deg gave 1.29 and 1.45 on
// the four-camera paper rig).
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>

#include "rigcal/calib/calibration_pipeline.h"
#include "rigcal/calib/sim_session.h"
#include "sim_test_rig.h"

namespace rigcal {
namespace {

namespace fs = std::filesystem;

CrossValidation validate_rendered(const std::string& name, double wedge_deg) {
  const fs::path dir = fs::temp_directory_path() / ("rigcal-validate-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  save_rig_config((dir / "rig.yaml").string(), test::sim_test_rig({Side::kFront, Side::kBack, Side::kBack}));
  SimSessionOptions sim;
  sim.rig_path = (dir / "rig.yaml").string();
  sim.out_dir = (dir / "session").string();
  sim.global_sets = 20;
  sim.intrinsic_sets = 10;
  sim.seed = 3;
  sim.wedge_deg = wedge_deg;
  render_session(sim);
  PipelineOptions run;
  run.session_dir = sim.out_dir;
  run.validate_folds = 10;
  run.write_exports = false;
  const PipelineResult result = run_calibration_pipeline(run);
  fs::remove_all(dir);
  EXPECT_TRUE(result.validation.has_value());
  if (!result.validation) return {};
  const CrossValidation& v = *result.validation;
  for (std::size_t k = 0; k < v.cameras.size(); ++k) {
    std::printf("%s %s: in-sample %.4f px, held-out %.4f px, spread / sigma %.3f\n", name.c_str(),
                result.calibration.cameras[k].name.c_str(), v.cameras[k].in_sample.rms_px,
                v.cameras[k].held_out.rms_px, v.cameras[k].spread_ratio);
  }
  return v;
}

TEST(RigcalRunValidate, RenderedWithTheModelHeldOutMatchesInSampleAndSpreadMatchesSigma) {
  const CrossValidation v = validate_rendered("flat", 0);
  ASSERT_EQ(v.cameras.size(), 3u);
  EXPECT_EQ(v.folds, 10);
  EXPECT_EQ(v.held_out_sets.size(), 10u);
  for (const CameraValidation& c : v.cameras) {
    ASSERT_GT(c.in_sample.rms_px, 0);
    EXPECT_GT(c.held_out.count, 0);
    EXPECT_NEAR(c.held_out.rms_px / c.in_sample.rms_px, 1.0, 0.10);
  }
  EXPECT_EQ(v.cameras[0].spread_ratio, 0);  // the master
  for (std::size_t k = 1; k < v.cameras.size(); ++k) {
    EXPECT_GE(v.cameras[k].spread_ratio, 0.7) << k;
    EXPECT_LE(v.cameras[k].spread_ratio, 1.4) << k;
  }
}

TEST(RigcalRunValidate, AGlassWedgeTheModelLacksRaisesTheSpreadAboveSigma) {
  const CrossValidation v = validate_rendered("wedge", 0.1);
  ASSERT_EQ(v.cameras.size(), 3u);
  double largest = 0;
  for (std::size_t k = 1; k < v.cameras.size(); ++k) {
    EXPECT_GT(v.cameras[k].spread_ratio, 1.4) << k;
    largest = std::max(largest, v.cameras[k].spread_ratio);
  }
  EXPECT_GT(largest, 1.6);
}

}  // namespace
}  // namespace rigcal
