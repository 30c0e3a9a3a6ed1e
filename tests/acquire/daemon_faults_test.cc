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

#include "support/child_process.h"
#include "support/in_process_daemon.h"
#include "support/protocol_client.h"
#include "support/stuck_reconnect.h"

namespace rigcal {
namespace {

using nlohmann::json;
using test::ProtocolClient;
using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// Waits until status reports camera `index` connected or not.
bool wait_connected(ProtocolClient& client, std::size_t index, bool connected, int timeout_ms) {
  return client
      .wait_for_status([&](const json& status) { return status["cameras"][index]["connected"] == connected; },
                       timeout_ms)
      .has_value();
}

// A camera lost in the middle of a trigger is reported twice, by the capture and by the backend;
// the second reason must keep what status promises of a lost camera's last_error: when it was
// lost and that it is retried (docs/protocol.md). No reconnect attempt within the test rewrites it.
TEST(DaemonFaults, ALostCamerasLastErrorSaysWhenAndThatItIsRetried) {
  test::InProcessDaemon d(
      {"cam0", "cam1"}, [](RigConfig& rig) { rig.cameras[1].fake.disconnect_after = 1; },
      [](DaemonOptions& o) { o.reconnect_period_s = 600; });
  ProtocolClient control;
  ASSERT_TRUE(control.connect(d.socket()));
  ASSERT_TRUE(wait_connected(control, 1, false, 10000));
  auto reply = control.request({{"cmd", "status"}});
  ASSERT_TRUE(reply && reply->value("ok", false));
  const std::string error = (*reply)["cameras"][1]["last_error"].get<std::string>();
  EXPECT_EQ(error.rfind("lost at ", 0), 0u) << error;
  EXPECT_NE(error.find(": connection lost"), std::string::npos) << error;
  EXPECT_EQ(error.substr(error.size() - std::string("; reconnecting every 600.0 s").size()),
            "; reconnecting every 600.0 s")
      << error;
}

TEST(DaemonFaults, StatusAnswersAndOtherCamerasPreviewWhileALostCamerasReconnectIsStuck) {
  test::InProcessDaemon d({"cam0", "cam1", "cam2"}, {}, [](DaemonOptions& o) { o.reconnect_period_s = 0.2; });
  ProtocolClient control;
  ASSERT_TRUE(control.connect(d.socket()));
  d.fakes[1]->set_plugged(false);
  ASSERT_TRUE(wait_connected(control, 1, false, 5000));
  // The daemon's next attempt to reach cam1 gets stuck inside the camera, as Aravis's discovery
  // and close can for seconds. A status or a preview that waited for it (the camera's lock, the
  // rig-wide lock) would sit until the attempt is let go after 30 s, and the checks below fail.
  test::StuckReconnect stuck(*d.fakes[1], std::chrono::seconds(30));
  ASSERT_TRUE(stuck.attempt_held(std::chrono::seconds(5)));

  ProtocolClient viewer;
  ASSERT_TRUE(viewer.connect(d.socket()));
  ASSERT_TRUE(viewer.request(
      {{"cmd", "preview"}, {"cameras", {"cam0", "cam2"}}, {"max_fps", 20}, {"max_width", 64}}));
  std::mutex seen_mutex;
  std::map<std::string, int> seen;  // previews per camera
  std::atomic<bool> stop{false};
  std::thread reader([&] {
    while (!stop) {
      auto line = viewer.read_line(100);
      if (!line) continue;
      const json event = json::parse(*line, nullptr, false);
      if (event.is_object() && event.value("event", "") == "preview") {
        std::lock_guard<std::mutex> lock(seen_mutex);
        seen[event["camera"].get<std::string>()]++;
      }
    }
  });

  std::vector<double> latencies;
  for (int k = 0; k < 200; ++k) {
    const auto start = Clock::now();
    auto reply = control.request({{"cmd", "status"}}, 60000);
    latencies.push_back(ms_since(start));
    ASSERT_TRUE(reply && reply->value("ok", false));
    EXPECT_FALSE((*reply)["cameras"][1]["connected"].get<bool>());
    EXPECT_NE((*reply)["cameras"][1]["last_error"].get<std::string>().find("lost at "), std::string::npos);
  }
  // Previews of the others go on: enough of them, whatever the load, while the attempt is stuck.
  const auto deadline = Clock::now() + std::chrono::seconds(10);
  auto previewed = [&] {
    std::lock_guard<std::mutex> lock(seen_mutex);
    return seen["cam0"] >= 5 && seen["cam2"] >= 5;
  };
  while (!previewed() && Clock::now() < deadline) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  const bool held = stuck.still_held();
  stop = true;
  reader.join();
  std::sort(latencies.begin(), latencies.end());
  std::printf(
      "status while cam1's reconnect is stuck: median %.2f ms, p99 %.2f ms over %zu requests "
      "(figures: acquisition_daemon_bench)\n",
      latencies[latencies.size() / 2], latencies[latencies.size() * 99 / 100], latencies.size());
  EXPECT_TRUE(held) << "status or previews waited for cam1's reconnect attempt";
  std::lock_guard<std::mutex> lock(seen_mutex);
  EXPECT_GE(seen["cam0"], 5);
  EXPECT_GE(seen["cam2"], 5);
  EXPECT_EQ(seen["cam1"], 0);
}

TEST(DaemonFaults, ALostCameraComesBackWhenItsReconnectIsLetGo) {
  test::InProcessDaemon d({"cam0", "cam1"}, {}, [](DaemonOptions& o) { o.reconnect_period_s = 0.1; });
  ProtocolClient control;
  ASSERT_TRUE(control.connect(d.socket()));
  d.fakes[1]->set_plugged(false);
  ASSERT_TRUE(wait_connected(control, 1, false, 5000));
  {
    test::StuckReconnect stuck(*d.fakes[1], std::chrono::seconds(30));
    ASSERT_TRUE(stuck.attempt_held(std::chrono::seconds(5)));
    // Refused at once, not queued behind the attempt.
    auto refused = control.request({{"cmd", "capture_global"}, {"check_board", false}});
    ASSERT_TRUE(refused);
    EXPECT_EQ(refused->value("error", "").rfind("refused: camera cam1 is disconnected", 0), 0u)
        << refused->dump();
    EXPECT_TRUE(stuck.still_held());
  }
  // The attempt let go fails (still unplugged); the retries go on and find the camera back.
  d.fakes[1]->set_plugged(true);
  ASSERT_TRUE(wait_connected(control, 1, true, 5000));
  auto stored = control.request({{"cmd", "capture_global"}, {"check_board", false}});
  ASSERT_TRUE(stored && stored->value("ok", false)) << (stored ? stored->dump() : "no reply");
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
