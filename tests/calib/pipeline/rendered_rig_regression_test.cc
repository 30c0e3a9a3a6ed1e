// The rendered four-camera glass rig (config/paper-rig.yaml: 2 front, 2 back cameras, 4 mm glass,
// 20 global + 15 intrinsic sets per camera), rendered at a quarter of the size to keep it quick,
// through the whole pipeline three ways: the joint problem (the default), two-stage, and
// two-stage with calibration.refine_intrinsics (which refines the intrinsics from the global sets
// alone and made the far-side cameras worse: 0.024 -> 0.052 mm on a full-size session). The
// joint problem must be no worse than two-stage on the far-side cameras, against the truth.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "rigcal/calib/formats/rig_config.h"
#include "rigcal/calib/pipeline/calibration_comparison.h"
#include "rigcal/calib/pipeline/calibration_pipeline.h"
#include "rigcal/calib/sim/sim_session.h"
#include "support/scratch_dir.h"

namespace rigcal {
namespace {

namespace fs = std::filesystem;

struct FarSide {
  double translation_mm = 0;  // RMS over the back cameras of |t - t_truth|
  double rotation_deg = 0;
};

FarSide far_side(const CalibrationResult& estimate, const CalibrationResult& truth) {
  const CalibrationComparison cmp = compare_calibrations(estimate, truth);
  FarSide f;
  int n = 0;
  for (const CameraError& e : cmp.cameras) {
    if (e.side != Side::kBack) continue;
    f.translation_mm += e.translation_mm * e.translation_mm;
    f.rotation_deg += e.rotation_deg * e.rotation_deg;
    ++n;
  }
  f.translation_mm = std::sqrt(f.translation_mm / n);
  f.rotation_deg = std::sqrt(f.rotation_deg / n);
  return f;
}

TEST(RenderedRigRegression, JointIsNoWorseThanTwoStageOnTheFarSide) {
  const test::ScratchDir scratch("rendered-rig");
  const fs::path dir = scratch.path();
  RigConfig rig = load_rig_config(std::string(RIGCAL_SOURCE_DIR) + "/config/paper-rig.yaml");
  for (CameraConfig& cam : rig.cameras) {
    cam.width /= 4;
    cam.height /= 4;
  }
  save_rig_config((dir / "rig.yaml").string(), rig);
  rig.calibration.refine_intrinsics = true;
  save_rig_config((dir / "rig-refine.yaml").string(), rig);

  SimSessionOptions sim;
  sim.rig_path = (dir / "rig.yaml").string();
  sim.out_dir = (dir / "session").string();
  sim.seed = 1;
  const CalibrationResult truth = render_session(sim);

  auto run = [&](const std::string& name, bool two_stage, const std::string& rig_file) {
    PipelineOptions o;
    o.session_dir = sim.out_dir;
    o.rig_path = (dir / rig_file).string();
    o.out_dir = (dir / name).string();
    o.two_stage = two_stage;
    o.write_report = false;
    o.write_exports = false;
    const PipelineResult r = run_calibration_pipeline(o);
    // A clean session: no view taken out, no camera moved (the false-alarm check of the screen).
    EXPECT_TRUE(r.calibration.rejected_views.empty())
        << name << ": " << r.calibration.rejected_views[0].reason;
    EXPECT_TRUE(r.calibration.camera_moves.empty()) << name;
    const FarSide f = far_side(r.calibration, truth);
    std::printf("%-26s far side: translation %.4f mm, rotation %.5f deg (RMS over cam3, cam4)\n",
                name.c_str(), f.translation_mm, f.rotation_deg);
    return f;
  };
  const FarSide joint = run("joint", false, "rig.yaml");
  const FarSide two = run("two-stage", true, "rig.yaml");
  const FarSide refined = run("two-stage refine_intrinsics", true, "rig-refine.yaml");
  EXPECT_LE(joint.translation_mm, two.translation_mm);
  EXPECT_LE(joint.rotation_deg, two.rotation_deg);
  EXPECT_LE(joint.translation_mm, refined.translation_mm);
}

}  // namespace
}  // namespace rigcal
