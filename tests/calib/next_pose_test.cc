// The simulated operator at the library level: on the paper rig (config/paper-rig.yaml) with
// targets on every camera's pose and on n, starting from a few random sets, an operator who shows
// the suggested pose each time (LiveEstimator::suggest_global) reaches the targets in fewer sets
// than one who shows random poses from the simulator's pose sampler: over 10 seeds the median
// number of sets added is at most 0.7 x the random one's. Corners are exact projections of the
// truth plus 0.2 px Gaussian noise (live_set_simulation.h), so the test runs in seconds.

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>

#include "live_set_simulation.h"
#include "rigcal/calib/live_estimate.h"

namespace rigcal {
namespace {

constexpr double kNoisePx = 0.2;
constexpr int kSeeds = 10;
constexpr int kCap = 40;           // sets added before giving up (counted as kCap + 1)
constexpr int kCandidates = 16;

RigConfig targeted_paper_rig() {
  RigConfig rig = load_rig_config(std::string(RIGCAL_SOURCE_DIR) + "/config/paper-rig.yaml");
  rig.quality.target_sigma_mm = 0.15;
  rig.quality.target_sigma_deg = 0.02;
  rig.quality.target_sigma_index = 1.5e-3;
  return rig;
}

// Sets added until the targets are met.
int sets_to_targets(const RigConfig& rig, std::uint64_t seed, bool guided) {
  const SimRig truth = generate_sim_rig(rig, seed);
  SimRng rng(mix_seed(seed, 1));
  LiveEstimator live(rig);
  int id = 1;
  for (const Pose& p : sample_global_board_poses(truth, 4, rng)) {
    live.add(test::simulated_global_set(truth, id++, p, kNoisePx, rng));
  }
  for (std::size_t k = 0; k < truth.cameras.size(); ++k) {
    for (const Pose& p : sample_intrinsic_board_poses(truth, static_cast<int>(k), 2, rng)) {
      live.add(test::simulated_intrinsic_set(truth, id++, static_cast<int>(k), truth.cameras[k].from_master * p,
                                             kNoisePx, rng));
    }
  }
  for (int added = 0; added <= kCap; ++added) {
    const LiveUncertainty u = live.update();
    EXPECT_EQ(u.state, LiveState::kSolved) << u.message;
    if (added == 0 && guided) std::printf("  seed %d after the first sets: %s\n", static_cast<int>(seed), u.limiting.c_str());
    if (u.enough) return added;
    if (guided && added > 0 && added % 4 == 0) std::printf("    %d added: %s\n", added, u.limiting.c_str());
    Pose next;
    if (guided) {
      const PoseSuggestion s = live.suggest_global(kCandidates, mix_seed(seed, 100 + added));
      EXPECT_TRUE(s.valid) << s.predicted.message;
      if (!s.valid) return kCap + 1;
      next = s.board_to_master;
    } else {
      next = sample_global_board_poses(truth, 1, rng).front();
    }
    live.add(test::simulated_global_set(truth, id++, next, kNoisePx, rng));
  }
  return kCap + 1;
}

double median(std::vector<int> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

TEST(NextPose, SuggestedPosesReachTheTargetsInFewerSets) {
  const RigConfig rig = targeted_paper_rig();
  std::vector<int> guided, random;
  for (int seed = 1; seed <= kSeeds; ++seed) {
    guided.push_back(sets_to_targets(rig, static_cast<std::uint64_t>(seed), true));
    random.push_back(sets_to_targets(rig, static_cast<std::uint64_t>(seed), false));
    std::printf("seed %d: suggested %d sets, random %d sets\n", seed, guided.back(), random.back());
  }
  const double a = median(guided), b = median(random);
  std::printf("median sets to the targets: suggested %.1f, random %.1f (ratio %.2f)\n", a, b, a / b);
  EXPECT_LE(a, 0.7 * b);
}

}  // namespace
}  // namespace rigcal
