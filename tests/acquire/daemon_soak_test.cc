// A long session through the daemon: sets captured through four fake cameras with dropped and
// late frames, lost triggers and one camera lost and back every 200 sets. Nothing lost or
// half-written, ids
// contiguous, descriptors and memory flat, list_sets and status as fast at the end as at the
// start. RIGCAL_SOAK_SETS sets the length (default 100, the reduced variant of the normal pass;
// daemon_soak_long_test runs 2000).

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <thread>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "daemon_process.h"
#include "in_process_daemon.h"
#include "rigcal/calib/session.h"

namespace rigcal {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using test::ProtocolClient;
using Clock = std::chrono::steady_clock;

constexpr int kW = 160, kH = 120;

int soak_sets() {
  const char* env = std::getenv("RIGCAL_SOAK_SETS");
  return env ? std::max(10, std::atoi(env)) : 100;
}

std::size_t open_fds() {
  std::size_t n = 0;
  for (const auto& e : fs::directory_iterator("/proc/self/fd")) n += !e.path().empty();
  return n;
}

double rss_mb() {
  long pages = 0, resident = 0;
  if (FILE* f = std::fopen("/proc/self/statm", "r")) {
    if (std::fscanf(f, "%ld %ld", &pages, &resident) != 2) resident = 0;
    std::fclose(f);
  }
  return static_cast<double>(resident) * static_cast<double>(::sysconf(_SC_PAGESIZE)) / (1 << 20);
}

double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

// Flat frames with one distinct row per camera and index: tiny PNGs (thousands of sets stay a
// few MB on disk) that the board check dismisses at once, so the soak measures the daemon.
void write_flat_recordings(const fs::path& dir, const std::vector<std::string>& cameras) {
  for (std::size_t c = 0; c < cameras.size(); ++c) {
    fs::create_directories(dir / cameras[c]);
    for (int k = 0; k < 4; ++k) {
      cv::Mat img(kH, kW, CV_8UC1, cv::Scalar(90 + 10 * k + 3 * static_cast<int>(c)));
      img.row(5 + 5 * k + static_cast<int>(c)).setTo(200);
      cv::imwrite((dir / cameras[c] / ("frame-" + std::to_string(k) + ".png")).string(), img);
    }
  }
}

struct Sample {
  int sets;
  std::size_t fds;
  double rss_mb;
  double list_ms;
  double status_ms;
};

TEST(DaemonSoak, SetsThroughDropsLateFramesAndReconnectsStayWholeAndContiguous) {
  const int total = soak_sets();
  const std::vector<std::string> cams = {"cam0", "cam1", "cam2", "cam3"};
  test::InProcessDaemon d(
      cams,
      [&](RigConfig& rig) {
        const fs::path rec = fs::path(rig.cameras[0].device).parent_path();
        fs::remove_all(rec);
        write_flat_recordings(rec, cams);
        rig.trigger.timeout_ms = 120;
        for (std::size_t c = 0; c < rig.cameras.size(); ++c) {
          rig.cameras[c].width = kW;
          rig.cameras[c].height = kH;
          rig.cameras[c].fake.drop_probability = 0.004;
          rig.cameras[c].fake.latency_ms = 2;
          rig.cameras[c].fake.jitter_ms = 1;
          rig.cameras[c].fake.seed = 11 + c;
        }
      },
      [](DaemonOptions& o) { o.reconnect_period_s = 0.1; });
  ProtocolClient c, viewer;
  ASSERT_TRUE(c.connect(d.socket()));
  // A GUI-like client watching previews throughout.
  ASSERT_TRUE(viewer.connect(d.socket()));
  ASSERT_TRUE(viewer.request({{"cmd", "preview"}, {"max_fps", 5}, {"max_width", 80}}));
  std::atomic<bool> stop{false};
  std::atomic<int> previews{0};
  std::thread reader([&] {
    while (!stop) {
      if (auto line = viewer.read_line(100); line && line->find("\"preview\"") != std::string::npos) ++previews;
    }
  });

  std::mt19937 rng(2026);
  std::vector<Sample> samples;
  auto sample = [&](int sets) {
    const auto t0 = Clock::now();
    auto list = c.request({{"cmd", "list_sets"}, {"offset", std::max(0, sets - 1000)}});
    const double list_ms = ms_since(t0);
    const auto t1 = Clock::now();
    auto status = c.request({{"cmd", "status"}});
    const double status_ms = ms_since(t1);
    ASSERT_TRUE(list && status && (*list)["total"] == sets && (*status)["sets"] == sets);
    samples.push_back({sets, open_fds(), rss_mb(), list_ms, status_ms});
  };

  // One camera lost and back every 200 sets of the full soak (every tenth of a reduced one).
  const int reconnect_every = std::clamp(total / 10, 10, 200);
  int stored = 0, failed = 0, refused = 0, reconnects = 0, lost_triggers = 0;
  const auto start = Clock::now();
  while (stored < total) {
    if (stored > 0 && stored % reconnect_every == 0 && reconnects < stored / reconnect_every) {
      // One camera lost and back, in turn; captures are refused meanwhile.
      FakeCamera* lost = d.fakes[static_cast<std::size_t>(reconnects) % cams.size()];
      ++reconnects;
      lost->set_plugged(false);
      for (int k = 0; k < 500; ++k) {
        auto s = c.request({{"cmd", "status"}});
        if (s && !(*s)["rig_complete"].get<bool>()) break;
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
      }
      lost->set_plugged(true);
    }
    if (rng() % 100 == 0) d.fakes[rng() % cams.size()]->delay_next_frame(std::chrono::milliseconds(200));  // late
    if (rng() % 100 == 0) {  // a lost trigger: no frame, no id spent
      d.fakes[rng() % cams.size()]->ignore_next_triggers(1);
      ++lost_triggers;
    }
    auto reply = c.request({{"cmd", "capture_global"}, {"check_board", false}}, 20000);
    ASSERT_TRUE(reply) << "no reply after " << stored << " sets";
    if (reply->value("ok", false)) {
      ++stored;
      ASSERT_EQ((*reply)["set"]["id"], stored) << "ids must be contiguous";
      ASSERT_TRUE((*reply)["durable"].get<bool>());
      if (stored == 1 || stored % 100 == 0) sample(stored);
      continue;
    }
    const std::string error = reply->value("error", "");
    if (error.rfind("refused: camera", 0) == 0) {
      ++refused;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    } else {
      ASSERT_EQ(error.rfind("capture failed: ", 0), 0u) << error;
      ++failed;
    }
  }
  const double elapsed_s = ms_since(start) / 1000;
  auto final_status = c.request({{"cmd", "status"}});
  ASSERT_TRUE(final_status);
  std::uint64_t resyncs = 0;
  for (const json& cam : (*final_status)["cameras"]) resyncs += cam["counters"]["resyncs"].get<std::uint64_t>();
  stop = true;
  reader.join();

  std::printf("%d sets in %.1f s (%d rejected for dropped/late frames or lost triggers, %d refused while a camera "
              "was lost, %d reconnects, %d lost triggers, %llu resyncs, %d previews)\n",
              stored, elapsed_s, failed, refused, reconnects, lost_triggers,
              static_cast<unsigned long long>(resyncs), previews.load());
  std::printf("%8s %6s %8s %10s %10s\n", "sets", "fds", "RSS MB", "list ms", "status ms");
  for (const Sample& s : samples)
    std::printf("%8d %6zu %8.1f %10.2f %10.2f\n", s.sets, s.fds, s.rss_mb, s.list_ms, s.status_ms);

  EXPECT_GT(previews.load(), 0);
  // Each lost trigger is resynchronised (unless a reconnect restarted the ids first).
  if (lost_triggers >= 3) {
    EXPECT_GT(resyncs, 0u);
  }
  EXPECT_EQ(reconnects, (total - 1) / reconnect_every);
  if (reconnects > 0) {
    EXPECT_GT(refused, 0);
  }
  // Flat: over the second half of the run (caches, buffers and the largest list_sets page, which
  // grows to 1000 sets, settled by then) descriptors do not grow, and memory grows only by the
  // per-set records kept for list_sets (~7 kB a set: the set and its quality).
  ASSERT_FALSE(samples.empty());
  const Sample& settled = samples[samples.size() / 2];
  const Sample& last = samples.back();
  EXPECT_LE(last.fds, samples.front().fds + 4) << "descriptors leak";
  // A leaked frame per set would be 4 x 19 kB a set.
  EXPECT_LT(last.rss_mb - settled.rss_mb, 16.0 + 0.012 * (last.sets - settled.sets)) << "memory grows per set";
  double worst_list = 0, worst_status = 0;
  for (const Sample& s : samples) {
    worst_list = std::max(worst_list, s.list_ms);
    worst_status = std::max(worst_status, s.status_ms);
  }
  // Generous bounds (sanitizers, a loaded host): a reply that grew with the session would not
  // stay within them; the figures are printed above.
  EXPECT_LT(worst_list, 2000.0);
  EXPECT_LT(worst_status, 500.0);

  d.stop();
  // Every set on disk, whole, contiguous from 1.
  const std::vector<int> ids = list_set_ids(d.session());
  ASSERT_EQ(ids.size(), static_cast<std::size_t>(total));
  for (int k = 0; k < total; ++k) ASSERT_EQ(ids[static_cast<std::size_t>(k)], k + 1);
  for (int id : ids) {
    const std::string dir = d.session() + "/sets/" + set_dir_name(id);
    const SetRecord rec = load_set_record(dir);
    ASSERT_EQ(rec.frames.size(), cams.size()) << dir;
    for (const FrameRecord& f : rec.frames) {
      const cv::Mat img = cv::imread(dir + "/" + f.file, cv::IMREAD_UNCHANGED);
      ASSERT_EQ(img.cols, kW) << dir << "/" << f.file;
      ASSERT_EQ(img.rows, kH) << dir << "/" << f.file;
    }
  }
  for (const auto& e : fs::directory_iterator(d.session() + "/sets"))
    EXPECT_EQ(e.path().filename().string().find(".tmp-"), std::string::npos) << e.path();
}

}  // namespace
}  // namespace rigcal
