// Acquisition figures: trigger -> set committed (median, worst), sustained sets per
// second with zero drops, resident memory at set 1 and at the last set. A bench tool, not a
// timed test; run by hand:
//   acquisition_bench --backend fake --cameras 4 --sets 200
//   acquisition_bench --backend aravis --cameras 3 --sets 200   (root: loopback emulators)

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "rigcal/acquire/rig_capture.h"
#include "rigcal/acquire/session_store.h"
#include "support/gv_emulator.h"
#include "support/test_rig.h"

namespace fs = std::filesystem;
using namespace rigcal;

namespace {

long rss_kib() {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("VmRSS:", 0) == 0) return std::stol(line.substr(6));
  return -1;
}

double percentile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(p * (v.size() - 1) + 0.5))];
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"rigcal acquisition benchmark"};
  std::string backend = "fake";
  int cameras = 4, sets = 200, width = 2592, height = 2048;
  std::string out_dir = fs::temp_directory_path().string();
  bool keep = false;
  app.add_option("--backend", backend, "fake or aravis (Aravis GigE emulators on loopback, needs root)")
      ->check(CLI::IsMember({"fake", "aravis"}));
  app.add_option("--cameras", cameras, "number of cameras")->check(CLI::Range(1, 16));
  app.add_option("--sets", sets, "sets to capture and commit")->check(CLI::Range(2, 100000));
  app.add_option("--width", width);
  app.add_option("--height", height);
  app.add_option("--out", out_dir, "where the session is written (its disk is part of the figure)");
  app.add_flag("--keep", keep, "keep the session directory");
  CLI11_PARSE(app, argc, argv);

  const fs::path work = fs::path(out_dir) / ("rigcal-acq-bench-" + std::to_string(getpid()));
  std::vector<std::string> names;
  for (int c = 0; c < cameras; ++c) names.push_back("cam" + std::to_string(c));
  RigConfig rig = test::fake_rig(work / "rec", names, width, height);
  rig.trigger.timeout_ms = 10000;
  rig.trigger.max_spread_ms = backend == "fake" ? 5 : 1000;
  std::vector<std::unique_ptr<test::LoopbackAddress>> addresses;
  std::vector<std::unique_ptr<test::GvEmulator>> emulators;
  if (backend == "fake") {
    for (int c = 0; c < cameras; ++c) {
      fs::create_directories(work / "rec" / names[c]);
      const auto frames = test::recorded_frames(c * 2, 2, width, height);
      for (std::size_t k = 0; k < frames.size(); ++k)
        cv::imwrite((work / "rec" / names[c] / ("f" + std::to_string(k) + ".png")).string(), frames[k]);
    }
  } else {
    if (geteuid() != 0) {
      std::fprintf(stderr, "--backend aravis needs root (loopback addresses for the emulators)\n");
      return 2;
    }
    for (int c = 0; c < cameras; ++c) {
      const std::string address = "127.0.0." + std::to_string(21 + c);
      addresses.push_back(std::make_unique<test::LoopbackAddress>(address));
      emulators.push_back(std::make_unique<test::GvEmulator>(address, "BENCH" + std::to_string(c), width,
                                                             height,
                                                             test::recorded_frames(c * 2, 2, width, height)));
      rig.cameras[c].backend = Backend::kAravis;
      rig.cameras[c].device = "BENCH" + std::to_string(c);
    }
  }

  RigCapture capture(rig);
  capture.open();
  SessionStore store((work / "session").string(), rig);
  std::vector<double> latency_ms;
  long rss_first = 0, rss_last = 0;
  std::vector<std::pair<std::size_t, long>> rss_trace;  // (set, KiB) at 1, 10, 50, 100, 150, ...
  int rejected = 0;
  std::string first_reason;
  const auto start = std::chrono::steady_clock::now();
  for (int k = 0; k < sets; ++k) {
    const CapturedSet set = capture.capture();
    if (!set.complete) {
      if (first_reason.empty()) first_reason = set.reason;
      ++rejected;
      continue;
    }
    store.commit(set);
    latency_ms.push_back((host_time_ns() - set.trigger_time_ns) / 1e6);
    if (latency_ms.size() == 1) rss_first = rss_kib();
    rss_last = rss_kib();
    const std::size_t n = latency_ms.size();
    if (n == 1 || n == 10 || n % 50 == 0) rss_trace.emplace_back(n, rss_last);
  }
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::uint64_t dropped = 0;
  for (const CameraStatus& s : capture.status())
    dropped += s.counters.failed + s.counters.underruns + s.counters.overflows;
  capture.close();

  std::printf("backend %s, %d cameras, %dx%d Mono8, %d sets, session on %s\n", backend.c_str(), cameras,
              width, height, sets, out_dir.c_str());
  if (!latency_ms.empty())
    std::printf("trigger -> set committed: median %.1f ms, worst %.1f ms\n", percentile(latency_ms, 0.5),
                *std::max_element(latency_ms.begin(), latency_ms.end()));
  std::printf("sustained: %.2f sets/s (%zu committed, %d rejected, %llu frames dropped/failed)\n",
              latency_ms.size() / elapsed, latency_ms.size(), rejected,
              static_cast<unsigned long long>(dropped));
  if (!first_reason.empty()) std::printf("first rejection: %s\n", first_reason.c_str());
  std::printf("RSS: %ld MiB at set 1, %ld MiB at set %zu (", rss_first / 1024, rss_last / 1024,
              latency_ms.size());
  for (const auto& [n, kib] : rss_trace) std::printf(" %zu:%ld", n, kib / 1024);
  std::printf(" )\n");
  if (!keep) {
    std::error_code ec;
    fs::remove_all(work, ec);
  }
  return rejected == 0 ? 0 : 1;
}
