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
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>
#include <opencv2/imgcodecs.hpp>

#include "rigcal/calib/formats/rig_config.h"
#include "support/daemon_process.h"
#include "support/drawn_board.h"
#include "support/fake_rig_file.h"
#include "support/in_process_daemon.h"
#include "support/protocol_client.h"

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
    control.wait_for_status([](const json& s) { return !s["cameras"][1]["connected"].get<bool>(); }, 5000,
                            10);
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

struct BenchOptions {
  int cameras = 4, ctl_sets = 50, total_sets = 200, width = 2592, height = 2048;
  bool keep = false, status_only = false;
  int status_requests = 200;
};

void print_status_latency(const BenchOptions& o) {
  const Stats calm = status_latency(o.cameras, o.status_requests, false);
  const Stats retried = status_latency(o.cameras, o.status_requests, true);
  std::printf(
      "status, %d fake cameras previewed at 10 fps, %zu requests 10 ms apart: all connected median %.2f ms, "
      "p99 %.2f ms, worst %.2f ms; cam2 unreachable and retried every 2 s (1.5 s an attempt) median "
      "%.2f ms, p99 %.2f ms, worst %.2f ms\n",
      o.cameras, retried.n, calm.median, calm.p99, calm.worst, retried.median, retried.p99, retried.worst);
}

// Fake cameras replaying two drawn 9x6 boards each, at the bench's resolution.
rigcal::test::FakeRigFile write_bench_rig(const fs::path& dir, const BenchOptions& o) {
  rigcal::RigConfig rig;
  rig.name = "bench";
  const int sq = o.width / 16;
  for (int k = 0; k < o.cameras; ++k) {
    rigcal::CameraConfig c;
    c.name = "cam" + std::to_string(k + 1);
    c.backend = rigcal::Backend::kFake;
    c.device = (dir / "rec" / c.name).string();
    c.width = o.width;
    c.height = o.height;
    fs::create_directories(c.device);
    cv::imwrite(c.device + "/frame-00.png",
                rigcal::test::drawn_board(o.width, o.height, 9, 6, 3 * sq, 3 * sq, sq));
    cv::imwrite(c.device + "/frame-01.png",
                rigcal::test::drawn_board(o.width, o.height, 9, 6, 3 * sq + sq / 2, 3 * sq + sq / 3, sq));
    rig.cameras.push_back(c);
  }
  rig.master = rig.cameras.front().name;
  rig.board.cols = 9;
  rig.board.rows = 6;
  rig.board.square_mm = 25;
  rig.trigger.timeout_ms = 5000;
  rig.trigger.max_spread_ms = 100;
  rigcal::test::FakeRigFile file(dir, rig);
  file.save();
  return file;
}

// Trigger-to-committed through rigcal-ctl: the whole command, process start included; nothing if
// a capture failed.
std::optional<std::vector<double>> time_ctl_captures(const rigcal::test::FakeRigFile& file, int sets) {
  std::vector<double> ms;
  for (int k = 0; k < sets; ++k) {
    const auto t0 = Clock::now();
    const auto r = rigcal::test::run_program({RIGCAL_CTL_BIN, "--config", file.config(), "capture_global"},
                                             file.dir.string());
    if (r.code != 0) {
      std::fprintf(stderr, "capture %d failed: %s\n", k, r.err.c_str());
      return std::nullopt;
    }
    ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
  }
  return ms;
}

// capture_global requests numbered from first_id on an open connection, timed; nothing if one failed.
std::optional<std::vector<double>> time_captures(rigcal::test::ProtocolClient& client, int first_id,
                                                 int sets) {
  std::vector<double> ms;
  for (int k = 0; k < sets; ++k) {
    const auto t0 = Clock::now();
    auto reply = client.request({{"id", first_id + k}, {"cmd", "capture_global"}}, 60000);
    if (!reply || !reply->value("ok", false)) {
      std::fprintf(stderr, "capture failed: %s\n", reply ? reply->dump().c_str() : "no reply");
      return std::nullopt;
    }
    ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
  }
  return ms;
}

// Preview latency: frame arrival at the host (timestamp_ns) to the event decoded here.
std::vector<double> preview_latency(const std::string& socket) {
  std::vector<double> ms;
  rigcal::test::ProtocolClient viewer;
  viewer.connect(socket);
  viewer.request({{"id", 1}, {"cmd", "preview"}, {"max_fps", 10}, {"max_width", 648}});
  const auto until = Clock::now() + std::chrono::seconds(10);
  while (Clock::now() < until && ms.size() < 200) {
    auto e = viewer.read_event("preview", 1000);
    if (!e) continue;
    ms.push_back(static_cast<double>(realtime_ns() - (*e)["timestamp_ns"].get<std::int64_t>()) / 1e6);
  }
  return ms;
}

