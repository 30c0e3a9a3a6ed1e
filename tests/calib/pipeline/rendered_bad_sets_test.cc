// Bad sets in rendered sessions of the four-camera glass rig (config/paper-rig.yaml at a quarter of
// its size, 20 global and 6 intrinsic sets per camera), through the whole pipeline as rigcal-run
// runs it:
//   - one back camera's frame of set 5 is its frame of set 6 (a lost or late trigger): the view is
//     named and taken out, the corner rounds lose nothing for it, and the result is that of the
//     session without the frame;
//   - one back camera moves by 0.3 mm after set 10 (same board poses): the move and its sets are
//     named and the gate fails; with --sets each half calibrates to its own truth;
//   - the clean sessions of the shipped opaque stereo pair: no view taken out, no move.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "rigcal/calib/formats/rig_config.h"
#include "rigcal/calib/pipeline/calibration_comparison.h"
#include "rigcal/calib/pipeline/calibration_pipeline.h"
#include "rigcal/calib/sim/sim_session.h"
#include "support/scratch_dir.h"

namespace rigcal {
namespace {

namespace fs = std::filesystem;

// config/FILE at a quarter of its image size, saved into dir.
std::string quarter_rig(const std::string& file, const fs::path& dir) {
  RigConfig rig = load_rig_config(std::string(RIGCAL_SOURCE_DIR) + "/config/" + file);
  for (CameraConfig& cam : rig.cameras) {
    cam.width /= 4;
    cam.height /= 4;
  }
  const std::string path = (dir / file).string();
  save_rig_config(path, rig);
  return path;
}

PipelineResult calibrate(const fs::path& session, const fs::path& out, const std::string& sets = "") {
  PipelineOptions o;
  o.session_dir = session.string();
  o.out_dir = out.string();
  o.sets = sets;
  o.write_exports = false;
  return run_calibration_pipeline(o);
}

const CameraCalibration& named(const CalibrationResult& r, const std::string& name) {
  for (const CameraCalibration& c : r.cameras) {
    if (c.name == name) return c;
  }
  throw std::runtime_error("no camera " + name);
}

// The largest difference of a camera position component between two results, in units of the
// reference's 1 sigma of it.
double largest_shift_in_sigma(const CalibrationResult& a, const CalibrationResult& ref) {
  double worst = 0;
  for (const CameraCalibration& c : ref.cameras) {
    const CameraCalibration& o = named(a, c.name);
    for (int i = 0; i < 3; ++i) {
      if (c.sigma.t_mm(i) > 0) worst = std::max(worst, std::abs(o.t_mm(i) - c.t_mm(i)) / c.sigma.t_mm(i));
    }
  }
  return worst;
}

class RenderedBadSets : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scratch_ = new test::ScratchDir("rendered-bad-sets");
    SimSessionOptions sim;
    sim.rig_path = quarter_rig("paper-rig.yaml", scratch_->path());
    sim.global_sets = 20;
    sim.intrinsic_sets = 6;
    sim.seed = 3;
    sim.out_dir = (scratch_->path() / "clean").string();
    render_session(sim);
    sim.out_dir = (scratch_->path() / "moved").string();
    sim.move_camera = "cam3";
    sim.move_after_sets = 10;
    sim.move_centre_mm = Eigen::Vector3d(0.3, 0, 0);
    render_session(sim);
  }
  static void TearDownTestSuite() { delete scratch_; }
  static fs::path dir() { return scratch_->path(); }
  static inline test::ScratchDir* scratch_ = nullptr;
};

TEST_F(RenderedBadSets, AFrameOfTheNextTriggerIsNamedAndTheRestCalibratesAsWithoutIt) {
  const fs::path clean = dir() / "clean", late = dir() / "late", without = dir() / "without";
  fs::copy(clean, late, fs::copy_options::recursive);
  fs::copy(clean, without, fs::copy_options::recursive);
  fs::copy_file(clean / "sets/000006/cam3.png", late / "sets/000005/cam3.png",
                fs::copy_options::overwrite_existing);
  fs::remove(without / "sets/000005/cam3.png");  // a missing frame is skipped: the session without it

  const PipelineResult c = calibrate(clean, dir() / "out-clean");
  const PipelineResult l = calibrate(late, dir() / "out-late");
  const PipelineResult w = calibrate(without, dir() / "out-without");
  EXPECT_TRUE(c.calibration.rejected_views.empty()) << c.calibration.rejected_views[0].reason;
  EXPECT_TRUE(c.calibration.camera_moves.empty());
  ASSERT_EQ(l.calibration.rejected_views.size(), 1u);
  const RejectedViewRecord& v = l.calibration.rejected_views[0];
  EXPECT_EQ(v.set, 5);
  EXPECT_EQ(v.camera, "cam3");
  EXPECT_NE(v.reason.find("a frame of another trigger?"), std::string::npos) << v.reason;
  EXPECT_TRUE(l.quality_ok) << l.quality_reason;
  // Corner outliers: no more than the clean session loses.
  EXPECT_LE(l.calibration.residuals.outliers, c.calibration.residuals.outliers);
  // The same calibration as the session without the frame; the clean one but for that frame's share.
  EXPECT_LT(largest_shift_in_sigma(l.calibration, w.calibration), 0.1);
  EXPECT_LT(largest_shift_in_sigma(l.calibration, c.calibration), 1.0);
  std::printf(
      "frame of set 6 in set 5: %s\nagainst the session without it: %.3f sigma; against the clean one: %.3f "
      "sigma\n",
      v.reason.c_str(), largest_shift_in_sigma(l.calibration, w.calibration),
      largest_shift_in_sigma(l.calibration, c.calibration));
}

