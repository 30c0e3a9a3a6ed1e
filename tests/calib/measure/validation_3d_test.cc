// The 3D acceptance test against truth: exact data measure the board exactly, noisy data measure
// it as well as the rig's covariance predicts, and a calibration that ignores the glass fails it.

#include "rigcal/calib/measure/validation_3d.h"

#include <gtest/gtest.h>

#include <array>
#include <map>

#include "support/solved_rig.h"

namespace rigcal {
namespace {

BoardGrid grid(const RigProblem& p) { return {p.board.cols, p.board.rows, p.board.square_mm}; }

// Corner pairs of a fully seen cols x rows board on a row, a column or a diagonal, counted
// independently of the code: rows C(cols, 2) each, columns C(rows, 2) each, and per diagonal step
// k, (cols - k)(rows - k) pairs in each of the two diagonal directions.
int lengths_of_a_full_board(int cols, int rows) {
  int n = rows * cols * (cols - 1) / 2 + cols * rows * (rows - 1) / 2;
  for (int k = 1; k < std::min(cols, rows); ++k) n += 2 * (cols - k) * (rows - k);
  return n;
}

TEST(Validation3d, ExactDataMeasureTheBoardExactly) {
  const testing::SyntheticRig rig = testing::make_synthetic_rig(testing::distorted_four_camera_rig(0, 1));
  const MeasurementRig m = measurement_rig(testing::calibration_at(rig.problem, rig.truth), "truth");
  RigSolution truth;
  truth.state = rig.truth;
  const Validation3dResult v = validate_3d(m, grid(rig.problem), board_sets(rig.problem, truth));
  ASSERT_EQ(v.figures.pairs.size(), 6u);  // every pair of the four cameras: front, back and mixed
  EXPECT_EQ(v.failed_points, 0);
  for (const Validation3dPair& p : v.figures.pairs) {
    EXPECT_EQ(p.figures.sets, 20) << p.a << "+" << p.b;
    EXPECT_EQ(p.figures.lengths, 20 * lengths_of_a_full_board(14, 13)) << p.a << "+" << p.b;
    EXPECT_LT(p.figures.length_error_mm.max, 1e-6) << p.a << "+" << p.b;
    EXPECT_LT(p.figures.shape_error_mm.max, 1e-6) << p.a << "+" << p.b;
  }
  EXPECT_EQ(v.figures.all.lengths, 6 * 20 * lengths_of_a_full_board(14, 13));
}

// 0.1 px of noise, the joint solve, then fresh views of the board (other poses, other noise) measured
// with it: every pair's length and shape errors as the covariance predicts them (pixel noise of the
// measurement and the calibration's uncertainty), pooled over three calibrations, since each
// session draws its calibration error once. The calibration's own views measure better than that
// (it fitted their noise): the figures rigcal-run reports in-sample are a consistency check, the
// held-out ones (--validate) what a measurement will see.
TEST(Validation3d, FreshDataMeasureAsTheCovariancePredicts) {
  std::map<std::string, std::array<double, 4>> sums;  // pair -> length, predicted, shape, predicted (squares)
  for (unsigned session = 0; session < 3; ++session) {
    const testing::SolvedRig solved =
        testing::solve_rig_jointly(testing::distorted_four_camera_rig(0.1, 2 + session));
    const MeasurementRig m = measurement_rig(solved.calibration, "solved");
    ASSERT_TRUE(m.has_covariance);
    const testing::SyntheticRig fresh =
        testing::make_synthetic_rig(testing::distorted_four_camera_rig(0.1, 50 + session));
    RigSolution truth;
    truth.state = fresh.truth;
    const Validation3dResult v = validate_3d(m, grid(fresh.problem), board_sets(fresh.problem, truth));
    ASSERT_EQ(v.figures.pairs.size(), 6u);
    for (const Validation3dPair& p : v.figures.pairs) {
      const Validation3dFigures& f = p.figures;
      std::array<double, 4>& a = sums[p.a + "+" + p.b];
      a[0] += f.length_error_mm.rms * f.length_error_mm.rms;
      a[1] += f.length_error_mm.predicted_rms * f.length_error_mm.predicted_rms;
      a[2] += f.shape_error_mm.rms * f.shape_error_mm.rms;
      a[3] += f.shape_error_mm.predicted_rms * f.shape_error_mm.predicted_rms;
    }
  }
  for (const auto& [pair, a] : sums) {
    const double length = std::sqrt(a[0] / a[1]), shape = std::sqrt(a[2] / a[3]);
    std::printf("%s: length error RMS / predicted %.3f, shape %.3f (RMS %.4f, %.4f mm)\n", pair.c_str(),
                length, shape, std::sqrt(a[0] / 3), std::sqrt(a[2] / 3));
    EXPECT_GT(length, 0.8) << pair;
    EXPECT_LT(length, 1.25) << pair;
    EXPECT_GT(shape, 0.8) << pair;
    EXPECT_LT(shape, 1.25) << pair;
  }
}

// The same calibration on its own views: below the prediction (it fitted their noise), never above.
TEST(Validation3d, TheCalibrationsOwnViewsMeasureNoWorseThanPredicted) {
  const testing::SolvedRig solved = testing::solve_rig_jointly(testing::distorted_four_camera_rig(0.1, 2));
  const MeasurementRig m = measurement_rig(solved.calibration, "solved");
  const Validation3dResult v =
      validate_3d(m, grid(solved.rig.problem), board_sets(solved.rig.problem, solved.solution));
  ASSERT_EQ(v.figures.pairs.size(), 6u);
  for (const Validation3dPair& p : v.figures.pairs) {
    EXPECT_GT(p.figures.length_error_mm.rms, 0.5 * p.figures.length_error_mm.predicted_rms)
        << p.a << "+" << p.b;
    EXPECT_LT(p.figures.length_error_mm.rms, 1.15 * p.figures.length_error_mm.predicted_rms)
        << p.a << "+" << p.b;
  }
  // The curve: one bin per square of nominal length, from one square to the diagonal.
  ASSERT_FALSE(v.all.nominal_mm.empty());
  EXPECT_NEAR(v.all.nominal_mm.front(), 18, 1e-9);
  EXPECT_LT(v.all.nominal_mm.back(), 12 * std::hypot(13.0, 12.0) + 12);
}

// The calibration that ignores the glass (every camera as if it saw the print directly, d = 0)
// absorbs the refraction into the back cameras' poses and intrinsics; the acceptance test shows
// what that costs in millimetres. (Its own prediction is large too: the model error inflates the
// pixel sigma its residuals give.)
TEST(Validation3d, IgnoringTheGlassFailsTheAcceptanceTest) {
  testing::SyntheticRigOptions o = testing::distorted_four_camera_rig(0.1, 3);
  testing::SolvedRig refractive = testing::solve_rig_jointly(o);
  testing::SyntheticRig ignoring = testing::make_synthetic_rig(o);
  ignoring.problem.glass.thickness_mm = 0;
  const std::vector<CameraIntrinsicsStart> starts =
      initialize_intrinsics(ignoring.problem, IntrinsicsInitOptions{});
  for (std::size_t k = 0; k < starts.size(); ++k)
    ignoring.problem.cameras[k].intrinsics = starts[k].intrinsics;
  RigSolveOptions solve;
  solve.refine_intrinsics = true;
  const RigSolution s = calibrate_rig(ignoring.problem, solve);
  CalibrationResult cal = testing::calibration_at(ignoring.problem, s.state);
  cal.residuals = s.overall;
  std::vector<std::string> names;
  for (const RigCamera& c : ignoring.problem.cameras) names.push_back(c.name);
  cal.covariance = measurement_covariance(s, names, {}, true);
  const Validation3dResult bad =
      validate_3d(measurement_rig(cal, "no glass"), grid(ignoring.problem), board_sets(ignoring.problem, s));
  const Validation3dResult good =
      validate_3d(measurement_rig(refractive.calibration, "glass"), grid(refractive.rig.problem),
                  board_sets(refractive.rig.problem, refractive.solution));
  const Validation3dFigures& b = bad.figures.all;
  const Validation3dFigures& g = good.figures.all;
  std::printf(
      "ignoring the glass: length RMS %.4f mm (predicted %.4f), shape RMS %.4f mm; with it: %.4f, %.4f\n",
      b.length_error_mm.rms, b.length_error_mm.predicted_rms, b.shape_error_mm.rms, g.length_error_mm.rms,
      g.shape_error_mm.rms);
  EXPECT_GT(b.length_error_mm.rms, 3 * g.length_error_mm.rms);
  EXPECT_GT(b.shape_error_mm.rms, 3 * g.shape_error_mm.rms);
}

}  // namespace
}  // namespace rigcal
