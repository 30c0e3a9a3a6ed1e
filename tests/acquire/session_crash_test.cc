// Crash safety of the set commit: a child process commits sets and is SIGKILLed at random
// moments; whatever it left must be whole sets only, and numbering must continue.

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <filesystem>
#include <random>
#include <thread>

#include "rigcal/calib/formats/session.h"
#include "rigcal/calib/formats/session_writer.h"
#include "support/test_rig.h"

namespace rigcal {
namespace {

namespace fs = std::filesystem;

const std::vector<std::string> kCameras = {"cam0", "cam1", "cam2"};

cv::Mat image_for(int id, std::size_t camera) { return test::noise_image(96, 64, id * 10 + int(camera)); }

SessionInfo info_for(const fs::path& dir) {
  SessionInfo info;
  info.rig = test::fake_rig(dir, kCameras, 96, 64);
  info.created = "2026-12-14T03:00:00Z";
  info.rigcal_version = "test";
  info.host = "test";
  return info;
}

[[noreturn]] void commit_forever(const std::string& session, const SessionInfo& info) {
  SessionWriter writer(session, info);
  for (;;) {
    const int id = writer.next_set_id();
    SetRecord set;
    std::vector<cv::Mat> images;
    for (std::size_t c = 0; c < kCameras.size(); ++c) {
      FrameRecord f;
      f.camera = kCameras[c];
      f.serial = "SN" + std::to_string(c);
      f.frame_id = static_cast<std::uint64_t>(id);
      set.frames.push_back(f);
      images.push_back(image_for(id, c));
    }
    if (writer.commit_set(set, images) != id) _exit(3);
  }
}

// Every visible set is whole and carries its own id's pixels; returns how many there are.
int verify_session(const fs::path& session) {
  const std::vector<int> ids = list_set_ids(session.string());
  for (std::size_t k = 0; k < ids.size(); ++k) {
    EXPECT_EQ(ids[k], int(k) + 1) << "gap or reuse in the numbering";
  }
  for (const auto& entry : fs::directory_iterator(session / "sets")) {
    const std::string name = entry.path().filename().string();
    if (name.rfind(".tmp-", 0) == 0) continue;  // invisible by contract; removed on reopen
    const SetRecord rec = load_set_record(entry.path().string());
    EXPECT_EQ(set_dir_name(rec.id), name);
    EXPECT_EQ(rec.frames.size(), kCameras.size()) << name;
    for (std::size_t c = 0; c < rec.frames.size(); ++c) {
      const cv::Mat img = cv::imread((entry.path() / rec.frames[c].file).string(), cv::IMREAD_UNCHANGED);
      EXPECT_TRUE(test::same_pixels(img, image_for(rec.id, c))) << name << "/" << rec.frames[c].file;
    }
  }
  return int(ids.size());
}

// A process kill, unlike a power cut, leaves the page cache intact, so a tmpfs shows the same
// outcomes as a disk while fsync costs nothing: the test runs in /dev/shm when there is one.
fs::path scratch_root() {
  std::error_code ec;
  return fs::is_directory("/dev/shm", ec) ? fs::path("/dev/shm") : fs::temp_directory_path();
}

TEST(SessionCrash, SigkillDuringCommitsLeavesOnlyWholeSets) {
  const fs::path root = scratch_root() / ("rigcal-crash-" + std::to_string(getpid()));
  struct Cleanup {
    fs::path p;
    ~Cleanup() {
      std::error_code ec;
      fs::remove_all(p, ec);
    }
  } cleanup{root};
  const fs::path session = root / "s";
  const SessionInfo info = info_for(root);
  // Kill moments spread over about two commit durations, measured here (set 1).
  std::chrono::steady_clock::time_point t0;
  {
    SessionWriter create(session.string(), info);
    t0 = std::chrono::steady_clock::now();
    SetRecord probe;
    for (const std::string& c : kCameras)
      probe.frames.push_back(FrameRecord{c, "", "", 0, 0, 0, 0, 0, "success", "Mono8", "", std::nullopt});
    std::vector<cv::Mat> images;
    for (std::size_t c = 0; c < kCameras.size(); ++c) images.push_back(image_for(1, c));
    create.commit_set(probe, images);
  }
  const auto commit_us =
      std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::steady_clock::now() - t0).count();
  std::mt19937 rng(20261214);
  std::uniform_int_distribution<long> delay_us(0, std::max<long>(500, 2 * commit_us));
  int kills = 0, interrupted = 0, committed = 0;
  while (committed < 100 && kills < 2000) {
    const pid_t child = fork();
    ASSERT_GE(child, 0);
    if (child == 0) commit_forever(session.string(), info);
    std::this_thread::sleep_for(std::chrono::microseconds(delay_us(rng)));
    kill(child, SIGKILL);
    int status = 0;
    waitpid(child, &status, 0);
    ASSERT_TRUE(WIFSIGNALED(status)) << "the writer stopped on its own, status " << status;
    ++kills;
    for (const auto& e : fs::directory_iterator(session / "sets"))
      if (e.path().filename().string().rfind(".tmp-", 0) == 0) ++interrupted;
    committed = verify_session(session);
    if (::testing::Test::HasFailure()) break;
  }
  EXPECT_GE(committed, 100);
  SessionWriter reopened(session.string(), info);
  EXPECT_EQ(reopened.next_set_id(), committed + 1);
  for (const auto& e : fs::directory_iterator(session / "sets"))
    EXPECT_NE(e.path().filename().string().rfind(".tmp-", 0), 0u) << "temporary survived the reopen";
  std::printf("%d kills, %d caught a set half-written, %d sets committed\n", kills, interrupted, committed);
}

}  // namespace
}  // namespace rigcal
