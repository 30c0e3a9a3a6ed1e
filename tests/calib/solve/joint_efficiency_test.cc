// Monte Carlo on the paper rig (2 front, 2 back cameras, 20 global + 15 intrinsic sets each,
// 0.1 px): the joint problem is efficient, i.e. its errors are what the covariance at the truth
// predicts (the Cramer-Rao-like bound of docs/method.md, section 5) and unbiased, and the
// far-side cameras come out no worse than with the paper's two-stage method on the same data.
// The geometry is fixed; only the noise changes between trials.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "rigcal/calib/solve/intrinsics_initialization.h"
#include "rigcal/calib/solve/rig_calibration.h"
#include "rigcal/calib/solve/zhang_calibration.h"
#include "support/synthetic_rig.h"

namespace rigcal {
namespace {

constexpr int kTrials = 80;
constexpr double kNoisePx = 0.1;

testing::SyntheticRigOptions paper_rig(unsigned noise_seed) {
  auto o = testing::four_camera_rig(kNoisePx, 7);
  o.intrinsic_sets = 15;
  o.noise_seed = noise_seed;
  return o;
}

RigSolution joint(testing::SyntheticRig rig) {
  const auto starts = initialize_intrinsics(rig.problem, IntrinsicsInitOptions{});
  for (std::size_t k = 0; k < starts.size(); ++k) rig.problem.cameras[k].intrinsics = starts[k].intrinsics;
  RigSolveOptions o;
  o.refine_intrinsics = true;
  o.compute_covariance = false;
  o.outlier_sigmas = 0;
  return calibrate_rig(rig.problem, o);
}

RigSolution two_stage(testing::SyntheticRig rig) {
  for (std::size_t k = 0; k < rig.problem.cameras.size(); ++k) {
    std::vector<PlanarView> views;
    for (const RigObservation& obs : rig.problem.intrinsic_observations) {
      if (obs.camera != static_cast<int>(k)) continue;
      PlanarView v;
      for (std::size_t j = 0; j < obs.ids.size(); ++j) {
        v.board.push_back(rig.problem.board.corner(obs.ids[j]));
        v.pixels.push_back(obs.pixels[j]);
      }
      views.push_back(v);
    }
    const CameraIntrinsics& c = rig.problem.cameras[k].intrinsics;
    rig.problem.cameras[k].intrinsics = calibrate_zhang(views, c.width, c.height).intrinsics;
  }
  RigSolveOptions o;
  o.compute_covariance = false;
  o.outlier_sigmas = 0;
  return calibrate_rig(rig.problem, o);
}

TEST(JointEfficiency, PaperRigErrorsMatchTheCovarianceAtTheTruthAndBeatTwoStage) {
  // The covariance an efficient estimator reaches at this noise: evaluated at the truth.
  const auto at_truth = testing::make_synthetic_rig(paper_rig(1));
  RigSolveOptions predict;
  predict.refine_intrinsics = true;
  predict.max_iterations = 0;
  predict.noise_px = kNoisePx;
  predict.outlier_sigmas = 0;
  const RigSolution prediction = calibrate_rig(at_truth.problem, predict, at_truth.truth);
  ASSERT_TRUE(prediction.covariance.valid);
  const RigCovariance& cov = prediction.covariance;

  // Errors of every camera pose component, n and every free intrinsic, per trial.
  std::vector<int> rows;
  for (std::size_t i = 0; i < cov.names.size(); ++i) {
    if (cov.matrix(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(i)) > 0)
      rows.push_back(static_cast<int>(i));
  }
  const int dim = static_cast<int>(rows.size());
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(dim), sum2 = Eigen::VectorXd::Zero(dim);
  double far_joint2 = 0, far_two2 = 0;
  auto params_of = [&](const RigState& s) {
    Eigen::VectorXd v = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(cov.names.size()));
    for (std::size_t k = 0; k < s.camera_from_master.size(); ++k) {
      if (cov.camera_offset[k] >= 0) {
        const auto p = pose_to_params(s.camera_from_master[k]);
        for (int i = 0; i < 6; ++i) v(cov.camera_offset[k] + i) = p[static_cast<std::size_t>(i)];
      }
      if (cov.intrinsics_offset[k] >= 0) {
        for (int i = 0; i < kNumIntrinsics; ++i)
          v(cov.intrinsics_offset[k] + i) = s.intrinsics[k].p[static_cast<std::size_t>(i)];
      }
    }
    if (cov.index_offset >= 0) v(cov.index_offset) = s.index;
    return v;
  };
  const Eigen::VectorXd truth = params_of(at_truth.truth);
  for (int trial = 0; trial < kTrials; ++trial) {
    const auto rig = testing::make_synthetic_rig(paper_rig(100 + static_cast<unsigned>(trial)));
    const RigSolution j = joint(rig);
    ASSERT_TRUE(j.converged) << trial;
    const Eigen::VectorXd e = params_of(j.state) - truth;
    for (int r = 0; r < dim; ++r) {
      sum(r) += e(rows[static_cast<std::size_t>(r)]);
      sum2(r) += e(rows[static_cast<std::size_t>(r)]) * e(rows[static_cast<std::size_t>(r)]);
    }
    const RigSolution t = two_stage(rig);
    for (int k : {2, 3}) {  // the far-side cameras
      far_joint2 += (j.state.camera_from_master[k].t - rig.truth.camera_from_master[k].t).squaredNorm();
      far_two2 += (t.state.camera_from_master[k].t - rig.truth.camera_from_master[k].t).squaredNorm();
    }
  }

