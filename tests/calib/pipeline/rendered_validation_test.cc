// Checks a user has on real data, where no truth exists, on rendered sessions through the
// pipeline (rigcal-run --validate, --compare): a three-camera glass rig (front master, two back
// cameras; 640 x 512, the paper's board behind 4 mm of glass), 20 global + 10 intrinsic sets.
//
// --validate 10 (cross_validation.h): 2 global and 1 intrinsic set per fold, so 54 degrees of
// freedom, a spread ratio of 1 +- 0.1 (over 60 corner-level trials 1.04 +- 0.11, range
// 0.78-1.26). Rendered with the model the calibration assumes, the held-out RMS is within 10 % of
// the in-sample RMS and the pose spread within 0.7-1.4 of the 1 sigma; rendered through a glass
// wedge (the far face tilted by 0.1 deg, which the model does not know of) the back cameras'
// spread rises beyond that range (1.76 and 2.05 here; 0.05 deg gave 1.23-1.45 on the four-camera
// paper rig).
//
// --compare (calibration_difference.h): a second session rendered from the first one's truth with
// cam2 moved by a known 0.3 mm, new board poses and new noise: cam2's difference is the move
// within its 1 sigma, and cam3 and n, which did not change, differ by no more than their 1 sigma
// allow (chi2 of 7 degrees of freedom).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>

#include "rigcal/calib/pipeline/calibration_pipeline.h"
#include "rigcal/calib/sim/sim_session.h"
#include "support/scratch_dir.h"
#include "support/sim_test_rig.h"

namespace rigcal {
namespace {

namespace fs = std::filesystem;

class RenderedValidation : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scratch_ = new test::ScratchDir("rendered-validation");
    dir_ = new fs::path(scratch_->path());
    save_rig_config((*dir_ / "rig.yaml").string(),
                    test::sim_test_rig({Side::kFront, Side::kBack, Side::kBack}));
    render("flat", 3, 0, "");
    flat_ = new PipelineResult(calibrate("flat", 10, ""));
  }
  static void TearDownTestSuite() {
    delete dir_;
    delete scratch_;
    delete flat_;
  }

  static std::string session(const std::string& name) { return (*dir_ / name).string(); }

  static void render(const std::string& name, std::uint64_t seed, double wedge_deg,
                     const std::string& truth_in) {
    SimSessionOptions sim;
    sim.rig_path = (*dir_ / "rig.yaml").string();
    sim.out_dir = session(name);
    sim.global_sets = 20;
    sim.intrinsic_sets = 10;
    sim.seed = seed;
    sim.wedge_deg = wedge_deg;
    sim.truth_in = truth_in;
    render_session(sim);
  }

  static PipelineResult calibrate(const std::string& name, int folds, const std::string& compare) {
    PipelineOptions run;
    run.session_dir = session(name);
    run.validate_folds = folds;
    run.compare_path = compare;
    run.write_exports = false;
    const PipelineResult result = run_calibration_pipeline(run);
    if (result.validation) {
      const CrossValidation& v = *result.validation;
      for (std::size_t k = 0; k < v.cameras.size(); ++k) {
        std::printf("%s %s: in-sample %.4f px, held-out %.4f px, spread / sigma %.3f\n", name.c_str(),
                    result.calibration.cameras[k].name.c_str(), v.cameras[k].in_sample.rms_px,
                    v.cameras[k].held_out.rms_px, v.cameras[k].spread_ratio);
      }
    }
    return result;
  }

  static inline test::ScratchDir* scratch_ = nullptr;
  static inline fs::path* dir_ = nullptr;
  static inline PipelineResult* flat_ = nullptr;
};

TEST_F(RenderedValidation, WithTheModelHeldOutMatchesInSampleAndSpreadMatchesSigma) {
  ASSERT_TRUE(flat_->validation.has_value());
  const CrossValidation& v = *flat_->validation;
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
  EXPECT_TRUE(fs::exists(*dir_ / "flat" / "calibration" / "report" / "validation.png"));
}