TEST_F(RenderedBadSets, ACameraThatMovedIsNamedAndEachHalfCalibratesToItsTruth) {
  const fs::path moved = dir() / "moved";
  const PipelineResult all = calibrate(moved, dir() / "out-moved");
  EXPECT_FALSE(all.quality_ok);
  ASSERT_EQ(all.calibration.camera_moves.size(), 1u) << all.quality_reason;
  const CameraMoveRecord& m = all.calibration.camera_moves[0];
  EXPECT_EQ(m.camera, "cam3");
  EXPECT_EQ(m.last_set_before, 10);
  EXPECT_EQ(m.first_set_after, 11);
  EXPECT_NEAR(m.translation_mm, 0.3, 0.05);
  EXPECT_NE(all.quality_reason.find("cam3 moved between sets 10 and 11"), std::string::npos)
      << all.quality_reason;
  EXPECT_EQ(all.quality_sets, (std::vector<int>{10, 11}));
  std::printf("moved: %s\n", all.quality_reason.c_str());

  // Each half against its truth, beside the same half of the clean session (the same board poses
  // and, but for cam3, the same images): the move costs it nothing. (The halves' 1 sigma is itself
  // optimistic on these renders: the clean session's sets 11-20 miss cam4 by 2.9 of it.)
  const CalibrationResult before = load_calibration((moved / "truth.yaml").string());
  const CalibrationResult after = load_calibration((moved / "truth-after-move.yaml").string());
  const CalibrationResult clean_truth = load_calibration((dir() / "clean/truth.yaml").string());
  for (const auto& [sets, truth] : {std::pair<std::string, const CalibrationResult*>{"1-10", &before},
                                    std::pair<std::string, const CalibrationResult*>{"11-20", &after}}) {
    const PipelineResult half = calibrate(moved, dir() / ("out-" + sets), sets);
    const PipelineResult clean = calibrate(dir() / "clean", dir() / ("out-clean-" + sets), sets);
    EXPECT_TRUE(half.quality_ok) << sets << ": " << half.quality_reason;
    EXPECT_TRUE(half.calibration.camera_moves.empty()) << sets;
    EXPECT_EQ(half.calibration.sets.size(), 10u) << sets;
    const CalibrationComparison moved_cmp = compare_calibrations(half.calibration, *truth);
    const CalibrationComparison clean_cmp = compare_calibrations(clean.calibration, clean_truth);
    for (std::size_t k = 1; k < moved_cmp.cameras.size(); ++k) {
      const CameraError& m = moved_cmp.cameras[k];
      const CameraError& c = clean_cmp.cameras[k];
      std::printf(
          "--sets %s %s: %.4f mm from its truth (the clean session's same sets: %.4f), 1 sigma %.4f mm\n",
          sets.c_str(), m.name.c_str(), m.translation_mm, c.translation_mm, m.translation_sigma_mm);
      EXPECT_LT(m.translation_mm, c.translation_mm + m.translation_sigma_mm) << sets << " " << m.name;
    }
    // cam3 lies by its own position, not the other one's.
    const CalibrationResult& other = truth == &before ? after : before;
    const double own = moved_cmp.cameras[2].translation_mm;
    const double across = compare_calibrations(half.calibration, other).cameras[2].translation_mm;
    std::printf("--sets %s cam3: %.4f mm from its own position, %.4f mm from the other\n", sets.c_str(), own,
                across);
    EXPECT_LT(own, 0.5 * across) << sets;
  }
}

TEST_F(RenderedBadSets, ACleanOpaqueStereoSessionLosesNothing) {
  SimSessionOptions sim;
  sim.rig_path = quarter_rig("opaque-stereo.yaml", dir());
  sim.global_sets = 14;
  sim.intrinsic_sets = 8;
  sim.seed = 5;
  sim.out_dir = (dir() / "stereo").string();
  render_session(sim);
  const PipelineResult r = calibrate(dir() / "stereo", dir() / "out-stereo");
  EXPECT_TRUE(r.quality_ok) << r.quality_reason;
  EXPECT_TRUE(r.calibration.rejected_views.empty()) << r.calibration.rejected_views[0].reason;
  EXPECT_TRUE(r.calibration.camera_moves.empty());
}

}  // namespace
}  // namespace rigcal