  // Normalised by the predicted sigma: the mean squared error (1 for an efficient estimator) and
  // the mean (0 for an unbiased one), over every parameter.
  double mse = 0, bias2 = 0, worst_ratio = 0;
  std::string worst;
  for (int r = 0; r < dim; ++r) {
    const int i = rows[static_cast<std::size_t>(r)];
    const double sigma = std::sqrt(cov.matrix(i, i));
    const double rms = std::sqrt(sum2(r) / kTrials), mean = sum(r) / kTrials;
    mse += (rms / sigma) * (rms / sigma) / dim;
    bias2 += (mean / sigma) * (mean / sigma) / dim;
    if (rms / sigma > worst_ratio) {
      worst_ratio = rms / sigma;
      worst = cov.names[static_cast<std::size_t>(i)];
    }
  }
  // Per non-master camera: the translation's RMS error against the predicted sqrt(trace).
  for (int k = 1; k < 4; ++k) {
    const int o = cov.camera_offset[static_cast<std::size_t>(k)] + 3;
    double err2 = 0, pred2 = 0;
    for (int r = 0; r < dim; ++r) {
      const int i = rows[static_cast<std::size_t>(r)];
      if (i >= o && i < o + 3) {
        err2 += sum2(r) / kTrials;
        pred2 += cov.matrix(i, i);
      }
    }
    std::printf("camera %d: translation RMS error %.5f mm, predicted %.5f mm (ratio %.3f)\n", k,
                std::sqrt(err2), std::sqrt(pred2), std::sqrt(err2 / pred2));
    EXPECT_LT(std::sqrt(err2 / pred2), 1.2) << k;
    EXPECT_GT(std::sqrt(err2 / pred2), 1 / 1.2) << k;
  }
  const double far_joint = std::sqrt(far_joint2 / (2 * kTrials)),
               far_two = std::sqrt(far_two2 / (2 * kTrials));
  std::printf(
      "%d trials at %.2f px, %d parameters: RMS / predicted sigma %.3f (worst %s %.3f), |bias| / sigma "
      "%.3f\n",
      kTrials, kNoisePx, dim, std::sqrt(mse), worst.c_str(), worst_ratio, std::sqrt(bias2));
  std::printf("far-side cameras' translation RMS error: joint %.5f mm, two-stage %.5f mm\n", far_joint,
              far_two);
  EXPECT_LT(std::sqrt(mse), 1.2);
  EXPECT_GT(std::sqrt(mse), 1 / 1.2);
  EXPECT_LT(worst_ratio, 1.4);  // the largest of 55 parameters over 80 trials: sampling spread
  EXPECT_LT(std::sqrt(bias2), 0.2);
  EXPECT_LE(far_joint, far_two);
}

}  // namespace
}  // namespace rigcal
