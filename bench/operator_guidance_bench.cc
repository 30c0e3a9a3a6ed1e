// The simulated operator through the daemon (tests/support/simulated_operator.h): over
// several seeds (truth rig and random poses), the global sets needed to meet the rig file's
// targets when the operator (a) shows the suggested pose each time, (b) shows random poses of
// the simulator's pose sampler; and the time from a committed capture to its guidance.
//
//   operator_guidance_bench --rig config/paper-rig.yaml --seeds 10 --scale 0.25
//
// Run it under `taskset -c 0` for the one-core figure of the guidance's latency.

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include "support/simulated_operator.h"

namespace {

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(p * static_cast<double>(v.size() - 1) + 0.5))];
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"operator_guidance_bench: sets to reach the targets, suggested poses against random ones"};
  std::string rig_path = "config/paper-rig.yaml";
  int seeds = 10, first_seed = 1, max_sets = 60, candidates = 64;
  double scale = 0.25;
  double target_mm = 0.05, target_deg = 0.01, target_index = 0;
  app.add_option("--rig", rig_path,
                 "rig.yaml (its cameras become fake cameras showing the simulator's frames)");
  app.add_option("--seeds", seeds, "number of seeds (truth rig and random poses)")
      ->check(CLI::PositiveNumber);
  app.add_option("--first-seed", first_seed, "first seed");
  app.add_option("--max-sets", max_sets, "give up after this many sets")->check(CLI::PositiveNumber);
  app.add_option("--scale", scale, "image size relative to the rig file's (the focal length scales with it)")
      ->check(CLI::Range(0.05, 1.0));
  app.add_option("--candidates", candidates, "candidate poses per suggestion")->check(CLI::PositiveNumber);
  app.add_option("--target-mm", target_mm, "quality.target_sigma_mm (0: the rig file's)");
  app.add_option("--target-deg", target_deg, "quality.target_sigma_deg (0: the rig file's)");
  app.add_option("--target-index", target_index, "quality.target_sigma_index (0: the rig file's)");
  std::string dump_path;
  app.add_option("--dump-guidance", dump_path,
                 "write the last guidance (G) of the first seed's run (a) to this file");
  CLI11_PARSE(app, argc, argv);
  spdlog::set_level(spdlog::level::warn);

  rigcal::RigConfig rig = rigcal::load_rig_config(rig_path);
  for (rigcal::CameraConfig& c : rig.cameras) {
    c.width = std::max(64, static_cast<int>(c.width * scale + 0.5));
    c.height = std::max(64, static_cast<int>(c.height * scale + 0.5));
  }
  if (target_mm > 0) rig.quality.target_sigma_mm = target_mm;
  if (target_deg > 0) rig.quality.target_sigma_deg = target_deg;
  if (target_index > 0) rig.quality.target_sigma_index = target_index;
  if (!rig.quality.has_targets()) {
    std::fprintf(stderr, "operator_guidance_bench: no quality.target_sigma_* in %s and none given\n",
                 rig_path.c_str());
    return 2;
  }
  std::printf(
      "rig %s, %zu cameras at %dx%d (scale %.2f); targets: position %g mm, orientation %g deg, index %g, "
      "focal %g px, principal %g px; %d candidates\n",
      rig.name.c_str(), rig.cameras.size(), rig.cameras[0].width, rig.cameras[0].height, scale,
      rig.quality.target_sigma_mm, rig.quality.target_sigma_deg, rig.quality.target_sigma_index,
      rig.quality.target_sigma_focal_px, rig.quality.target_sigma_principal_px, candidates);
  std::printf("%6s %14s %14s %10s %10s\n", "seed", "(a) suggested", "(b) random", "refused", "followed");
  std::vector<double> a_sets, b_sets, publish, solve;
  for (int s = first_seed; s < first_seed + seeds; ++s) {
    rigcal::test::OperatorOptions o;
    o.seed = static_cast<std::uint64_t>(s);
    o.max_sets = max_sets;
    o.global_candidates = candidates;
    o.follow_suggestion = true;
    const rigcal::test::OperatorResult a = rigcal::test::run_simulated_operator(rig, o);
    if (!dump_path.empty() && s == first_seed) std::ofstream(dump_path) << a.last_guidance.dump(1) << "\n";
    o.follow_suggestion = false;
    const rigcal::test::OperatorResult b = rigcal::test::run_simulated_operator(rig, o);
    auto text = [](const rigcal::test::OperatorResult& r) {
      return r.enough ? std::to_string(r.sets) : ">" + std::to_string(r.sets) + (r.error.empty() ? "" : " !");
    };
    std::printf("%6d %14s %14s %10d %10d\n", s, text(a).c_str(), text(b).c_str(), a.refused, a.followed);
    std::fflush(stdout);
    if (!a.error.empty()) std::printf("       (a): %s\n", a.error.c_str());
    if (!b.error.empty()) std::printf("       (b): %s\n", b.error.c_str());
    // A run that never got there counts as max_sets + 1: the median then says "more than".
    a_sets.push_back(a.enough ? a.sets : max_sets + 1);
    b_sets.push_back(b.enough ? b.sets : max_sets + 1);
    for (const auto* r : {&a, &b}) {
      publish.insert(publish.end(), r->publish_ms.begin(), r->publish_ms.end());
      solve.insert(solve.end(), r->solve_ms.begin(), r->solve_ms.end());
    }
  }
  const double ma = median(a_sets), mb = median(b_sets);
  std::printf("median sets to the targets: (a) suggested %.1f, (b) random %.1f, ratio %.2f\n", ma, mb,
              ma / mb);
  std::printf(
      "capture committed -> guidance published: median %.0f ms, 90th percentile %.0f ms, max %.0f ms "
      "(the update itself: median %.0f ms, max %.0f ms) over %zu sets\n",
      median(publish), percentile(publish, 0.9), percentile(publish, 1.0), median(solve),
      percentile(solve, 1.0), publish.size());
  return 0;
}
