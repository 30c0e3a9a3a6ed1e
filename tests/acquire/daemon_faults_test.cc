// The daemon under camera and client faults, in-process over fake cameras: a lost camera being
// retried must not hold up status or the previews of the others; no client can lock others out.

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <thread>
#include <vector>

#include "daemon_process.h"
#include "in_process_daemon.h"

namespace rigcal {
namespace {

using nlohmann::json;
using test::ProtocolClient;
using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

// Waits until status reports camera `index` connected or not.
bool wait_connected(ProtocolClient& client, std::size_t index, bool connected, int timeout_ms) {
  const auto deadline = Clock::now() + std::chrono::milliseconds(timeout_ms);
  while (Clock::now() < deadline) {
    auto reply = client.request({{"cmd", "status"}});
    if (reply && (*reply)["cameras"][index]["connected"] == connected) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return false;
}

TEST(DaemonFaults, StatusAnswersAndOtherCamerasPreviewWhileALostCameraIsRetried) {
  test::InProcessDaemon d({"cam0", "cam1", "cam2"}, {}, [](DaemonOptions& o) { o.reconnect_period_s = 0.2; });
  ProtocolClient control;
  ASSERT_TRUE(control.connect(d.socket()));
  // cam1 becomes unreachable: every reconnect attempt holds it 1.5 s, as Aravis's discovery and
  // close do for a camera that does not answer.
  d.fakes[1]->set_unreachable_delay(std::chrono::milliseconds(1500));
  d.fakes[1]->set_plugged(false);
  ASSERT_TRUE(wait_connected(control, 1, false, 5000));

  ProtocolClient viewer;
  ASSERT_TRUE(viewer.connect(d.socket()));
  ASSERT_TRUE(viewer.request({{"cmd", "preview"}, {"cameras", {"cam0", "cam2"}}, {"max_fps", 20}, {"max_width", 64}}));
  std::mutex seen_mutex;
  std::map<std::string, std::vector<double>> seen_ms;  // preview arrivals per camera
  std::atomic<bool> stop{false};
  const auto t0 = Clock::now();
  std::thread reader([&] {
    while (!stop) {
      auto line = viewer.read_line(100);
      if (!line) continue;
      const json event = json::parse(*line, nullptr, false);
      if (event.is_object() && event.value("event", "") == "preview") {
        std::lock_guard<std::mutex> lock(seen_mutex);
        seen_ms[event["camera"].get<std::string>()].push_back(ms_since(t0));
      }
    }
  });

  std::vector<double> latencies;
  for (int k = 0; k < 200; ++k) {
    const auto start = Clock::now();
    auto reply = control.request({{"cmd", "status"}}, 10000);
    latencies.push_back(ms_since(start));
    ASSERT_TRUE(reply && reply->value("ok", false));
    EXPECT_FALSE((*reply)["cameras"][1]["connected"].get<bool>());
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  const double window_ms = ms_since(t0);
  stop = true;
  reader.join();
  std::sort(latencies.begin(), latencies.end());
  const double p99 = latencies[latencies.size() * 99 / 100];
  std::printf("status while cam1 is retried: median %.2f ms, p99 %.2f ms, max %.2f ms over %zu requests\n",
              latencies[latencies.size() / 2], p99, latencies.back(), latencies.size());
  // A status that waited on the retried camera would take most of its 1.5 s attempts.
  EXPECT_LT(p99, 500.0);

  std::lock_guard<std::mutex> lock(seen_mutex);
  for (const char* name : {"cam0", "cam2"}) {
    std::vector<double> t = seen_ms[name];
    ASSERT_GE(t.size(), 3u) << name << " stopped previewing";
    t.push_back(window_ms);
    double gap = 0;
    for (std::size_t k = 1; k < t.size(); ++k) gap = std::max(gap, t[k] - t[k - 1]);
    std::printf("%s: %zu previews in %.0f ms, longest gap %.0f ms\n", name, t.size() - 1, window_ms, gap);
    // A preview waiting for the rig-wide lock behind a reconnect would pause 1.5 s.
    EXPECT_LT(gap, 1000.0) << name;
  }
  EXPECT_TRUE(seen_ms["cam1"].empty());
}

TEST(DaemonFaults, ListSetsIsPagedInIdOrder) {
  test::InProcessDaemon d({"cam0", "cam1"});
  ProtocolClient c;
  ASSERT_TRUE(c.connect(d.socket()));
  for (int k = 0; k < 7; ++k) {
    auto reply = c.request({{"cmd", "capture_global"}, {"check_board", false}});
    ASSERT_TRUE(reply && reply->value("ok", false)) << (reply ? reply->dump() : "no reply");
  }
  auto all = c.request({{"cmd", "list_sets"}});
  ASSERT_TRUE(all && all->value("ok", false));
  EXPECT_EQ((*all)["total"], 7);
  EXPECT_EQ((*all)["sets"].size(), 7u);
  auto page = c.request({{"cmd", "list_sets"}, {"offset", 2}, {"limit", 3}});
  ASSERT_TRUE(page && page->value("ok", false)) << page->dump();
  EXPECT_EQ((*page)["total"], 7);
  EXPECT_EQ((*page)["offset"], 2);
  ASSERT_EQ((*page)["sets"].size(), 3u);
  for (int k = 0; k < 3; ++k) EXPECT_EQ((*page)["sets"][k]["id"], 3 + k);
  auto past = c.request({{"cmd", "list_sets"}, {"offset", 50}});
  ASSERT_TRUE(past && past->value("ok", false));
  EXPECT_TRUE((*past)["sets"].empty());
  auto too_many = c.request({{"cmd", "list_sets"}, {"limit", 1001}});
  ASSERT_TRUE(too_many);
  EXPECT_FALSE(too_many->value("ok", true));
  EXPECT_NE(too_many->value("error", "").find("limit must be an integer in [1, 1000]"), std::string::npos);
}

TEST(DaemonFaults, QualityIsAppendedOneLinePerSetAndReadBackOnReopen) {
  std::string before;
  test::InProcessDaemon d({"cam0", "cam1"});
  const std::string session = d.session();
  {
    ProtocolClient c;
    ASSERT_TRUE(c.connect(d.socket()));
    for (int k = 1; k <= 3; ++k) {
      auto reply = c.request({{"cmd", "capture_global"}, {"check_board", false}});
      ASSERT_TRUE(reply && reply->value("ok", false)) << (reply ? reply->dump() : "no reply");
      const std::string log = test::slurp(session + "/quality.jsonl");
      // What was there stays byte for byte; one line is added: the cost of a set is its own line.
      EXPECT_EQ(log.compare(0, before.size(), before), 0) << "set " << k << " rewrote earlier lines";
      EXPECT_EQ(std::count(log.begin(), log.end(), '\n'), k);
      const json last = json::parse(log.substr(before.size()));
      EXPECT_EQ(last["set"], k);
      EXPECT_FALSE(last["frames"]["cam1"]["found"].get<bool>());  // noise: no board
      before = log;
    }
  }
  d.stop();
  EXPECT_FALSE(std::filesystem::exists(session + "/quality.json"));
  // A crash mid-append leaves a cut last line: it costs that set's quality, nothing else.
  std::ofstream(session + "/quality.jsonl", std::ios::app) << R"({"set":4,"fra)";
  test::InProcessDaemon again({"cam0", "cam1"}, {}, [&](DaemonOptions& o) { o.session_dir = session; });
  ProtocolClient c;
  ASSERT_TRUE(c.connect(again.socket()));
  auto sets = c.request({{"cmd", "list_sets"}});
  ASSERT_TRUE(sets && sets->value("ok", false));
  ASSERT_EQ((*sets)["sets"].size(), 3u);
  for (const json& set : (*sets)["sets"]) {
    EXPECT_EQ(set["frames"][0]["quality"]["expected"], 54) << set.dump();
  }
}

}  // namespace
}  // namespace rigcal
