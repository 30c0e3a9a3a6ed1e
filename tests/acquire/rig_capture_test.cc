// Set matching and rejection with the fake backend: what a set is, and every way it can fail.

#include "rigcal/acquire/rig_capture.h"

#include <gtest/gtest.h>

#include <atomic>
#include <thread>

#include "rigcal/acquire/fake_camera.h"
#include "rigcal/acquire/session_store.h"
#include "rigcal/calib/formats/session.h"
#include "support/stuck_reconnect.h"
#include "support/test_rig.h"

namespace rigcal {
namespace {

using test::ScratchDir;

const std::vector<std::string> kCameras = {"cam0", "cam1", "cam2"};
constexpr int kW = 64, kH = 48, kFrames = 5;

struct Fixture {
  ScratchDir dir{"capture"};
  std::vector<std::vector<cv::Mat>> recorded;
  RigConfig rig;
  std::vector<FakeCamera*> fakes;
  std::unique_ptr<RigCapture> capture;

  explicit Fixture(std::function<void(RigConfig&)> tweak = {}) {
    recorded = test::write_recordings(dir.path() / "rec", kCameras, kFrames, kW, kH);
    rig = test::fake_rig(dir.path() / "rec", kCameras, kW, kH);
    if (tweak) tweak(rig);
    std::vector<std::unique_ptr<Camera>> cams;
    for (const CameraConfig& c : rig.cameras) {
      auto cam = std::make_unique<FakeCamera>(c);
      fakes.push_back(cam.get());
      cams.push_back(std::move(cam));
    }
    capture = std::make_unique<RigCapture>(rig, std::move(cams));
    capture->open();
  }