// A 0.1 deg glass wedge, which the model lacks, bends every view's corners by a smooth field: the
// views' error fields (view_error_field.h) grow several times over the flat glass's, and the
// covariance that carries them still covers the folds' spread (with the corners' noise alone it
// fell short by 1.4-1.6x).
TEST_F(RenderedValidation, AGlassWedgeTheModelLacksShowsAsViewFieldsThatTheSigmaCarries) {
  render("wedge", 3, 0.1, "");
  const PipelineResult r = calibrate("wedge", 10, "");
  ASSERT_TRUE(r.validation.has_value());
  ASSERT_TRUE(r.calibration.covariance.has_value());
  ASSERT_TRUE(flat_->calibration.covariance.has_value());
  const double flat_tau = flat_->calibration.covariance->view_field_px;
  const double wedge_tau = r.calibration.covariance->view_field_px;
  std::printf("views' error field: %.4f px with the wedge, %.4f px with flat glass\n", wedge_tau, flat_tau);
  EXPECT_GT(wedge_tau, 3 * flat_tau);
  const CrossValidation& v = *r.validation;
  ASSERT_EQ(v.cameras.size(), 3u);
  for (std::size_t k = 1; k < v.cameras.size(); ++k) {
    std::printf("cam%zu: fold spread / 1 sigma %.2f\n", k + 1, v.cameras[k].spread_ratio);
    EXPECT_GE(v.cameras[k].spread_ratio, 0.7) << k;
    EXPECT_LE(v.cameras[k].spread_ratio, 1.4) << k;
  }
}

TEST_F(RenderedValidation, CompareFindsAKnownMoveAndNothingElse) {
  CalibrationResult truth = load_calibration(session("flat") + "/truth.yaml");
  const Eigen::Vector3d move(0.3, 0, 0);
  ASSERT_EQ(truth.cameras[1].name, "cam2");
  truth.cameras[1].t_mm += move;
  save_calibration((*dir_ / "moved-truth.yaml").string(), truth);
  render("moved", 4, 0, (*dir_ / "moved-truth.yaml").string());
  const PipelineResult r = calibrate("moved", 0, flat_->calibration_path);
  ASSERT_TRUE(r.comparison.has_value());
  const CalibrationDifference& d = *r.comparison;
  ASSERT_EQ(d.cameras.size(), 3u);
  EXPECT_EQ(d.cameras[0].dof, 0);  // the master
  // This minus the file: the move, within its 1 sigma, and far beyond the 1 sigma in x.
  const CameraDifference& moved = d.cameras[1];
  double chi2 = 0;
  for (int i = 0; i < 3; ++i) {
    const double z = (moved.t_mm(i) - move(i)) / moved.t_sigma_mm(i);
    EXPECT_LT(std::abs(z), 3.5) << i;
    chi2 += z * z;
  }
  EXPECT_GT(moved.t_mm(0) / moved.t_sigma_mm(0), 5);
  // cam3 and n did not change: chi2 over 7 components, 99.9 % below 24.3.
  chi2 = d.cameras[2].chi2 + std::pow(d.index / d.index_sigma, 2);
  std::printf(
      "unchanged cam3 and n: chi2 %.2f for 7 dof; moved cam2: dt %.4f %.4f %.4f mm +- %.4f %.4f %.4f\n", chi2,
      moved.t_mm(0), moved.t_mm(1), moved.t_mm(2), moved.t_sigma_mm(0), moved.t_sigma_mm(1),
      moved.t_sigma_mm(2));
  EXPECT_LT(chi2, 24.3);
  EXPECT_EQ(d.cameras[2].dof, 6);
  EXPECT_TRUE(fs::exists(fs::path(r.report_path).parent_path() / "comparison.png"));
}

TEST_F(RenderedValidation, RefusesTwoStageValidationAndACompareFileOfAnotherRigBeforeWritingAResult) {
  PipelineOptions run;
  run.session_dir = session("flat");
  run.out_dir = (*dir_ / "refused").string();
  run.write_exports = false;
  run.two_stage = true;
  run.validate_folds = 10;
  try {
    run_calibration_pipeline(run);
    ADD_FAILURE() << "two-stage validation accepted";
  } catch (const PipelineError& e) {
    EXPECT_NE(std::string(e.what()).find("--validate"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(*dir_ / "refused" / "calibration.yaml"));

  CalibrationResult other = flat_->calibration;
  other.cameras.pop_back();
  // A calibration of a rig without cam3 names it nowhere: not in its covariance or 3D test either.
  other.covariance.reset();
  other.validation_3d.reset();
  save_calibration((*dir_ / "other.yaml").string(), other);
  run.two_stage = false;
  run.validate_folds = 0;
  run.compare_path = (*dir_ / "other.yaml").string();
  try {
    run_calibration_pipeline(run);
    ADD_FAILURE() << "a compare file without cam3 accepted";
  } catch (const PipelineError& e) {
    EXPECT_NE(std::string(e.what()).find("no camera cam3"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(*dir_ / "refused" / "calibration.yaml"));
}

}  // namespace
}  // namespace rigcal
