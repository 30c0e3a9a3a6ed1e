// The live estimate's time on the paper rig (config/paper-rig.yaml: 4 cameras, 2 behind 4 mm
// glass, board 14 x 13, n estimated; the joint problem, every camera's intrinsics free), one core:
// after every committed set, the update (warm-started solve + covariance), as the sets accumulate
// up to 20 global + 15 intrinsic sets per camera (a global set, then one intrinsic set of each
// camera, while they last); and the next-pose suggestion's time (global and intrinsic) at a few
// points. The figures the operator would see (worst 1 sigma) are printed beside.
// Corners: exact projections of the simulator's truth plus 0.2 px Gaussian noise.
//
// With --operator N, instead: the simulated operator of next_pose_test over N seeds, with the
// targets given (the test's by default), adding (a) the suggested pose, (b) a random pose from the
// pose sampler at its defaults, (c) a random pose from the sampler at the suggestions' wider
// ranges, until the targets are met; prints the sets each needed and the medians, so that the
// gain of the choice (a vs c) and of the range (c vs b) can be told apart.
//
//   live_estimate_bench [--global 20] [--intrinsic 15] [--candidates 32] [--seed 1]
//   live_estimate_bench --operator 10 [--candidates 16] [--target-mm 0.15] [--target-deg 0.02]
//   [--target-index 1.5e-3]

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>

#include "rigcal/calib/guidance/live_estimate.h"
#include "support/live_set_simulation.h"

namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

void print_row(const rigcal::LiveUncertainty& u, const char* what) {
  double pos = 0, deg = 0, focal = 0, principal = 0;
  for (const rigcal::LiveCameraSigma& c : u.cameras) {
    pos = std::max(pos, c.position_mm);
    deg = std::max(deg, c.orientation_deg);
    focal = std::max(focal, c.focal_px);
    principal = std::max(principal, c.principal_px);
  }
  std::printf("%-9s %3d %4d  %-7s %8.1f %6.3f  %8.4f %9.5f %9.2e %7.3f %7.3f  %s\n", what, u.global_sets,
              u.intrinsic_sets, rigcal::to_string(u.state), u.solve_ms, u.rms_px, pos, deg, u.index_sigma,
              focal, principal, u.state == rigcal::LiveState::kSolved ? "" : u.message.c_str());
}

