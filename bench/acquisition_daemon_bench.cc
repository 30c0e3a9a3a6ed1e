// Figures of rigcal-acquire as operators see it: trigger-to-committed time of a global set
// through rigcal-ctl with 4 fake cameras at 2592x2048, preview latency, and the daemon's
// resident memory after 200 sets. Runs the real binaries in a scratch directory. Then the
// status latency while one camera is unreachable and retried, with the daemon in this process
// (fake cameras whose reconnect attempts hold the camera as long as an unanswered one does).
//
//   acquisition_daemon_bench [--cameras 4] [--ctl-sets 50] [--sets 200] [--keep] [--status-only]

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>
#include <opencv2/imgcodecs.hpp>

#include "rigcal/calib/formats/rig_config.h"
#include "support/daemon_process.h"
#include "support/drawn_board.h"
#include "support/in_process_daemon.h"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using Clock = std::chrono::steady_clock;

struct Stats {
  double median = 0, p95 = 0, p99 = 0, worst = 0;
  std::size_t n = 0;
};

Stats stats(std::vector<double> v) {
  Stats s;
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  s.n = v.size();
  s.median = v[v.size() / 2];
  s.p95 = v[std::min(v.size() - 1, v.size() * 95 / 100)];
  s.p99 = v[std::min(v.size() - 1, v.size() * 99 / 100)];
  s.worst = v.back();
  return s;
}

long status_kb(pid_t pid, const std::string& key) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(key + ":", 0) == 0) return std::stol(line.substr(key.size() + 1));
  }
  return -1;
}

