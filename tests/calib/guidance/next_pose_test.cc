// The simulated operator at the library level: on the paper rig (config/paper-rig.yaml) with
// targets on every camera's pose and on n, starting from a few random sets, an operator who shows
// the suggested pose each time (LiveEstimator::suggest_global, 16 candidates) reaches the targets
// in fewer sets than one who shows random poses from the simulator's pose sampler: over 10 seeds
// the median number of sets added is at most 0.7 x the random one's. Corners are exact
// projections of the truth plus 0.2 px Gaussian noise (live_set_simulation.h); no image is
// rendered. How much of the gain is the wider range the suggestions sample from, and how much the
// choice among them: live_estimate_bench --operator (docs/guidance.md).

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>

#include "rigcal/calib/guidance/live_estimate.h"
#include "support/live_set_simulation.h"

namespace rigcal {
namespace {

constexpr double kNoisePx = 0.2;
constexpr int kSeeds = 10;
constexpr int kCap = 40;  // sets added before giving up (counted as kCap + 1)
constexpr int kCandidates = 16;

RigConfig targeted_paper_rig() {
  RigConfig rig = load_rig_config(std::string(RIGCAL_SOURCE_DIR) + "/config/paper-rig.yaml");
  rig.quality.target_sigma_mm = 0.15;
  rig.quality.target_sigma_deg = 0.02;
  rig.quality.target_sigma_index = 1.5e-3;
  return rig;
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
    std::string failure;
    guided.push_back(test::simulated_operator(rig, static_cast<std::uint64_t>(seed),
                                              test::OperatorStrategy::kSuggested, kCandidates, kCap, kNoisePx,
                                              &failure));
    EXPECT_TRUE(failure.empty()) << failure;
    random.push_back(test::simulated_operator(rig, static_cast<std::uint64_t>(seed),
                                              test::OperatorStrategy::kRandom, kCandidates, kCap, kNoisePx,
                                              &failure));
    EXPECT_TRUE(failure.empty()) << failure;
    std::printf("seed %d: suggested %d sets, random %d sets\n", seed, guided.back(), random.back());
  }
  const double a = median(guided), b = median(random);
  std::printf("median sets to the targets: suggested %.1f, random %.1f (ratio %.2f)\n", a, b, a / b);
  EXPECT_LE(a, 0.7 * b);
}

}  // namespace
}  // namespace rigcal
