// The estimator is as good as the data allow: at 0.2 px in four_cameras the empirical rms of every
// figure is within 1.2x of the Cramer-Rao bound predicted at the truth, and the bias (norm of the
// mean error) is below 0.2 of the rms. 200 trials: the bias of an unbiased estimator then
// measures ~0.07 of the rms, so the 0.2 bound tests for a real bias, not for Monte Carlo noise.
#include <gtest/gtest.h>

#include "rigcal/calib/experiment/experiment.h"

namespace rigcal {
namespace {

TEST(ExperimentEfficiency, FourCamerasReachesTheCramerRaoBoundAt02px) {
  ExperimentOptions opt;
  opt.scenarios = {"four_cameras"};
  opt.trials = 200;
  opt.noise_px = {0.2};
  opt.seed = 2;
  const ExperimentResult r = run_experiment(opt);
  ASSERT_EQ(r.scenarios.size(), 1u);
  const ExperimentRow& row = r.scenarios[0].rows[0];
  EXPECT_EQ(row.failed_trials, 0);
  const struct {
    const char* what;
    double rms, crb, bias;
  } figures[] = {{"rotation", row.rms.rot_err_deg, row.crb.rot_err_deg, row.bias.rot_err_deg},
                 {"translation", row.rms.trans_err_mm, row.crb.trans_err_mm, row.bias.trans_err_mm},
                 {"index", row.rms.n_err, row.crb.n_err, row.bias.n_err}};
  for (const auto& f : figures) {
    ASSERT_GT(f.crb, 0) << f.what;
    EXPECT_LT(f.rms, 1.2 * f.crb) << f.what;
    EXPECT_GT(f.rms, f.crb / 1.2) << f.what;
    EXPECT_LT(f.bias, 0.2 * f.rms) << f.what;
  }
}

}  // namespace
}  // namespace rigcal