// status requests 10 ms apart on one connection, while a GUI-like client watches previews of
// every camera; with retried, camera 2 is unplugged and every reconnect attempt (each 2 s) holds
// it 1.5 s, as Aravis's discovery and close do for a camera that does not answer.
Stats status_latency(int n_cameras, int requests, bool retried) {
  std::vector<std::string> names;
  for (int k = 0; k < n_cameras; ++k) names.push_back("cam" + std::to_string(k + 1));
  rigcal::test::InProcessDaemon d(names, {}, [](rigcal::DaemonOptions& o) { o.reconnect_period_s = 2; });
  rigcal::test::ProtocolClient control, viewer;
  control.connect(d.socket());
  viewer.connect(d.socket());
  viewer.request({{"cmd", "preview"}, {"max_fps", 10}, {"max_width", 648}});
  if (retried) {
    d.fakes[1]->set_unreachable_delay(std::chrono::milliseconds(1500));
    d.fakes[1]->set_plugged(false);
    for (int k = 0; k < 500; ++k) {
      auto s = control.request({{"cmd", "status"}});
      if (s && !(*s)["cameras"][1]["connected"].get<bool>()) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
  std::vector<double> ms;
  for (int k = 0; k < requests; ++k) {
    viewer.read_line(0);  // keep the viewer's socket drained
    const auto t0 = Clock::now();
    auto reply = control.request({{"cmd", "status"}}, 60000);
    ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
    if (!reply) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return stats(ms);
}

std::int64_t realtime_ns() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return std::int64_t{ts.tv_sec} * 1'000'000'000 + ts.tv_nsec;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"rigcal-acquire figures: trigger-to-committed through rigcal-ctl, preview latency, memory"};
  int n_cameras = 4, ctl_sets = 50, total_sets = 200, width = 2592, height = 2048;
  bool keep = false, status_only = false;
  int status_requests = 200;
  app.add_option("--cameras", n_cameras)->check(CLI::Range(1, 16));
  app.add_option("--ctl-sets", ctl_sets, "sets timed through rigcal-ctl")->check(CLI::Range(1, 10000));
  app.add_option("--sets", total_sets, "sets in the session when memory is read")
      ->check(CLI::Range(1, 100000));
  app.add_option("--width", width);
  app.add_option("--height", height);
  app.add_flag("--keep", keep, "keep the scratch directory");
  app.add_option("--status-requests", status_requests, "status requests timed per case")
      ->check(CLI::Range(10, 100000));
  app.add_flag("--status-only", status_only, "only the status latency with a camera retried");
  CLI11_PARSE(app, argc, argv);

  const Stats calm = status_latency(n_cameras, status_requests, false);
  const Stats retried = status_latency(n_cameras, status_requests, true);
  std::printf(
      "status, %d fake cameras previewed at 10 fps, %zu requests 10 ms apart: all connected median %.2f ms, "
      "p99 %.2f ms, worst %.2f ms; cam2 unreachable and retried every 2 s (1.5 s an attempt) median "
      "%.2f ms, p99 %.2f ms, worst %.2f ms\n",
      n_cameras, retried.n, calm.median, calm.p99, calm.worst, retried.median, retried.p99, retried.worst);
  if (status_only) return 0;

  const fs::path dir = fs::temp_directory_path() / ("rigcal-daemon-bench-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  rigcal::RigConfig rig;
  rig.name = "bench";
  const int sq = width / 16;
  for (int k = 0; k < n_cameras; ++k) {
    rigcal::CameraConfig c;
    c.name = "cam" + std::to_string(k + 1);
    c.backend = rigcal::Backend::kFake;
    c.device = (dir / "rec" / c.name).string();
    c.width = width;
    c.height = height;
    fs::create_directories(c.device);
    cv::imwrite(c.device + "/frame-00.png",
                rigcal::test::drawn_board(width, height, 9, 6, 3 * sq, 3 * sq, sq));
    cv::imwrite(c.device + "/frame-01.png",
                rigcal::test::drawn_board(width, height, 9, 6, 3 * sq + sq / 2, 3 * sq + sq / 3, sq));
    rig.cameras.push_back(c);
  }
  rig.master = rig.cameras.front().name;
  rig.board.cols = 9;
  rig.board.rows = 6;
  rig.board.square_mm = 25;
  rig.trigger.timeout_ms = 5000;
  rig.trigger.max_spread_ms = 100;
  rig.storage.root = (dir / "sessions").string();
  rig.daemon.socket = (dir / "acq.sock").string();
  const std::string config = (dir / "rig.yaml").string();
  rigcal::save_rig_config(config, rig);
  const std::string session = (dir / "session").string();

  const pid_t pid = rigcal::test::spawn({RIGCAL_ACQUIRE_BIN, "--config", config, "--session", session},
                                        (dir / "daemon.log").string());
  if (!rigcal::test::wait_for_socket(rig.daemon.socket, pid, 60000)) {
    std::fprintf(stderr, "daemon did not start:\n%s\n",
                 rigcal::test::slurp((dir / "daemon.log").string()).c_str());
    return 1;
  }
  const long rss_start = status_kb(pid, "VmRSS");

  // 1. Trigger-to-committed through rigcal-ctl: the whole command, process start included.
  std::vector<double> ctl_ms, daemon_ms;
  for (int k = 0; k < ctl_sets; ++k) {
    const auto t0 = Clock::now();
    const auto r =
        rigcal::test::run_program({RIGCAL_CTL_BIN, "--config", config, "capture_global"}, dir.string());
    const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    if (r.code != 0) {
      std::fprintf(stderr, "capture %d failed: %s\n", k, r.err.c_str());
      rigcal::test::terminate(pid);
      return 1;
    }
    ctl_ms.push_back(ms);
  }
  // The same request on an open connection: the daemon's share without rigcal-ctl's start-up.
  rigcal::test::ProtocolClient client;
  client.connect(rig.daemon.socket);
  for (int k = 0; k < 20; ++k) {
    const auto t0 = Clock::now();
    auto reply = client.request({{"id", k}, {"cmd", "capture_global"}}, 60000);
    if (!reply || !reply->value("ok", false)) {
      std::fprintf(stderr, "capture failed: %s\n", reply ? reply->dump().c_str() : "no reply");
      rigcal::test::terminate(pid);
      return 1;
    }
    daemon_ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
  }

  // 2. Preview latency: frame arrival at the host (timestamp_ns) to the event decoded here.
  std::vector<double> preview_ms;
  {
    rigcal::test::ProtocolClient viewer;
    viewer.connect(rig.daemon.socket);
    viewer.request({{"id", 1}, {"cmd", "preview"}, {"max_fps", 10}, {"max_width", 648}});
    const auto until = Clock::now() + std::chrono::seconds(10);
    while (Clock::now() < until && preview_ms.size() < 200) {
      auto line = viewer.read_line(1000);
      if (!line) continue;
      const json e = json::parse(*line, nullptr, false);
      if (!e.is_object() || e.value("event", "") != "preview") continue;
      const std::int64_t now = realtime_ns();
      preview_ms.push_back(static_cast<double>(now - e["timestamp_ns"].get<std::int64_t>()) / 1e6);
    }
  }

  // 3. Memory after total_sets sets in the session.
  int committed = ctl_sets + 20;
  while (committed < total_sets) {
    auto reply = client.request({{"id", committed}, {"cmd", "capture_global"}}, 60000);
    if (!reply || !reply->value("ok", false)) {
      std::fprintf(stderr, "capture failed: %s\n", reply ? reply->dump().c_str() : "no reply");
      rigcal::test::terminate(pid);
      return 1;
    }
    ++committed;
  }
  auto status = client.request({{"id", "s"}, {"cmd", "status"}});
  const long rss_end = status_kb(pid, "VmRSS");
  const long hwm = status_kb(pid, "VmHWM");
  const int exit_code = rigcal::test::terminate(pid);

  const Stats c = stats(ctl_ms), d = stats(daemon_ms), p = stats(preview_ms);
  std::printf(
      "rigcal-acquire, %d fake cameras at %dx%d Mono8 (drawn 9x6 board, PNG level %d, board check on)\n",
      n_cameras, width, height, rig.storage.png_compression);
  std::printf(
      "trigger-to-committed through rigcal-ctl (%zu sets): median %.1f ms, p95 %.1f ms, worst %.1f ms\n", c.n,
      c.median, c.p95, c.worst);
  std::printf("  same on an open connection (%zu sets): median %.1f ms, worst %.1f ms\n", d.n, d.median,
              d.worst);
  std::printf(
      "preview latency, frame arrival to event decoded (%zu events, 648 px, 10 fps/camera): median %.1f ms, "
      "p95 %.1f ms, worst %.1f ms\n",
      p.n, p.median, p.p95, p.worst);
  std::printf(
      "daemon memory: RSS %.1f MiB at start, %.1f MiB after %d sets (peak %.1f MiB); sets in session: %s\n",
      rss_start / 1024.0, rss_end / 1024.0, committed, hwm / 1024.0,
      status ? (*status)["sets"].dump().c_str() : "?");
  std::printf("daemon exit after SIGTERM: %d\n", exit_code);
  if (!keep) fs::remove_all(dir);
  return 0;
}
