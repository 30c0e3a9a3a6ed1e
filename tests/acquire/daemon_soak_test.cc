// A long session through the daemon: sets captured through four fake cameras with dropped and
// late frames, lost triggers and one camera lost and back every 200 sets. Nothing lost or
// half-written, ids contiguous (on disk and through list_sets), descriptors and memory flat,
// list_sets and status as fast at the end as at the start. RIGCAL_SOAK_SETS sets the length
// (default 100, the reduced variant of the normal pass; daemon_soak_long_test runs 2000: only
// that one is long enough for a leak of a few kB a set to stand out of the noise).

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

#include "rigcal/calib/formats/session.h"
#include "support/heap_bytes.h"
#include "support/in_process_daemon.h"
#include "support/protocol_client.h"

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

double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

struct Latency {
  double median = 0, p99 = 0;
};

Latency latency(std::vector<double> ms) {
  std::sort(ms.begin(), ms.end());
  return {ms[ms.size() / 2], ms[std::min(ms.size() - 1, ms.size() * 99 / 100)]};
}

// The latencies of a window: status, and list_sets of one page of the same size in every window
// (the last page, where a reply whose cost grew with the session would show it).
struct Window {
  int sets = 0;
  Latency status, list;
};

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
  double heap_mb;  // allocated and not freed (heap_bytes.h)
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
      if (auto line = viewer.read_line(100); line && line->find("\"preview\"") != std::string::npos)
        ++previews;
    }
  });

  std::mt19937 rng(2026);
  const int sample_every = std::max(1, total / 20);
  const int first_window = std::max(10, total / 10);
  const int page = std::min(100, first_window);
  std::vector<Sample> samples;
  auto sample = [&](int sets) {
    {
      auto list = c.request({{"cmd", "list_sets"}, {"offset", std::max(0, sets - 100)}, {"limit", 100}});
      auto status = c.request({{"cmd", "status"}});
      ASSERT_TRUE(list && status && (*list)["total"] == sets && (*status)["sets"] == sets);
    }  // the replies are freed before memory is read
    samples.push_back({sets, open_fds(), rss_mb(), test::heap_in_use_bytes() / (1 << 20)});
  };
  std::vector<Window> windows;
  auto time_window = [&](int sets) {
    std::vector<double> status_ms, list_ms;
    for (int k = 0; k < 60; ++k) {
      const auto t0 = Clock::now();
      auto status = c.request({{"cmd", "status"}});
      status_ms.push_back(ms_since(t0));
      ASSERT_TRUE(status && (*status)["sets"] == sets);
      if (k % 3 == 0) {
        const auto t1 = Clock::now();
        auto list = c.request({{"cmd", "list_sets"}, {"offset", sets - page}, {"limit", page}});
        list_ms.push_back(ms_since(t1));
        ASSERT_TRUE(list && (*list)["sets"].size() == static_cast<std::size_t>(page));
      }
    }
    windows.push_back({sets, latency(status_ms), latency(list_ms)});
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
      c.wait_for_status([](const json& s) { return !s["rig_complete"].get<bool>(); }, 2500, 5);
      lost->set_plugged(true);
    }
    if (rng() % 100 == 0)
      d.fakes[rng() % cams.size()]->delay_next_frame(std::chrono::milliseconds(200));  // late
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
      if (stored == 1 || stored % sample_every == 0) sample(stored);
      if (stored == first_window) time_window(stored);
      if (stored == total) time_window(stored);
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
  for (const json& cam : (*final_status)["cameras"])
    resyncs += cam["counters"]["resyncs"].get<std::uint64_t>();
  stop = true;
  reader.join();

  std::printf(
      "%d sets in %.1f s (%d rejected for dropped/late frames or lost triggers, %d refused while a camera "
      "was lost, %d reconnects, %d lost triggers, %llu resyncs, %d previews)\n",
      stored, elapsed_s, failed, refused, reconnects, lost_triggers, static_cast<unsigned long long>(resyncs),
      previews.load());
  std::printf("%8s %6s %8s %8s\n", "sets", "fds", "RSS MB", "heap MB");
  for (const Sample& s : samples) std::printf("%8d %6zu %8.1f %8.2f\n", s.sets, s.fds, s.rss_mb, s.heap_mb);
  for (const Window& w : windows) {
    std::printf(
        "after %d sets: status median %.2f ms, p99 %.2f ms (60); list_sets of %d sets median %.2f ms, "
        "p99 %.2f ms (20)\n",
        w.sets, w.status.median, w.status.p99, page, w.list.median, w.list.p99);
  }

  EXPECT_GT(previews.load(), 0);
  // Each lost trigger is resynchronised (unless a reconnect restarted the ids first).
  if (lost_triggers >= 3) {
    EXPECT_GT(resyncs, 0u);
  }
  EXPECT_EQ(reconnects, (total - 1) / reconnect_every);
  if (reconnects > 0) {
    EXPECT_GT(refused, 0);
  }
  // Flat, from a tenth of the run (caches, buffers and arenas settled by then) to its end. The
  // daemon keeps ~350 bytes a set for list_sets (set_index.h); the SetRecords and quality objects
  // it kept before took ~4.5 kB a set and a board-check thread per frame leaked 0.8 kB more, which
  // over the 1800 sets after the baseline of the long soak is 12 MB: heap and RSS would both fail.
  ASSERT_GE(samples.size(), 3u);
  const Sample& settled =
      *std::find_if(samples.begin(), samples.end(), [&](const Sample& s) { return s.sets >= first_window; });
  const Sample& last = samples.back();
  const int later_sets = last.sets - settled.sets;
  EXPECT_LE(last.fds, samples.front().fds + 4) << "descriptors leak";
  EXPECT_LT(last.heap_mb - settled.heap_mb, 1.0 + 1e-3 * later_sets)
      << "the heap grows by more than 1 kB a set (" << later_sets << " sets)";
  // RSS also moves by a few MB as glibc returns the top of its heaps or not; under the sanitizers
  // it holds their quarantine and shadow: there the heap figure above is the measure.
  if (!test::kSanitizedHeap) {
    EXPECT_LT(last.rss_mb - settled.rss_mb, 6.0 + 1e-3 * later_sets)
        << "RSS grows (" << later_sets << " sets)";
  }
  // As fast at the end as at the start, as medians (a loaded CI host moves single requests, not the
  // middle of 60): generous ratios, with a floor of a few ms for sub-millisecond replies. A reply
  // that read the session from disk or scanned it would grow with it; absolute figures: the bench.
  ASSERT_EQ(windows.size(), 2u);
  const Window& early = windows.front();
  const Window& late = windows.back();
  EXPECT_LT(late.status.median, 3 * early.status.median + 5.0) << "status slows down as the session grows";
  EXPECT_LT(late.list.median, 3 * early.list.median + 20.0) << "list_sets slows down as the session grows";

  // list_sets, page after page as a client walks it, lists every set once, in order.
  int listed = 0;
  for (int offset = 0;; offset += 1000) {
    auto page = c.request({{"cmd", "list_sets"}, {"offset", offset}});
    ASSERT_TRUE(page && page->value("ok", false));
    ASSERT_EQ((*page)["total"], total);
    for (const json& set : (*page)["sets"]) {
      ASSERT_EQ(set["id"], ++listed);
      ASSERT_EQ(set["frames"].size(), cams.size());
    }
    if (offset + static_cast<int>((*page)["sets"].size()) >= total) break;
  }
  EXPECT_EQ(listed, total);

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
