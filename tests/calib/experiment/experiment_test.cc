#include "rigcal/calib/experiment/experiment.h"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

namespace rigcal {
namespace {

const ExperimentScenario& scenario(const ExperimentResult& r, const std::string& name) {
  for (const auto& s : r.scenarios) {
    if (s.name == name) return s;
  }
  throw std::logic_error("no scenario " + name);
}

// Exact corners: every refractive scenario must give back the simulated truth.
TEST(Experiment, ZeroNoiseRecoversTruthInEveryRefractiveScenario) {
  ExperimentOptions opt;
  opt.scenarios = {"one_back_fixed_n", "one_back_estimated_n", "two_back", "four_cameras"};
  opt.trials = 2;
  opt.noise_px = {0.0};
  opt.seed = 3;
  const ExperimentResult r = run_experiment(opt);
  ASSERT_EQ(r.scenarios.size(), 4u);
  for (const auto& s : r.scenarios) {
    ASSERT_EQ(s.rows.size(), 1u);
    const ExperimentRow& row = s.rows[0];
    EXPECT_EQ(row.failed_trials, 0) << s.name;
    EXPECT_LT(row.rel_rot_err, 1e-9) << s.name;
    EXPECT_LT(row.rel_trans_err, 1e-9) << s.name;
    EXPECT_LT(row.rms.n_err / 1.5, 1e-9) << s.name;  // relative to the truth n = 1.5
    EXPECT_EQ(row.crb.rot_err_deg, 0.0) << s.name;
  }
}

// Ignoring the glass biases the far-side cameras by millimetres; modelling it removes the bias.
TEST(Experiment, PinholeBaselineIsBiasedWhereTheRefractiveSolveIsNot) {
  ExperimentOptions opt;
  opt.scenarios = {"four_cameras", "pinhole_baseline"};
  opt.trials = 3;
  opt.noise_px = {0.2};
  opt.seed = 5;
  const ExperimentResult r = run_experiment(opt);
  const ExperimentScenario& refr = scenario(r, "four_cameras");
  const ExperimentScenario& pin = scenario(r, "pinhole_baseline");
  ASSERT_EQ(pin.units, (std::vector<std::string>{"cam2", "cam3", "cam4"}));
  const ExperimentRow& p = pin.rows[0];
  const ExperimentRow& f = refr.rows[0];
  ASSERT_EQ(p.unit_bias.size(), 3u);
  ASSERT_EQ(f.unit_bias.size(), 3u);
  EXPECT_EQ(p.failed_trials, 0);
  EXPECT_EQ(f.failed_trials, 0);
  for (size_t u : {1u, 2u}) {  // cam3, cam4: the back (far-side) cameras
    EXPECT_GT(p.unit_bias[u].trans_err_mm, 0.5) << pin.units[u];
    EXPECT_GT(p.unit_bias[u].trans_err_mm, 20 * p.crb.trans_err_mm) << pin.units[u];
    EXPECT_LT(f.unit_bias[u].trans_err_mm, 0.05) << refr.units[u];
    EXPECT_LT(f.unit_bias[u].trans_err_mm, p.unit_bias[u].trans_err_mm / 20) << refr.units[u];
  }
  EXPECT_GT(p.rms.trans_err_mm, 20 * f.rms.trans_err_mm);
}

TEST(Experiment, SameSeedSameFiguresWithAnyThreadCount) {
  ExperimentOptions opt;
  opt.scenarios = {"one_back_fixed_n"};
  opt.trials = 3;
  opt.noise_px = {0.1};
  opt.seed = 11;
  opt.threads = 1;
  nlohmann::json a = experiment_to_json(run_experiment(opt));
  opt.threads = 2;
  nlohmann::json b = experiment_to_json(run_experiment(opt));
  for (auto* j : {&a, &b}) {
    j->erase("wall_s");
    for (auto& s : (*j)["scenarios"]) s.erase("wall_s");
  }
  EXPECT_EQ(a, b);
  opt.seed = 12;
  nlohmann::json c = experiment_to_json(run_experiment(opt));
  EXPECT_NE(a["scenarios"][0]["rows"][0]["rms"], c["scenarios"][0]["rows"][0]["rms"]);
}

// The JSON shape docs/experiments.md documents.
TEST(Experiment, JsonHasTheDocumentedShape) {
  ExperimentOptions opt;
  opt.scenarios = {"one_back_fixed_n", "pinhole_baseline"};
  opt.trials = 1;
  opt.noise_px = {0.0, 0.05};
  const nlohmann::json j = experiment_to_json(run_experiment(opt));
  ASSERT_EQ(j["scenarios"].size(), 2u);
  for (const auto& s : j["scenarios"]) {
    ASSERT_TRUE(s["name"].is_string());
    ASSERT_EQ(s["rows"].size(), 2u);
    for (const auto& row : s["rows"]) {
      for (const char* key : {"noise_px", "rel_rot_err", "rel_trans_err"})
        EXPECT_TRUE(row[key].is_number()) << key;
      for (const char* block : {"rms", "crb"}) {
        EXPECT_TRUE(row[block]["rot_err_deg"].is_number());
        EXPECT_TRUE(row[block]["trans_err_mm"].is_number());
        EXPECT_TRUE(row[block].contains("n_err"));
      }
    }
  }
  EXPECT_TRUE(j["scenarios"][0]["rows"][0]["rms"]["n_err"].is_number());  // fixed n: exactly 0 error
  EXPECT_TRUE(j["scenarios"][1]["rows"][0]["rms"]["n_err"].is_null());    // no n in the pinhole model
}

TEST(Experiment, RejectsBadOptions) {
  ExperimentOptions opt;
  opt.scenarios = {"three_cameras"};
  EXPECT_THROW(run_experiment(opt), std::invalid_argument);
  opt.scenarios = {};
  opt.trials = 0;
  EXPECT_THROW(run_experiment(opt), std::invalid_argument);
  opt.trials = 1;
  opt.noise_px = {-0.1};
  EXPECT_THROW(run_experiment(opt), std::invalid_argument);
}

}  // namespace
}  // namespace rigcal
