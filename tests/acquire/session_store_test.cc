// The session store: atomic commit, numbering without gaps or reuse, disk full, pixel formats.

#include "rigcal/acquire/session_store.h"

#include <gtest/gtest.h>
#include <sys/mount.h>
#include <sys/resource.h>
#include <unistd.h>

#include <csignal>
#include <filesystem>
#include <fstream>

#include "rigcal/calib/formats/session.h"
#include "support/test_rig.h"

namespace rigcal {
namespace {

namespace fs = std::filesystem;
using test::ScratchDir;

const std::vector<std::string> kCameras = {"cam0", "cam1", "cam2"};

RigConfig store_rig(const fs::path& dir) { return test::fake_rig(dir, kCameras, 64, 48); }

CapturedSet make_set(int seed, int width = 64, int height = 48, const std::string& format = "Mono8") {
  CapturedSet set;
  set.complete = true;
  set.spread_ms = 0.25 * seed;
  for (std::size_t c = 0; c < kCameras.size(); ++c) {
    Frame f;
    f.camera = kCameras[c];
    f.serial = "SN" + std::to_string(100 + c);
    f.pixel_format = format;
    f.image = test::noise_image(width, height, seed * 10 + int(c), format == "Mono12" ? CV_16UC1 : CV_8UC1);
    f.width = width;
    f.height = height;
    f.frame_id = 1000 + seed;
    f.device_timestamp_ns = 5000000000LL + seed;
    f.system_timestamp_ns = 1700000000000000000LL + seed;
    f.exposure_us = 8000;
    f.gain = 1.5;
    set.frames.push_back(f);
  }
  return set;
}

void expect_stored(const fs::path& session, int id, const CapturedSet& set) {
  const fs::path dir = session / "sets" / set_dir_name(id);
  const SetRecord rec = load_set_record(dir.string());
  EXPECT_EQ(rec.id, id);
  ASSERT_EQ(rec.frames.size(), set.frames.size());
  for (std::size_t c = 0; c < set.frames.size(); ++c) {
    const FrameRecord& fr = rec.frames[c];
    const Frame& f = set.frames[c];
    EXPECT_EQ(fr.camera, f.camera);
    EXPECT_EQ(fr.serial, f.serial);
    EXPECT_EQ(fr.frame_id, f.frame_id);
    EXPECT_EQ(fr.device_timestamp_ns, f.device_timestamp_ns);
    EXPECT_EQ(fr.system_timestamp_ns, f.system_timestamp_ns);
    EXPECT_EQ(fr.status, "success");
    EXPECT_EQ(fr.pixel_format, f.pixel_format);
    const cv::Mat img = cv::imread((dir / fr.file).string(), cv::IMREAD_UNCHANGED);
    EXPECT_TRUE(test::same_pixels(img, f.image)) << dir / fr.file;
  }
  EXPECT_DOUBLE_EQ(rec.spread_ms, set.spread_ms);
}

std::vector<std::string> entries(const fs::path& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) out.push_back(e.path().filename().string());
  std::sort(out.begin(), out.end());
  return out;
}

TEST(SessionStore, NumbersWithoutGapsAndContinuesAfterReopen) {
  ScratchDir dir("store");
  const fs::path session = dir.path() / "s";
  std::vector<CapturedSet> sets;
  {
    SessionStore store(session.string(), store_rig(dir.path()));
    EXPECT_EQ(store.next_set_id(), 1);
    for (int k = 0; k < 3; ++k) {
      sets.push_back(make_set(k));
      EXPECT_EQ(store.commit(sets.back()), k + 1);
    }
  }
  EXPECT_TRUE(fs::is_regular_file(session / "session.yaml"));
  EXPECT_EQ(load_session_info(session.string()).rig.cameras.size(), kCameras.size());
  {
    SessionStore again(session.string(), store_rig(dir.path()));
    EXPECT_EQ(again.next_set_id(), 4);
    again.delete_set(3);  // moved to trash: its id is never handed out again
    EXPECT_EQ(again.set_ids(), (std::vector<int>{1, 2}));
    sets.push_back(make_set(3));
    EXPECT_EQ(again.commit(sets.back()), 4);
  }
  SessionStore third(session.string(), store_rig(dir.path()));
  EXPECT_EQ(third.next_set_id(), 5);
  EXPECT_EQ(third.set_ids(), (std::vector<int>{1, 2, 4}));
  EXPECT_TRUE(fs::is_directory(session / "trash" / "000003"));
  for (int id : {1, 2}) expect_stored(session, id, sets[id - 1]);
  expect_stored(session, 4, sets[3]);
  EXPECT_THROW(third.delete_set(3), std::invalid_argument);
}

TEST(SessionStore, OneStorePerSessionTheSecondIsRefusedNamingTheHolder) {
  ScratchDir dir("store-lock");
  const fs::path session = dir.path() / "s";
  {
    SessionStore first(session.string(), store_rig(dir.path()));
    try {
      SessionStore second(session.string(), store_rig(dir.path()));
      FAIL() << "a second store opened the session";
    } catch (const std::runtime_error& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find("is in use by another rigcal-acquire (pid " + std::to_string(::getpid()) + ")"),
                std::string::npos)
          << msg;
      EXPECT_NE(msg.find(session.string()), std::string::npos) << msg;
    }
    EXPECT_EQ(first.commit(make_set(0)), 1);
  }
  SessionStore after(session.string(), store_rig(dir.path()));  // released with the first
  EXPECT_EQ(after.next_set_id(), 2);
}

