#include "rigcal/calib/solve/rig_calibration.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <set>

#include "rigcal/calib/solve/intrinsics_initialization.h"
#include "rigcal/calib/solve/rig_initialization.h"
#include "support/synthetic_rig.h"

namespace rigcal {
namespace {

using testing::four_camera_rig;
using testing::make_synthetic_rig;
using testing::relative_rotation_error;
using testing::relative_translation_error;

void expect_truth(const RigSolution& s, const RigState& truth, double tol) {
  for (std::size_t k = 0; k < truth.camera_from_master.size(); ++k) {
    if (truth.camera_from_master[k].t.norm() < 1e-9) continue;  // the master
    EXPECT_LT(relative_rotation_error(s.state.camera_from_master[k], truth.camera_from_master[k]), tol) << k;
    EXPECT_LT(relative_translation_error(s.state.camera_from_master[k], truth.camera_from_master[k]), tol)
        << k;
  }
  for (std::size_t i = 0; i < truth.set_ids.size(); ++i) {
    EXPECT_LT(relative_translation_error(s.state.master_from_board[i], truth.master_from_board[i]), tol) << i;
    EXPECT_LT(rotation_distance_deg(s.state.master_from_board[i].R, truth.master_from_board[i].R), tol * 180)
        << i;
  }
}

TEST(RigCalibration, ZeroNoiseFourCameraRigRecoversTruth) {
  auto rig = make_synthetic_rig(four_camera_rig());
  rig.problem.glass.index = 1.4;  // start away from the truth 1.5
  const RigSolution s = calibrate_rig(rig.problem, RigSolveOptions{});
  EXPECT_TRUE(s.converged);
  expect_truth(s, rig.truth, 1e-9);
  EXPECT_NEAR(s.state.index, 1.5, 1.5e-9);
  EXPECT_TRUE(s.index.estimated);
  EXPECT_LT(s.final_rms_px, 1e-7);
  EXPECT_GT(s.initial_rms_px, 0.1);  // refraction ignored by the PnP start is visible
  EXPECT_TRUE(s.outliers.empty());
  EXPECT_EQ(s.overall.count, 4 * 20 * 182);
  ASSERT_EQ(s.per_camera.size(), 4u);
  ASSERT_EQ(s.per_set.size(), 20u);
  EXPECT_EQ(s.per_camera[3].count, 20 * 182);
  // The before/after residuals are there for every corner.
  ASSERT_EQ(s.residuals.size(), rig.problem.observations.size());
  EXPECT_EQ(s.residuals[0].before.size(), rig.problem.observations[0].ids.size());
}

TEST(RigCalibration, ZeroNoiseWithThicknessFreeRecoversBothAndReportsTheirCorrelation) {
  auto rig = make_synthetic_rig(four_camera_rig());
  rig.problem.glass.index = 1.45;
  rig.problem.glass.thickness_mm = 3.8;
  rig.problem.glass.estimate_thickness = true;
  const RigSolution s = calibrate_rig(rig.problem, RigSolveOptions{});
  expect_truth(s, rig.truth, 1e-9);
  EXPECT_NEAR(s.state.index, 1.5, 1.5e-9);
  EXPECT_NEAR(s.state.thickness_mm, 4.0, 4e-9);
  ASSERT_FALSE(s.correlations.empty());
  EXPECT_EQ(s.correlations[0].a, "n");
  EXPECT_EQ(s.correlations[0].b, "d");
  EXPECT_GT(std::abs(s.correlations[0].value), 0.5);  // NOTES.md: n and d are strongly coupled
}

TEST(RigCalibration, BackCameraAsMasterAndFixedIndex) {
  auto opts = four_camera_rig();
  opts.master = 2;
  auto rig = make_synthetic_rig(opts);
  rig.problem.glass.estimate_index = false;
  const RigSolution s = calibrate_rig(rig.problem, RigSolveOptions{});
  expect_truth(s, rig.truth, 1e-9);
  EXPECT_EQ(s.state.index, 1.5);
  EXPECT_FALSE(s.index.estimated);
  EXPECT_EQ(s.covariance.index_offset, -1);
}

TEST(RigCalibration, RefinedIntrinsicsRecoverTruthFromAPerturbedStart) {
  auto opts = four_camera_rig();
  opts.intrinsics.p[kK1] = -0.08;
  opts.intrinsics.p[kP1] = 0.0005;
  auto rig = make_synthetic_rig(opts);
  for (int k = 0; k < 4; ++k) {
    auto& p = rig.problem.cameras[k].intrinsics.p;
    p[kFx] += 5 + k;
    p[kFy] -= 4;
    p[kCx] += 3;
    p[kCy] -= 2;
    p[kK1] = -0.07;
  }
  RigSolveOptions options;
  options.refine_intrinsics = true;
  const RigSolution s = calibrate_rig(rig.problem, options);
  expect_truth(s, rig.truth, 1e-8);
  for (int k = 0; k < 4; ++k) {
    for (int i = 0; i < kNumIntrinsics; ++i) {
      EXPECT_NEAR(s.state.intrinsics[k].p[i], opts.intrinsics.p[i],
                  1e-6 * std::max(1.0, std::abs(opts.intrinsics.p[i])))
          << "camera " << k << " intrinsic " << i;
    }
    EXPECT_GE(s.covariance.intrinsics_offset[k], 0);
  }
}

// With noise the errors must be what the covariance says: over trials, the squared errors
// normalised by the reported variances average to about 1 for every parameter kind.
TEST(RigCalibration, NoisyErrorsAreConsistentWithReportedSigma) {
  const int trials = 8;
  double sum_z2 = 0;
  int count = 0;
  double sum_z2_n = 0;
  for (int trial = 0; trial < trials; ++trial) {
    auto rig = make_synthetic_rig(four_camera_rig(0.3, 100 + trial));
    RigSolveOptions options;
    const RigSolution s = calibrate_rig(rig.problem, options);
    ASSERT_TRUE(s.covariance.valid);
    EXPECT_NEAR(s.covariance.noise_px, 0.3, 0.01);  // estimated from the residuals
    for (int k = 1; k < 4; ++k) {
      const auto est = pose_to_params(s.state.camera_from_master[k]);
      const auto tru = pose_to_params(rig.truth.camera_from_master[k]);
      const Eigen::Matrix<double, 6, 6> C = s.covariance.camera_pose(k);
      for (int i = 0; i < 6; ++i) {
        const double z = (est[i] - tru[i]) / std::sqrt(C(i, i));
        sum_z2 += z * z;
        ++count;
      }
      EXPECT_NEAR(s.camera_sigma[k].t_mm(0), std::sqrt(C(3, 3)), 1e-15);
    }
    const double zn = (s.state.index - 1.5) / s.index.sigma;
    sum_z2_n += zn * zn;
  }
  // 8 trials x 18 pose components: the mean of z^2 is 1 within sampling error (chi^2, ~ +-0.35).
  EXPECT_GT(sum_z2 / count, 0.5);
  EXPECT_LT(sum_z2 / count, 1.6);
  EXPECT_LT(sum_z2_n / trials, 4.0);  // 8 samples of one parameter: loose, but catches a 3x sigma error
}

// Intrinsics fixed at an estimate that is off (here: drawn from a known covariance, as Zhang's
// estimate would be) move the camera poses by more than pixel noise does. Given that covariance,
// the reported covariance must account for both: over trials the camera-pose errors' Mahalanobis
// distances average to the 6 of a chi^2 with 6 degrees of freedom. Without it the same errors are
// several times the reported sigma.
TEST(RigCalibration, IntrinsicsUncertaintyIsCarriedIntoTheReportedCovariance) {
  // A Zhang-like covariance over fx, fy, cx, cy, k1, k2 (skew, p1, p2, k3 fixed): 1 sigma
  // 0.6 / 0.6 / 0.5 / 0.5 px, 3e-4 / 2e-3, with fx-fy and cx-k1 correlated.
  Eigen::MatrixXd L = Eigen::MatrixXd::Zero(kNumIntrinsics, kNumIntrinsics);
  L(kFx, kFx) = 0.6;
  L(kFy, kFx) = 0.55;
  L(kFy, kFy) = 0.24;
  L(kCx, kCx) = 0.5;
  L(kCy, kCy) = 0.5;
  L(kK1, kCx) = 1.5e-4;
  L(kK1, kK1) = 2.6e-4;
  L(kK2, kK2) = 2e-3;
  const Eigen::MatrixXd cov_I = L * L.transpose();

  const int trials = 10;
  double chi2_with = 0, chi2_without = 0;
  int samples = 0;
  std::mt19937 rng(5);
  std::normal_distribution<double> normal(0, 1);
  for (int trial = 0; trial < trials; ++trial) {
    auto rig = make_synthetic_rig(four_camera_rig(0.1, 200 + trial));
    for (RigCamera& c : rig.problem.cameras) {
      Eigen::VectorXd z(kNumIntrinsics);
      for (int i = 0; i < kNumIntrinsics; ++i) z(i) = normal(rng);
      const Eigen::VectorXd dI = L * z;
      for (int i = 0; i < kNumIntrinsics; ++i) c.intrinsics.p[i] += dI(i);
    }
    RigSolveOptions options;
    options.outlier_sigmas = 0;
    const RigSolution without = calibrate_rig(rig.problem, options);
    options.intrinsics_covariance.assign(4, cov_I);
    const RigSolution with = calibrate_rig(rig.problem, options);
    ASSERT_TRUE(with.covariance.valid);
    EXPECT_TRUE(with.covariance.includes_intrinsics);
    EXPECT_FALSE(without.covariance.includes_intrinsics);
    for (int k = 1; k < 4; ++k) {
      const auto est = pose_to_params(with.state.camera_from_master[k]);
      const auto tru = pose_to_params(rig.truth.camera_from_master[k]);
      Eigen::Matrix<double, 6, 1> e;
      for (int i = 0; i < 6; ++i) e(i) = est[i] - tru[i];
      chi2_with += e.dot(with.covariance.camera_pose(k).ldlt().solve(e));
      chi2_without += e.dot(without.covariance.camera_pose(k).ldlt().solve(e));
      ++samples;
    }
  }
  // 30 samples, correlated within a trial (the master's intrinsics move every camera): the mean
  // of chi^2 / 6 is 1 within about +-0.4.
  EXPECT_GT(chi2_with / (6 * samples), 0.5);
  EXPECT_LT(chi2_with / (6 * samples), 1.6);
  EXPECT_GT(chi2_without / (6 * samples), 5.0);
  std::printf("mean chi^2 / 6 of the camera poses: %.2f with the intrinsics' covariance, %.2f without\n",
              chi2_with / (6 * samples), chi2_without / (6 * samples));
}

TEST(RigCalibration, PredictedCovarianceAtTruthMatchesTheEstimatedOne) {
  auto rig = make_synthetic_rig(four_camera_rig(0.2, 7));
  const RigSolution s = calibrate_rig(rig.problem, RigSolveOptions{});
  RigSolveOptions predict;
  predict.max_iterations = 0;
  predict.noise_px = 0.2;
  predict.outlier_sigmas = 0;
  const RigSolution at_truth = calibrate_rig(rig.problem, predict, rig.truth);
  ASSERT_TRUE(at_truth.covariance.valid);
  EXPECT_EQ(at_truth.covariance.noise_px, 0.2);
  for (int k = 1; k < 4; ++k) {
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(at_truth.camera_sigma[k].t_mm(i) / s.camera_sigma[k].t_mm(i), 1.0, 0.1);
    }
  }
  EXPECT_NEAR(at_truth.index.sigma / s.index.sigma, 1.0, 0.1);
}

TEST(RigCalibration, GrossOutliersAreReportedAndRemoved) {
  auto rig = make_synthetic_rig(four_camera_rig(0.2, 11));
  std::set<std::tuple<int, int, int>> planted;
  for (int k = 0; k < 15; ++k) {
    RigObservation& obs = rig.problem.observations[(k * 7) % rig.problem.observations.size()];
    const int j = (k * 31) % obs.ids.size();
    obs.pixels[j] += Eigen::Vector2d(4 + k, -3);  // a reflection, a misdetection
    planted.insert({obs.set, obs.camera, obs.ids[j]});
  }
  for (RobustLossKind loss : {RobustLossKind::kNone, RobustLossKind::kHuber, RobustLossKind::kCauchy}) {
    RigSolveOptions options;
    options.loss = loss;
    const RigSolution s = calibrate_rig(rig.problem, options);
    std::set<std::tuple<int, int, int>> found;
    for (const RigOutlier& o : s.outliers) found.insert({o.set, o.camera, o.id});
    for (const auto& p : planted) EXPECT_TRUE(found.count(p)) << "loss " << static_cast<int>(loss);
    EXPECT_LE(found.size(), planted.size() + 2);
    EXPECT_EQ(s.overall.outliers, static_cast<int>(s.outliers.size()));
    EXPECT_LT(s.overall.rms_px, 0.35);
    expect_truth(s, rig.truth, 2e-3);
  }
}

TEST(RigCalibration, ProgressCallbackSeesIterationsAndCanStop) {
  auto rig = make_synthetic_rig(four_camera_rig(0.1, 3));
  RigSolveOptions options;
  int calls = 0;
  options.progress = [&](const SolveProgress& p) {
    EXPECT_GE(p.cost, 0);
    ++calls;
    return p.iteration < 1;
  };
  const RigSolution s = calibrate_rig(rig.problem, options);
  EXPECT_GE(calls, 2);
  EXPECT_LE(s.iterations, 3 * (options.max_outlier_rounds + 1));
}

RigErrorKind error_kind(const RigProblem& problem, const RigSolveOptions& options,
                        std::vector<std::string>* cameras, std::string* what) {
  try {
    calibrate_rig(problem, options);
  } catch (const RigCalibrationError& e) {
    *cameras = e.cameras();
    *what = e.what();
    return e.kind();
  }
  ADD_FAILURE() << "no error";
  return RigErrorKind::kSolveFailed;
}

TEST(RigCalibration, TooFewViewsNamesTheCamera) {
  auto rig = make_synthetic_rig(four_camera_rig());
  auto& obs = rig.problem.observations;
  obs.erase(std::remove_if(obs.begin(), obs.end(),
                           [](const RigObservation& o) { return o.camera == 3 && o.set > 1; }),
            obs.end());
  std::vector<std::string> cams;
  std::string what;
  EXPECT_EQ(error_kind(rig.problem, {}, &cams, &what), RigErrorKind::kTooFewViews);
  EXPECT_EQ(cams, std::vector<std::string>{"back2"});
  EXPECT_NE(what.find("back2 (2)"), std::string::npos) << what;
}

TEST(RigCalibration, DisconnectedCamerasAreNamed) {
  auto rig = make_synthetic_rig(four_camera_rig());
  auto& obs = rig.problem.observations;
  // back1 and back2 see only sets 0-9, the front cameras only sets 10-19.
  obs.erase(std::remove_if(obs.begin(), obs.end(),
                           [](const RigObservation& o) { return (o.camera >= 2) != (o.set < 10); }),
            obs.end());
  std::vector<std::string> cams;
  std::string what;
  EXPECT_EQ(error_kind(rig.problem, {}, &cams, &what), RigErrorKind::kDisconnected);
  EXPECT_EQ(cams, (std::vector<std::string>{"back1", "back2"}));
  EXPECT_NE(what.find("back1, back2"), std::string::npos) << what;
}

TEST(RigCalibration, ChainedCamerasNeedNoSetWithTheMaster) {
  auto rig = make_synthetic_rig(four_camera_rig());
  auto& obs = rig.problem.observations;
  // back2 never sees a set with front1 (the master), only with front2 and back1.
  obs.erase(std::remove_if(obs.begin(), obs.end(),
                           [](const RigObservation& o) {
                             return (o.camera == 3 && o.set < 10) || (o.camera == 0 && o.set >= 10);
                           }),
            obs.end());
  const RigSolution s = calibrate_rig(rig.problem, RigSolveOptions{});
  expect_truth(s, rig.truth, 1e-9);
}

TEST(RigCalibration, ParallelViewsAreRefusedWhenEstimatingTheIndex) {
  auto opts = four_camera_rig();
  opts.max_board_tilt_deg = 0;
  auto rig = make_synthetic_rig(opts);
  std::vector<std::string> cams;
  std::string what;
  EXPECT_EQ(error_kind(rig.problem, {}, &cams, &what), RigErrorKind::kParallelViews);
  EXPECT_NE(what.find("tilt the board"), std::string::npos) << what;
  // Poses alone are fine from parallel views: a warning, and the truth.
  rig.problem.glass.estimate_index = false;
  const RigSolution s = calibrate_rig(rig.problem, RigSolveOptions{});
  expect_truth(s, rig.truth, 1e-9);
  EXPECT_FALSE(s.warnings.empty());
}

TEST(RigCalibration, NanAndOutOfImageCornersAreBadInput) {
  for (const Eigen::Vector2d& bad :
       {Eigen::Vector2d(NAN, 10), Eigen::Vector2d(2600, 10), Eigen::Vector2d(5, -3)}) {
    auto rig = make_synthetic_rig(four_camera_rig());
    rig.problem.observations[5].pixels[17] = bad;
    std::vector<std::string> cams;
    std::string what;
    EXPECT_EQ(error_kind(rig.problem, {}, &cams, &what), RigErrorKind::kBadCorner);
    const RigObservation& o = rig.problem.observations[5];
    EXPECT_NE(what.find("set " + std::to_string(o.set)), std::string::npos) << what;
    EXPECT_NE(what.find("corner " + std::to_string(o.ids[17])), std::string::npos) << what;
    EXPECT_EQ(cams, std::vector<std::string>{rig.problem.cameras[o.camera].name});
  }
}

TEST(RigCalibration, InvalidInputIsReported) {
  auto rig = make_synthetic_rig(four_camera_rig());
  std::vector<std::string> cams;
  std::string what;
  RigProblem p = rig.problem;
  p.master = 9;
  EXPECT_EQ(error_kind(p, {}, &cams, &what), RigErrorKind::kInvalidInput);
  p = rig.problem;
  p.observations[0].ids[3] = 500;
  EXPECT_EQ(error_kind(p, {}, &cams, &what), RigErrorKind::kInvalidInput);
  p = rig.problem;
  p.observations.push_back(p.observations[0]);
  EXPECT_EQ(error_kind(p, {}, &cams, &what), RigErrorKind::kInvalidInput);
  p = rig.problem;
  p.observations[0].pixels.pop_back();
  EXPECT_EQ(error_kind(p, {}, &cams, &what), RigErrorKind::kInvalidInput);
}

// One far-side camera alone barely determines n (the paper's Fig. 7c): the solve warns and still
// reports sigma, far larger than the four-camera rig's.
TEST(RigCalibration, IndexFromOneBackCameraWarnsAndReportsSigma) {
  testing::SyntheticRigOptions one;
  one.cameras = {{"back", Side::kBack, 20, 90, 350, 0}};
  one.noise_px = 0.2;
  auto rig = make_synthetic_rig(one);
  const RigSolution s = calibrate_rig(rig.problem, RigSolveOptions{});
  EXPECT_TRUE(s.index.estimated);
  EXPECT_GT(s.index.sigma, 0);
  const bool warned = std::any_of(s.warnings.begin(), s.warnings.end(), [](const std::string& w) {
    return w.find("n is poorly determined") != std::string::npos;
  });
  EXPECT_TRUE(warned);
  const RigSolution four = calibrate_rig(make_synthetic_rig(four_camera_rig(0.2)).problem, RigSolveOptions{});
  EXPECT_GT(s.index.sigma, 3 * four.index.sigma);
  EXPECT_FALSE(std::any_of(four.warnings.begin(), four.warnings.end(),
                           [](const std::string& w) { return w.find("n is poorly") != std::string::npos; }));
}

TEST(RigCalibration, IndexWithoutBackCamerasIsNotEstimated) {
  auto opts = four_camera_rig();
  opts.cameras.resize(2);
  auto rig = make_synthetic_rig(opts);
  const RigSolution s = calibrate_rig(rig.problem, RigSolveOptions{});
  EXPECT_FALSE(s.index.estimated);
  EXPECT_FALSE(s.warnings.empty());
  expect_truth(s, rig.truth, 1e-9);
}

// Refraction ignored (a plain pinhole tool): the far-side cameras come out biased; the refractive
// solve of the same data does not.
TEST(RigCalibration, IgnoringRefractionBiasesTheBackCameras) {
  auto rig = make_synthetic_rig(four_camera_rig());
  RigSolveOptions pinhole;
  pinhole.model_refraction = false;
  pinhole.outlier_sigmas = 0;
  const RigSolution s = calibrate_rig(rig.problem, pinhole);
  const double bias = (s.state.camera_from_master[3].t - rig.truth.camera_from_master[3].t).norm();
  EXPECT_GT(bias, 0.5);
  EXPECT_GT(s.final_rms_px, 0.05);
}

// The joint problem (every camera's intrinsics with the rig, from every view), started as
// rigcal-run starts it: initialize_intrinsics (Zhang on the direct views, on the refracted ones
// for a back camera without intrinsic sets), then initialize_rig.
struct JointCase {
  const char* name;
  std::vector<testing::CameraPlacement> cameras;
  int master = 0;
  int intrinsic_sets = 0;
};

std::vector<testing::CameraPlacement> front_only() {
  return {{"f1", Side::kFront, 20, 0, 350, 0},
          {"f2", Side::kFront, 25, 180, 380, 5},
          {"f3", Side::kFront, 15, 90, 360, -2}};
}
std::vector<testing::CameraPlacement> back_only() {
  return {{"b1", Side::kBack, 20, 90, 330, -3},
          {"b2", Side::kBack, 30, -90, 400, 2},
          {"b3", Side::kBack, 15, 0, 360, 1}};
}

testing::SyntheticRigOptions joint_rig(const JointCase& c, double noise_px, unsigned seed) {
  testing::SyntheticRigOptions o;
  o.cameras = c.cameras;
  o.master = c.master;
  o.intrinsic_sets = c.intrinsic_sets;
  o.noise_px = noise_px;
  o.seed = seed;
  o.intrinsics = testing::distorted_paper_intrinsics();
  return o;
}

RigSolution solve_joint(testing::SyntheticRig* rig) {
  IntrinsicsInitOptions init;
  const std::vector<CameraIntrinsicsStart> starts = initialize_intrinsics(rig->problem, init);
  for (std::size_t k = 0; k < starts.size(); ++k) rig->problem.cameras[k].intrinsics = starts[k].intrinsics;
  RigSolveOptions options;
  options.refine_intrinsics = true;
  return calibrate_rig(rig->problem, options);
}

class JointProblem : public ::testing::TestWithParam<JointCase> {};

TEST_P(JointProblem, ZeroNoiseRecoversTheTruth) {
  auto rig = testing::make_synthetic_rig(joint_rig(GetParam(), 0, 3));
  const RigSolution s = solve_joint(&rig);
  EXPECT_TRUE(s.converged);
  expect_truth(s, rig.truth, 1e-9);
  if (s.index.estimated) {
    EXPECT_NEAR(s.state.index, 1.5, 1.5e-9);
  }
  const auto& truth = rig.truth.intrinsics[0].p;
  for (std::size_t k = 0; k < rig.problem.cameras.size(); ++k) {
    const auto& p = s.state.intrinsics[k].p;
    for (int i : {kFx, kFy, kCx, kCy})
      EXPECT_NEAR(p[i], truth[i], 1e-9 * truth[i]) << "camera " << k << " " << i;
    for (int i : {kSkew, kK1, kK2, kP1, kP2, kK3})
      EXPECT_NEAR(p[i], truth[i], 1e-9) << "camera " << k << " " << i;
    EXPECT_GE(s.covariance.intrinsics_offset[k], 0);
  }
  for (std::size_t o = 0; o < rig.truth.intrinsic_camera_from_board.size(); ++o) {
    EXPECT_LT(relative_translation_error(s.state.intrinsic_camera_from_board[o],
                                         rig.truth.intrinsic_camera_from_board[o]),
              1e-9);
  }
  EXPECT_LT(s.final_rms_px, 1e-7);
  EXPECT_EQ(s.per_camera_intrinsic.size(), GetParam().intrinsic_sets > 0 ? rig.problem.cameras.size() : 0u);
}

INSTANTIATE_TEST_SUITE_P(
    Scenarios, JointProblem,
    ::testing::Values(JointCase{"front_only_with_intrinsic_sets", front_only(), 0, 6},
                      JointCase{"front_only_global_sets_only", front_only(), 0, 0},
                      JointCase{"back_only_with_intrinsic_sets", back_only(), 0, 6},
                      JointCase{"back_only_global_sets_only", back_only(), 0, 0},
                      JointCase{"mixed_with_intrinsic_sets", testing::four_camera_placements(), 0, 6},
                      JointCase{"mixed_global_sets_only", testing::four_camera_placements(), 0, 0}),
    [](const ::testing::TestParamInfo<JointCase>& info) { return std::string(info.param.name); });

// The joint covariance is the estimate's: over noisy trials the squared errors of the camera
// poses, n and the intrinsics, each normalised by its reported variance, average to about 1.
TEST(JointProblem, NoisyErrorsAreConsistentWithTheJointCovariance) {
  const int trials = 8;
  double sum_pose = 0, sum_intr = 0, sum_n = 0;
  int n_pose = 0, n_intr = 0;
  for (int trial = 0; trial < trials; ++trial) {
    auto rig = testing::make_synthetic_rig(
        joint_rig(JointCase{"mixed", testing::four_camera_placements(), 0, 6}, 0.3, 200 + trial));
    const RigSolution s = solve_joint(&rig);
    ASSERT_TRUE(s.covariance.valid);
    EXPECT_NEAR(s.covariance.noise_px, 0.3, 0.01);
    for (int k = 0; k < 4; ++k) {
      if (k > 0) {
        const auto est = pose_to_params(s.state.camera_from_master[k]);
        const auto tru = pose_to_params(rig.truth.camera_from_master[k]);
        const Eigen::Matrix<double, 6, 6> C = s.covariance.camera_pose(k);
        for (int i = 0; i < 6; ++i) {
          sum_pose += std::pow(est[i] - tru[i], 2) / C(i, i);
          ++n_pose;
        }
      }
      const int off = s.covariance.intrinsics_offset[k];
      for (int i : {kFx, kFy, kCx, kCy, kK1, kK2, kP1, kP2, kK3}) {
        const double var = s.covariance.matrix(off + i, off + i);
        sum_intr += std::pow(s.state.intrinsics[k].p[i] - rig.truth.intrinsics[k].p[i], 2) / var;
        ++n_intr;
      }
      EXPECT_EQ(s.covariance.matrix(off + kSkew, off + kSkew), 0.0);  // the lens model fixes the skew
      EXPECT_NEAR(s.camera_sigma[k].intrinsics[kFx], std::sqrt(s.covariance.matrix(off + kFx, off + kFx)),
                  1e-15);
    }
    sum_n += std::pow(s.state.index - 1.5, 2) / std::pow(s.index.sigma, 2);
  }
  // 8 trials x 18 pose and 36 intrinsic components: mean z^2 is 1 within sampling error.
  EXPECT_GT(sum_pose / n_pose, 0.5);
  EXPECT_LT(sum_pose / n_pose, 1.6);
  EXPECT_GT(sum_intr / n_intr, 0.6);
  EXPECT_LT(sum_intr / n_intr, 1.5);
  EXPECT_LT(sum_n / trials, 4.0);
}

// A fixed aspect ratio keeps fy = fx through the joint solve; a fixed k3 and tangential stay 0.
TEST(JointProblem, LensModelSwitchesHoldTheirParameters) {
  auto opts = joint_rig(JointCase{"mixed", testing::four_camera_placements(), 0, 4}, 0.2, 9);
  opts.intrinsics.p[kP1] = opts.intrinsics.p[kP2] = 0;
  auto rig = testing::make_synthetic_rig(opts);
  IntrinsicsInitOptions init;
  init.zhang.lens.fix_aspect = init.zhang.lens.fix_k3 = init.zhang.lens.fix_tangential = true;
  const auto starts = initialize_intrinsics(rig.problem, init);
  for (std::size_t k = 0; k < starts.size(); ++k) rig.problem.cameras[k].intrinsics = starts[k].intrinsics;
  RigSolveOptions options;
  options.refine_intrinsics = true;
  options.lens.fix_aspect = options.lens.fix_k3 = options.lens.fix_tangential = true;
  const RigSolution s = calibrate_rig(rig.problem, options);
  for (int k = 0; k < 4; ++k) {
    const auto& p = s.state.intrinsics[k].p;
    EXPECT_EQ(p[kFx], p[kFy]);
    EXPECT_EQ(p[kK3], 0.0);
    EXPECT_EQ(p[kP1], 0.0);
    EXPECT_EQ(p[kP2], 0.0);
    EXPECT_NEAR(p[kFx], 2604, 1.0);
    const int off = s.covariance.intrinsics_offset[k];
    EXPECT_NEAR(s.covariance.matrix(off + kFx, off + kFy), s.covariance.matrix(off + kFx, off + kFx), 1e-12);
    EXPECT_EQ(s.covariance.matrix(off + kK3, off + kK3), 0.0);
  }
}

// A camera with too few views for Zhang starts from the rig (the focal length of the cameras of its image
// size) and is then solved jointly.
TEST(JointProblem, CameraWithTooFewViewsStartsFromTheRig) {
  auto opts = joint_rig(JointCase{"front", front_only(), 0, 0}, 0.1, 5);
  auto rig = testing::make_synthetic_rig(opts);
  std::vector<RigObservation> kept;
  for (RigObservation& obs : rig.problem.observations) {
    if (obs.camera != 2 || obs.set < 3) kept.push_back(std::move(obs));
  }
  rig.problem.observations = std::move(kept);
  IntrinsicsInitOptions init;
  init.min_views = 4;  // f3's three views are too few for Zhang here
  const auto starts = initialize_intrinsics(rig.problem, init);
  ASSERT_EQ(starts[2].how, IntrinsicsStart::kFromRig);
  EXPECT_NE(starts[2].note.find("f3"), std::string::npos);
  EXPECT_EQ(starts[0].how, IntrinsicsStart::kZhangDirect);
  for (std::size_t k = 0; k < starts.size(); ++k) rig.problem.cameras[k].intrinsics = starts[k].intrinsics;
  RigSolveOptions options;
  options.refine_intrinsics = true;
  const RigSolution s = calibrate_rig(rig.problem, options);
  EXPECT_NEAR(s.state.intrinsics[2].p[kFx], 2604, 0.01 * 2604);
  EXPECT_LT(relative_translation_error(s.state.camera_from_master[2], rig.truth.camera_from_master[2]), 1e-2);
}

// Without any camera of its image size to borrow from, a camera without a usable Zhang is named.
TEST(JointProblem, NoStartForACameraIsNamed) {
  auto rig = testing::make_synthetic_rig(joint_rig(JointCase{"front", front_only(), 0, 0}, 0.1, 5));
  rig.problem.observations.erase(
      std::remove_if(rig.problem.observations.begin(), rig.problem.observations.end(),
                     [](const RigObservation& o) { return o.camera == 1 && o.set >= 2; }),
      rig.problem.observations.end());
  rig.problem.cameras[1].intrinsics.width = 1000;
  try {
    initialize_intrinsics(rig.problem, IntrinsicsInitOptions{});
    FAIL() << "no error";
  } catch (const CalibrationInputError& e) {
    EXPECT_NE(std::string(e.what()).find("camera f2"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace rigcal