  // The k-th trigger of camera c serves recording k mod kFrames.
  void expect_frames_are(const CapturedSet& set, int k) {
    ASSERT_EQ(set.frames.size(), kCameras.size());
    for (std::size_t c = 0; c < kCameras.size(); ++c) {
      EXPECT_EQ(set.frames[c].camera, kCameras[c]);
      EXPECT_TRUE(test::same_pixels(set.frames[c].image, recorded[c][k % kFrames]))
          << "camera " << kCameras[c] << " trigger " << k;
    }
  }
};

TEST(RigCapture, CompleteSetsReplayTheRecordingInOrder) {
  Fixture f;
  for (int k = 0; k < 7; ++k) {
    const CapturedSet set = f.capture->capture();
    ASSERT_TRUE(set.complete) << set.reason;
    EXPECT_TRUE(set.reason.empty());
    EXPECT_LE(set.spread_ms, f.rig.trigger.max_spread_ms);
    f.expect_frames_are(set, k);
    for (const Frame& fr : set.frames) {
      EXPECT_EQ(fr.serial, "fake-" + fr.camera);
      EXPECT_GE(fr.system_timestamp_ns, set.trigger_time_ns);
      EXPECT_EQ(fr.status, FrameStatus::kSuccess);
    }
  }
}

TEST(RigCapture, DroppedFrameRejectsTheSetNamingTheCamera) {
  Fixture f([](RigConfig& rig) { rig.cameras[1].fake.drop_probability = 1.0; });
  const CapturedSet set = f.capture->capture();
  EXPECT_FALSE(set.complete);
  ASSERT_EQ(set.problems.size(), 1u);
  EXPECT_EQ(set.problems[0].camera, "cam1");
  EXPECT_EQ(set.problems[0].cause, RejectCause::kMissing);
  EXPECT_NE(set.reason.find("camera cam1: no frame within 300 ms of the trigger"), std::string::npos)
      << set.reason;
}

TEST(RigCapture, LateFrameRejectsItsSetAndIsNotTakenForTheNext) {
  Fixture f([](RigConfig& rig) { rig.trigger.max_spread_ms = 1000; });
  ASSERT_TRUE(f.capture->capture().complete);                    // trigger 0
  f.fakes[2]->delay_next_frame(std::chrono::milliseconds(450));  // trigger 1 arrives after the timeout
  const CapturedSet late = f.capture->capture();
  EXPECT_FALSE(late.complete);
  ASSERT_EQ(late.problems.size(), 1u);
  EXPECT_EQ(late.problems[0].camera, "cam2");
  EXPECT_EQ(late.problems[0].cause, RejectCause::kMissing);
  // Trigger 2 starts at ~300 ms; trigger 1's frame of cam2 lands at ~450 ms, after the trigger
  // (so the host timestamp cannot tell) but before trigger 2's own frame at ~500 ms.
  f.fakes[2]->delay_next_frame(std::chrono::milliseconds(200));
  const CapturedSet next = f.capture->capture();
  ASSERT_TRUE(next.complete) << next.reason;
  f.expect_frames_are(next, 2);
  EXPECT_EQ(next.stale_frames, 1);
}

TEST(RigCapture, SpreadWiderThanAllowedIsRejected) {
  Fixture f([](RigConfig& rig) { rig.cameras[2].fake.latency_ms = 150; });
  const CapturedSet set = f.capture->capture();
  EXPECT_FALSE(set.complete);
  ASSERT_EQ(set.problems.size(), 1u);
  EXPECT_EQ(set.problems[0].cause, RejectCause::kSpread);
  EXPECT_GT(set.spread_ms, 100.0);
  // The message docs/protocol.md shows: short numbers, the rig file's key.
  EXPECT_NE(set.reason.find(" ms (trigger.max_spread_ms 50)"), std::string::npos) << set.reason;
  EXPECT_EQ(set.reason.find("000 ms"), std::string::npos) << set.reason;
  EXPECT_EQ(set.frames.size(), kCameras.size());
}

TEST(RigCapture, JitterWithinTheLimitIsAccepted) {
  Fixture f([](RigConfig& rig) {
    for (auto& c : rig.cameras) {
      c.fake.latency_ms = 15;
      c.fake.jitter_ms = 10;
    }
  });
  for (int k = 0; k < 5; ++k) {
    const CapturedSet set = f.capture->capture();
    ASSERT_TRUE(set.complete) << set.reason;
    f.expect_frames_are(set, k);
  }
}

TEST(RigCapture, IncompleteBufferRejectsTheSet) {
  Fixture f;
  f.fakes[0]->fail_next_frame(FrameStatus::kMissingPackets);
  const CapturedSet set = f.capture->capture();
  EXPECT_FALSE(set.complete);
  ASSERT_EQ(set.problems.size(), 1u);
  EXPECT_EQ(set.problems[0].cause, RejectCause::kBadStatus);
  EXPECT_NE(set.reason.find("missing_packets"), std::string::npos);
  ASSERT_TRUE(f.capture->capture().complete);
}

TEST(RigCapture, CameraLostMidSetAndComingBack) {
  Fixture f([](RigConfig& rig) { rig.cameras[1].fake.disconnect_after = 2; });
  ASSERT_TRUE(f.capture->capture().complete);
  ASSERT_TRUE(f.capture->capture().complete);
  const CapturedSet lost = f.capture->capture();  // cam1 dies with this trigger's frame
  EXPECT_FALSE(lost.complete);
  ASSERT_EQ(lost.problems.size(), 1u);
  EXPECT_EQ(lost.problems[0].camera, "cam1");
  EXPECT_EQ(lost.problems[0].cause, RejectCause::kDisconnected);
  EXPECT_FALSE(f.fakes[1]->connected());

  EXPECT_FALSE(f.capture->reconnect(1));  // unplugged
  const CapturedSet still = f.capture->capture();
  EXPECT_FALSE(still.complete);
  ASSERT_EQ(still.problems.size(), 1u);
  EXPECT_EQ(still.problems[0].cause, RejectCause::kDisconnected);

  f.fakes[1]->set_plugged(true);
  EXPECT_TRUE(f.capture->reconnect(1));
  const CapturedSet back = f.capture->capture();
  ASSERT_TRUE(back.complete) << back.reason;
  EXPECT_TRUE(f.fakes[1]->connected());
  const auto status = f.capture->status();
  EXPECT_EQ(status[1].counters.disconnects, 1u);
}

TEST(RigCapture, TriggerIgnoredWithoutSpendingAnIdIsResyncedAndTheNextSetCaptured) {
  Fixture f;
  ASSERT_TRUE(f.capture->capture().complete);
  f.fakes[1]->ignore_next_triggers(1);  // busy, or its action packet lost: no frame, no id spent
  const CapturedSet missed = f.capture->capture();
  EXPECT_FALSE(missed.complete);
  ASSERT_EQ(missed.problems.size(), 1u);
  EXPECT_EQ(missed.problems[0].camera, "cam1");
  EXPECT_EQ(missed.problems[0].cause, RejectCause::kMissing);
  // Every later set is whole: cam1's frames carry the id the missed trigger would have had.
  for (int k = 2; k < 6; ++k) {
    const CapturedSet next = f.capture->capture();
    ASSERT_TRUE(next.complete) << "set " << k << ": " << next.reason;
    ASSERT_EQ(next.frames.size(), kCameras.size());
    EXPECT_EQ(next.stale_frames, 0);
    // cam1 served one image fewer: it never saw the ignored trigger.
    EXPECT_TRUE(test::same_pixels(next.frames[1].image, f.recorded[1][(k - 1) % kFrames])) << "set " << k;
    EXPECT_TRUE(test::same_pixels(next.frames[0].image, f.recorded[0][k % kFrames])) << "set " << k;
  }
  const auto status = f.capture->status();
  EXPECT_EQ(status[1].resyncs, 1u);
  EXPECT_EQ(status[0].resyncs, 0u);
}

TEST(RigCapture, TwoIgnoredTriggersThenALateFrameAreAllSortedOut) {
  Fixture f([](RigConfig& rig) { rig.trigger.max_spread_ms = 1000; });
  ASSERT_TRUE(f.capture->capture().complete);
  f.fakes[2]->ignore_next_triggers(2);
  EXPECT_FALSE(f.capture->capture().complete);
  EXPECT_FALSE(f.capture->capture().complete);
  // cam2's next frame comes after the timeout, during the following trigger's wait: it is that
  // (third) trigger's frame, not the fourth's, although its id is the one expected two sets ago.
  f.fakes[2]->delay_next_frame(std::chrono::milliseconds(450));
  EXPECT_FALSE(f.capture->capture().complete);
  f.fakes[2]->delay_next_frame(std::chrono::milliseconds(200));
  const CapturedSet next = f.capture->capture();
  ASSERT_TRUE(next.complete) << next.reason;
  EXPECT_EQ(next.stale_frames, 1);
  EXPECT_TRUE(test::same_pixels(next.frames[2].image, f.recorded[2][2 % kFrames]));
  EXPECT_TRUE(test::same_pixels(next.frames[0].image, f.recorded[0][4]));  // cam0's fifth trigger
}

TEST(RigCapture, ReconnectWhoseConfigurationFailsLeavesTheCameraDisconnected) {
  Fixture f([](RigConfig& rig) { rig.cameras[1].fake.disconnect_after = 1; });
  ASSERT_TRUE(f.capture->capture().complete);
  EXPECT_FALSE(f.capture->capture().complete);  // cam1 lost
  f.fakes[1]->set_plugged(true);
  f.fakes[1]->fail_next_configuration("TriggerSource refused");
  EXPECT_FALSE(f.capture->reconnect(1));
  EXPECT_FALSE(f.fakes[1]->connected());
  const auto status = f.capture->status();
  EXPECT_FALSE(status[1].connected);
  EXPECT_NE(status[1].last_error.find("TriggerSource refused"), std::string::npos) << status[1].last_error;
  const CapturedSet refused = f.capture->capture();
  ASSERT_EQ(refused.problems.size(), 1u);
  EXPECT_EQ(refused.problems[0].cause, RejectCause::kDisconnected);
  EXPECT_TRUE(f.capture->reconnect(1));
  EXPECT_TRUE(f.capture->status()[1].connected);
  const CapturedSet back = f.capture->capture();
  EXPECT_TRUE(back.complete) << back.reason;
}

TEST(RigCapture, StatusAndOtherCamerasDoNotWaitForAReconnect) {
  Fixture f;
  // cam1's reconnect attempt is stuck inside the camera (as Aravis's discovery and close can be
  // for seconds): status and sets of cam0 must not wait for it. Code that did would sit until
  // the stuck attempt is let go after 20 s, and then fail the last check.
  f.fakes[1]->set_plugged(false);
  std::thread retry;
  {
    test::StuckReconnect stuck(*f.fakes[1], std::chrono::seconds(20));
    retry = std::thread([&] { EXPECT_FALSE(f.capture->reconnect(1)); });
    // No ASSERT before the join below: the thread must not outlive the test.
    const bool held = stuck.attempt_held(std::chrono::seconds(5));
    EXPECT_TRUE(held);
    for (int k = 0; held && k < 5; ++k) {
      const auto status = f.capture->status();
      EXPECT_FALSE(status[1].connected);
      const CapturedSet set = f.capture->capture("cam0", TriggerPurpose::kPreview);
      EXPECT_TRUE(set.complete) << set.reason;
    }
    EXPECT_TRUE(stuck.still_held()) << "status or a set of cam0 waited for cam1's reconnect";
  }
  retry.join();
}

TEST(RigCapture, IntrinsicSetTriggersOnlyItsCamera) {
  Fixture f;
  const CapturedSet set = f.capture->capture("cam1");
  ASSERT_TRUE(set.complete) << set.reason;
  EXPECT_EQ(set.kind, SetKind::kIntrinsic);
  ASSERT_EQ(set.frames.size(), 1u);
  EXPECT_TRUE(test::same_pixels(set.frames[0].image, f.recorded[1][0]));
  EXPECT_EQ(f.fakes[0]->next_image_index(), 0u);
  EXPECT_EQ(f.fakes[1]->next_image_index(), 1u);
  EXPECT_FALSE(f.capture->capture("nope").complete);
}

TEST(RigCapture, HardwareAndActionModesFireFakeCamerasToo) {
  for (TriggerMode mode : {TriggerMode::kHardware, TriggerMode::kAction}) {
    Fixture f([mode](RigConfig& rig) { rig.trigger.mode = mode; });
    const CapturedSet set = f.capture->capture();
    ASSERT_TRUE(set.complete) << to_string(mode) << ": " << set.reason;
    EXPECT_EQ(f.fakes[0]->get_feature("TriggerSource"), mode == TriggerMode::kAction ? "Action1" : "Line1");
  }
}

TEST(FakeCamera, ReplaysASessionDirectoryInSetOrder) {
  ScratchDir dir("replay");
  Fixture f;
  SessionStore store((dir.path() / "session").string(), f.rig);
  std::vector<CapturedSet> stored;
  for (int k = 0; k < 3; ++k) {
    CapturedSet set = f.capture->capture(k == 1 ? "cam0" : "");  // set 2 has no cam1 frame
    ASSERT_TRUE(set.complete) << set.reason;
    store.commit(set);
    stored.push_back(std::move(set));
  }
  const auto sources = fake_camera_sources((dir.path() / "session").string(), "cam1");
  ASSERT_EQ(sources.size(), 2u);
  CameraConfig c = f.rig.cameras[1];
  c.device = (dir.path() / "session").string();
  FakeCamera replay(c);
  replay.open();
  replay.configure(f.rig.trigger);
  replay.start();
  for (int k : {0, 2, 0}) {
    // Previews show the frame the capture will take and do not move the replay on.
    for (int preview = 0; preview < 2; ++preview) {
      replay.trigger(TriggerPurpose::kPreview);
      std::optional<Frame> fr = replay.pop_frame(std::chrono::milliseconds(500));
      ASSERT_TRUE(fr);
      EXPECT_TRUE(test::same_pixels(fr->image, stored[k].frames[1].image)) << "preview before set " << k;
    }
    replay.trigger(TriggerPurpose::kCapture);
    std::optional<Frame> fr = replay.pop_frame(std::chrono::milliseconds(500));
    ASSERT_TRUE(fr);
    EXPECT_TRUE(test::same_pixels(fr->image, stored[k].frames[1].image));
  }
}

TEST(FakeCamera, EmptySourceIsAClearError) {
  ScratchDir dir("empty");
  CameraConfig c;
  c.name = "x";
  c.backend = Backend::kFake;
  c.device = dir.str();
  FakeCamera cam(c);
  try {
    cam.open();
    FAIL() << "opened an empty source";
  } catch (const CameraError& e) {
    EXPECT_EQ(e.camera(), "x");
    EXPECT_NE(std::string(e.what()).find(dir.str()), std::string::npos);
  }
}

}  // namespace
}  // namespace rigcal