TEST(SessionStore, FailedSyncAfterTheRenameIsStoredButNotDurable) {
  ScratchDir dir("store-sync");
  const fs::path session = dir.path() / "s";
  SessionStore store(session.string(), store_rig(dir.path()));
  store.set_directory_sync([](const std::string& d) {
    throw std::system_error(EIO, std::generic_category(), "cannot fsync " + d);
  });
  const CapturedSet set = make_set(0);
  try {
    store.commit(set);
    FAIL() << "the failed sync was not reported";
  } catch (const SetNotDurable& e) {
    EXPECT_EQ(e.id(), 1);
    EXPECT_NE(std::string(e.what()).find("set 1 is stored but not durable"), std::string::npos) << e.what();
  }
  // It is there, whole, and its id is spent: what the daemon reports must agree with the disk.
  EXPECT_EQ(store.set_ids(), (std::vector<int>{1}));
  expect_stored(session, 1, set);
  store.set_directory_sync({});
  EXPECT_EQ(store.commit(make_set(1)), 2);
}

TEST(SessionStore, LeftoverTemporaryIsInvisibleAndRemovedOnReopen) {
  ScratchDir dir("tmp");
  const fs::path session = dir.path() / "s";
  {
    SessionStore store(session.string(), store_rig(dir.path()));
    store.commit(make_set(0));
  }
  // What a crash in the middle of commit 2 leaves behind.
  fs::create_directories(session / "sets" / ".tmp-000002");
  std::ofstream(session / "sets" / ".tmp-000002" / "cam0.png") << "half a png";
  EXPECT_EQ(list_set_ids(session.string()), (std::vector<int>{1}));
  SessionStore store(session.string(), store_rig(dir.path()));
  EXPECT_EQ(entries(session / "sets"), (std::vector<std::string>{"000001"}));
  EXPECT_EQ(store.commit(make_set(1)), 2);
}

TEST(SessionStore, RefusesIncompleteSets) {
  ScratchDir dir("incomplete");
  SessionStore store((dir.path() / "s").string(), store_rig(dir.path()));
  CapturedSet set = make_set(0);
  set.complete = false;
  set.reason = "camera cam1: no frame within 300 ms";
  try {
    store.commit(set);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("cam1"), std::string::npos);
  }
  EXPECT_TRUE(store.set_ids().empty());
  EXPECT_EQ(store.next_set_id(), 1);
}

TEST(SessionStore, SixteenBitAndBayerAreStoredLosslessly) {
  ScratchDir dir("formats");
  const fs::path session = dir.path() / "s";
  SessionStore store(session.string(), store_rig(dir.path()));
  const CapturedSet mono12 = make_set(1, 64, 48, "Mono12");
  const int id12 = store.commit(mono12);
  expect_stored(session, id12, mono12);
  const cv::Mat back =
      cv::imread((session / "sets" / set_dir_name(id12) / "cam0.png").string(), cv::IMREAD_UNCHANGED);
  EXPECT_EQ(back.depth(), CV_16U);

  const CapturedSet bayer = make_set(2, 64, 48, "BayerRG8");
  const int idb = store.commit(bayer);
  expect_stored(session, idb, bayer);
  const SetRecord rec = load_set_record((session / "sets" / set_dir_name(idb)).string());
  for (const FrameRecord& f : rec.frames) EXPECT_EQ(f.bayer_pattern, "RGGB");
  const cv::Mat raw =
      cv::imread((session / "sets" / set_dir_name(idb) / "cam0.png").string(), cv::IMREAD_UNCHANGED);
  EXPECT_EQ(raw.channels(), 1);  // raw mosaic, not demosaiced
}