double median(std::vector<int> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

int run_operator(rigcal::RigConfig rig, int seeds, int candidates, double mm, double deg, double index) {
  using rigcal::test::OperatorStrategy;
  rig.quality.target_sigma_mm = mm;
  rig.quality.target_sigma_deg = deg;
  rig.quality.target_sigma_index = index;
  constexpr int kCap = 40;
  std::printf(
      "simulated operator, paper rig, targets %g mm, %g deg, n %g; %d candidates per suggestion; cap %d\n",
      mm, deg, index, candidates, kCap);
  std::vector<int> a, b, c;
  for (int seed = 1; seed <= seeds; ++seed) {
    const auto s = static_cast<std::uint64_t>(seed);
    std::string why;
    a.push_back(
        rigcal::test::simulated_operator(rig, s, OperatorStrategy::kSuggested, candidates, kCap, 0.2, &why));
    b.push_back(
        rigcal::test::simulated_operator(rig, s, OperatorStrategy::kRandom, candidates, kCap, 0.2, &why));
    c.push_back(
        rigcal::test::simulated_operator(rig, s, OperatorStrategy::kRandomWide, candidates, kCap, 0.2, &why));
    std::printf("seed %2d: (a) suggested %2d, (b) random %2d, (c) random wide %2d %s\n", seed, a.back(),
                b.back(), c.back(), why.c_str());
  }
  std::printf("medians: (a) suggested %.1f, (b) random %.1f, (c) random wide %.1f; a/b %.2f, a/c %.2f\n",
              median(a), median(b), median(c), median(a) / median(b), median(a) / median(c));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app(
      "Time of the live estimate's update and of the next-pose suggestion on the paper rig (one core)");
  int global = 20, intrinsic = 15, candidates = 32;
  std::uint64_t seed = 1;
  app.add_option("--global", global, "global sets")->check(CLI::Range(3, 1000));
  app.add_option("--intrinsic", intrinsic, "intrinsic sets per camera")->check(CLI::Range(0, 1000));
  app.add_option("--candidates", candidates, "candidate poses per suggestion")->check(CLI::Range(1, 10000));
  app.add_option("--seed", seed, "simulation seed");
  int operator_seeds = 0;
  double target_mm = 0.15, target_deg = 0.02, target_index = 1.5e-3;
  app.add_option("--operator", operator_seeds, "run the simulated operator over this many seeds instead")
      ->check(CLI::Range(1, 1000));
  app.add_option("--target-mm", target_mm, "--operator: quality.target_sigma_mm");
  app.add_option("--target-deg", target_deg, "--operator: quality.target_sigma_deg");
  app.add_option("--target-index", target_index, "--operator: quality.target_sigma_index");
  CLI11_PARSE(app, argc, argv);

  const rigcal::RigConfig rig =
      rigcal::load_rig_config(std::string(RIGCAL_SOURCE_DIR) + "/config/paper-rig.yaml");
  if (operator_seeds > 0)
    return run_operator(rig, operator_seeds, candidates, target_mm, target_deg, target_index);
  const rigcal::SimRig truth = rigcal::generate_sim_rig(rig, seed);
  rigcal::SimRng rng(rigcal::mix_seed(seed, 1));
  const std::vector<rigcal::Pose> global_poses = rigcal::sample_global_board_poses(truth, global, rng);
  std::vector<std::vector<rigcal::Pose>> intrinsic_poses;
  for (std::size_t k = 0; k < truth.cameras.size(); ++k) {
    intrinsic_poses.push_back(
        rigcal::sample_intrinsic_board_poses(truth, static_cast<int>(k), intrinsic, rng));
  }
  std::printf(
      "paper rig, %zu cameras, board %dx%d, %d global + %d intrinsic sets per camera, 0.2 px, one core\n",
      truth.cameras.size(), truth.cols, truth.rows, global, intrinsic);
  std::printf("%-9s %3s %4s  %-7s %8s %6s  %8s %9s %9s %7s %7s\n", "added", "glb", "intr", "state",
              "update_ms", "rms_px", "pos_mm", "orient_deg", "sigma_n", "f_px", "c_px");
  rigcal::LiveEstimator live(rig);
  int id = 1;
  double worst_ms = 0, total_ms = 0;
  int updates = 0;
  for (int round = 0; round < std::max(global, intrinsic); ++round) {
    auto update = [&](const char* what) {
      const rigcal::LiveUncertainty u = live.update();
      print_row(u, what);

      if (u.state == rigcal::LiveState::kSolved) {
        worst_ms = std::max(worst_ms, u.solve_ms);
        total_ms += u.solve_ms;
        ++updates;
      }
    };
    if (round < global) {
      live.add(rigcal::test::simulated_global_set(truth, id++, global_poses[static_cast<std::size_t>(round)],
                                                  0.2, rng));
      update("global");
    }
    for (std::size_t k = 0; k < truth.cameras.size() && round < intrinsic; ++k) {
      live.add(rigcal::test::simulated_intrinsic_set(
          truth, id++, static_cast<int>(k),
          truth.cameras[k].camera_from_master * intrinsic_poses[k][static_cast<std::size_t>(round)], 0.2,
          rng));
      update(("intr " + truth.cameras[k].name).c_str());
    }
    if ((round + 1) % 5 == 0 && live.solution()) {
      auto t0 = Clock::now();
      const rigcal::PoseSuggestion g =
          live.suggest_global(candidates, seed + static_cast<std::uint64_t>(round));
      const double g_ms = ms_since(t0);
      t0 = Clock::now();
      const rigcal::PoseSuggestion i =
          live.suggest_intrinsic(2, candidates, seed + static_cast<std::uint64_t>(round));
      const double i_ms = ms_since(t0);
      std::printf(
          "suggestion after %d global sets: global %.1f ms (%d candidates, %s), intrinsic of cam3 %.1f ms "
          "(%s)\n",
          round + 1, g_ms, candidates, g.valid ? "valid" : g.predicted.message.c_str(), i_ms,
          i.valid ? "valid" : i.predicted.message.c_str());
    }
  }
  std::printf("updates: %d, mean %.1f ms, worst %.1f ms (target <= 1000 ms)\n", updates,
              total_ms / std::max(updates, 1), worst_ms);
  return 0;
}