struct DaemonFigures {
  std::vector<double> ctl_ms, daemon_ms, preview_ms;
  long rss_start_kb = 0, rss_end_kb = 0, hwm_kb = 0;
  int committed = 0;
  std::string sets_in_session;
  int exit_code = 0;
};

void print_daemon_figures(const BenchOptions& o, int png_compression, const DaemonFigures& f) {
  const Stats c = stats(f.ctl_ms), d = stats(f.daemon_ms), p = stats(f.preview_ms);
  std::printf(
      "rigcal-acquire, %d fake cameras at %dx%d Mono8 (drawn 9x6 board, PNG level %d, board check on)\n",
      o.cameras, o.width, o.height, png_compression);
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
      f.rss_start_kb / 1024.0, f.rss_end_kb / 1024.0, f.committed, f.hwm_kb / 1024.0,
      f.sets_in_session.c_str());
  std::printf("daemon exit after SIGTERM: %d\n", f.exit_code);
}

// The real rigcal-acquire over the bench rig: captures through rigcal-ctl, on an open connection,
// previews, then memory once the session holds total_sets sets. Nothing if a step failed.
std::optional<DaemonFigures> measure_daemon(const rigcal::test::FakeRigFile& file, const BenchOptions& o) {
  rigcal::test::DaemonProcess daemon(rigcal::test::DaemonLaunch{
      RIGCAL_ACQUIRE_BIN, file.config(), file.socket(), (file.dir / "daemon.log").string(), file.session()});
  if (!daemon.up()) {
    std::fprintf(stderr, "%s\n", daemon.failure().c_str());
    return std::nullopt;
  }
  DaemonFigures f;
  f.rss_start_kb = status_kb(daemon.pid(), "VmRSS");
  auto ctl_ms = time_ctl_captures(file, o.ctl_sets);
  if (!ctl_ms) return std::nullopt;
  f.ctl_ms = std::move(*ctl_ms);
  // The same request on an open connection: the daemon's share without rigcal-ctl's start-up.
  rigcal::test::ProtocolClient client;
  client.connect(file.socket());
  auto daemon_ms = time_captures(client, 0, 20);
  if (!daemon_ms) return std::nullopt;
  f.daemon_ms = std::move(*daemon_ms);
  f.preview_ms = preview_latency(file.socket());
  f.committed = o.ctl_sets + 20;
  if (f.committed < o.total_sets) {
    if (!time_captures(client, f.committed, o.total_sets - f.committed)) return std::nullopt;
    f.committed = o.total_sets;
  }
  auto status = client.request({{"id", "s"}, {"cmd", "status"}});
  f.sets_in_session = status ? (*status)["sets"].dump() : "?";
  f.rss_end_kb = status_kb(daemon.pid(), "VmRSS");
  f.hwm_kb = status_kb(daemon.pid(), "VmHWM");
  f.exit_code = daemon.terminate();
  return f;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"rigcal-acquire figures: trigger-to-committed through rigcal-ctl, preview latency, memory"};
  BenchOptions o;
  app.add_option("--cameras", o.cameras)->check(CLI::Range(1, 16));
  app.add_option("--ctl-sets", o.ctl_sets, "sets timed through rigcal-ctl")->check(CLI::Range(1, 10000));
  app.add_option("--sets", o.total_sets, "sets in the session when memory is read")
      ->check(CLI::Range(1, 100000));
  app.add_option("--width", o.width);
  app.add_option("--height", o.height);
  app.add_flag("--keep", o.keep, "keep the scratch directory");
  app.add_option("--status-requests", o.status_requests, "status requests timed per case")
      ->check(CLI::Range(10, 100000));
  app.add_flag("--status-only", o.status_only, "only the status latency with a camera retried");
  CLI11_PARSE(app, argc, argv);

  print_status_latency(o);
  if (o.status_only) return 0;

  const fs::path dir = fs::temp_directory_path() / ("rigcal-daemon-bench-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const rigcal::test::FakeRigFile file = write_bench_rig(dir, o);
  const std::optional<DaemonFigures> figures = measure_daemon(file, o);
  if (!figures) return 1;
  print_daemon_figures(o, file.rig.storage.png_compression, *figures);
  if (!o.keep) fs::remove_all(dir);
  return 0;
}