// Disk full, injected: a file size limit makes write() fail with EFBIG part-way through a set.
TEST(SessionStore, WriteErrorLeavesNoPartialSetAndTheNextCommitWorks) {
  ScratchDir dir("efbig");
  const fs::path session = dir.path() / "s";
  SessionStore store(session.string(), store_rig(dir.path()));
  const CapturedSet small = make_set(0);
  ASSERT_EQ(store.commit(small), 1);

  rlimit saved{};
  ASSERT_EQ(getrlimit(RLIMIT_FSIZE, &saved), 0);
  auto old_handler = std::signal(SIGXFSZ, SIG_IGN);
  rlimit limit = saved;
  limit.rlim_cur = 100 * 1024;  // each 512x512 noise PNG is ~260 kB
  ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &limit), 0);
  bool threw = false;
  try {
    store.commit(make_set(1, 512, 512));
  } catch (const std::system_error& e) {
    threw = true;
    EXPECT_EQ(e.code().value(), EFBIG);
    EXPECT_NE(std::string(e.what()).find(session.string()), std::string::npos) << e.what();
  }
  setrlimit(RLIMIT_FSIZE, &saved);
  std::signal(SIGXFSZ, old_handler);
  EXPECT_TRUE(threw);

  EXPECT_EQ(entries(session / "sets"), (std::vector<std::string>{"000001"}));
  expect_stored(session, 1, small);
  const CapturedSet big = make_set(2, 512, 512);
  EXPECT_EQ(store.commit(big), 2);
  expect_stored(session, 2, big);
}

// Disk full, real: a 2 MB tmpfs mounted for the test (root only).
TEST(SessionStore, DiskFullOnTmpfsAndRecoveryWhenSpaceReturns) {
  if (geteuid() != 0) GTEST_SKIP() << "needs root to mount a tmpfs";
  ScratchDir dir("tmpfs");
  const fs::path mnt = dir.path() / "mnt";
  fs::create_directories(mnt);
  if (mount("tmpfs", mnt.c_str(), "tmpfs", 0, "size=2m") != 0)
    GTEST_SKIP() << "cannot mount tmpfs: " << strerror(errno);
  struct Unmount {
    fs::path p;
    ~Unmount() { umount2(p.c_str(), MNT_DETACH); }
  } unmount{mnt};

  const fs::path session = mnt / "s";
  SessionStore store(session.string(), store_rig(dir.path()));
  std::vector<CapturedSet> stored;
  int failures = 0;
  std::string message;
  for (int k = 0; k < 6 && failures == 0; ++k) {
    CapturedSet set = make_set(k, 512, 512);  // ~780 kB a set
    try {
      store.commit(set);
      stored.push_back(std::move(set));
    } catch (const std::system_error& e) {
      ++failures;
      message = e.what();
      EXPECT_EQ(e.code().value(), ENOSPC) << e.what();
    }
  }
  ASSERT_EQ(failures, 1);
  ASSERT_GE(stored.size(), 1u);
  EXPECT_NE(message.find(session.string()), std::string::npos) << message;
  std::vector<std::string> expected;
  for (std::size_t i = 0; i < stored.size(); ++i) expected.push_back(set_dir_name(int(i) + 1));
  EXPECT_EQ(entries(session / "sets"), expected);
  for (std::size_t i = 0; i < stored.size(); ++i) expect_stored(session, int(i) + 1, stored[i]);
  EXPECT_EQ(store.next_set_id(), int(stored.size()) + 1);

  ASSERT_EQ(mount("tmpfs", mnt.c_str(), "tmpfs", MS_REMOUNT, "size=16m"), 0) << strerror(errno);
  const CapturedSet after = make_set(99, 512, 512);
  EXPECT_EQ(store.commit(after), int(stored.size()) + 1);
  expect_stored(session, int(stored.size()) + 1, after);
}

}  // namespace
}  // namespace rigcal
