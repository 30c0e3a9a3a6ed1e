// The Aravis backend through the real GigE Vision stack: three Aravis emulators, each on its
// own loopback address, at the acA2500's 2592x2048, sending recorded photographs.

#include "rigcal/acquire/aravis_camera.h"

#include <gtest/gtest.h>

#include <fstream>

#include "rigcal/acquire/rig_capture.h"
#include "rigcal/acquire/session_store.h"
#include "rigcal/calib/formats/session.h"
#include "support/gv_emulator.h"
#include "support/test_rig.h"

namespace rigcal {
namespace {

constexpr int kW = 2592, kH = 2048, kCameras = 3;

class AravisEmulators : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!test::can_run_emulators()) GTEST_SKIP() << "needs root to add loopback addresses 127.0.0.11-13";
    for (int i = 0; i < kCameras; ++i) {
      const std::string address = "127.0.0." + std::to_string(11 + i);
      addresses_.push_back(std::make_unique<test::LoopbackAddress>(address));
      if (!addresses_.back()->usable()) GTEST_SKIP() << "cannot add " << address << " to lo";
      serials_.push_back("RIGCAL" + std::to_string(i));
      emulators_.push_back(std::make_unique<test::GvEmulator>(address, serials_.back(), kW, kH,
                                                              test::recorded_frames(3 * i, 3, kW, kH)));
      ASSERT_TRUE(emulators_.back()->running()) << "emulator on " << address;
    }
    rig_ = test::fake_rig("/unused", {"a", "b", "c"}, kW, kH);
    for (int i = 0; i < kCameras; ++i) {
      rig_.cameras[i].backend = Backend::kAravis;
      rig_.cameras[i].device = serials_[i];
    }
    rig_.trigger.timeout_ms = 10000;    // a loaded 2-core CI host moves 3 x 5 MB through loopback slowly
    rig_.trigger.max_spread_ms = 1000;  // loopback, one CPU core per 5 MB stream: not a sync test
  }

  std::vector<std::unique_ptr<test::LoopbackAddress>> addresses_;
  std::vector<std::unique_ptr<test::GvEmulator>> emulators_;
  std::vector<std::string> serials_;
  RigConfig rig_;
};

TEST_F(AravisEmulators, OpensBySerialAndProbesAceGigENames) {
  AravisCamera cam(rig_.cameras[1]);
  cam.open();
  EXPECT_EQ(cam.serial(), serials_[1]);
  EXPECT_EQ(cam.gige_address(), "127.0.0.12");
  EXPECT_EQ(cam.exposure_feature(), "ExposureTimeAbs");
  EXPECT_EQ(cam.gain_feature(), "GainRaw");
  cam.configure(rig_.trigger);
  EXPECT_EQ(cam.get_feature("TriggerSource"), "Software");
  EXPECT_EQ(cam.get_feature("Width"), std::to_string(kW));
  cam.set_feature("GainRaw", "3");
  EXPECT_EQ(cam.get_feature("GainRaw"), "3");
  EXPECT_THROW(cam.set_feature("NoSuchFeature", "1"), CameraError);
  cam.close();
  CameraConfig missing = rig_.cameras[0];
  missing.device = "NOSUCHSERIAL";
  AravisCamera absent(missing);
  EXPECT_THROW(absent.open(), CameraError);
}

TEST_F(AravisEmulators, SoftwareTriggeredSetsAreStoredByteIdentical) {
  test::ScratchDir dir("aravis");
  RigCapture capture(rig_);
  capture.open();
  SessionStore store((dir.path() / "s").string(), rig_);
  constexpr int kSets = 4;
  for (int k = 0; k < kSets; ++k) {
    const CapturedSet set = capture.capture();
    ASSERT_TRUE(set.complete) << "set " << k << ": " << set.reason;
    EXPECT_EQ(store.commit(set), k + 1);
  }
  for (int k = 0; k < kSets; ++k) {
    const std::string set_dir = (dir.path() / "s" / "sets" / set_dir_name(k + 1)).string();
    const SetRecord rec = load_set_record(set_dir);
    ASSERT_EQ(rec.frames.size(), std::size_t(kCameras));
    for (int c = 0; c < kCameras; ++c) {
      EXPECT_EQ(rec.frames[c].camera, rig_.cameras[c].name);
      EXPECT_EQ(rec.frames[c].serial, serials_[c]);
      EXPECT_EQ(rec.frames[c].status, "success");
      const cv::Mat stored = cv::imread(set_dir + "/" + rec.frames[c].file, cv::IMREAD_UNCHANGED);
      EXPECT_TRUE(test::same_pixels(stored, emulators_[c]->frame(k))) << "set " << k + 1 << " camera " << c;
    }
    // One id per trigger, including across the emulator's 16-bit wrap (it starts at 65000).
    if (k > 0) {
      const SetRecord prev = load_set_record((dir.path() / "s" / "sets" / set_dir_name(k)).string());
      EXPECT_EQ(rec.frames[0].frame_id, prev.frames[0].frame_id + 1);
    }
  }
  for (const CameraStatus& s : capture.status()) {
    EXPECT_EQ(s.counters.completed, std::uint64_t(kSets)) << s.name;
    EXPECT_EQ(s.counters.failed, 0u) << s.name;
  }
}

TEST_F(AravisEmulators, EmulatorStoppedMidCaptureIsReportedAndNoPartialSetStored) {
  test::ScratchDir dir("aravis-stop");
  RigCapture capture(rig_);
  capture.open();
  SessionStore store((dir.path() / "s").string(), rig_);
  const CapturedSet first = capture.capture();
  ASSERT_TRUE(first.complete) << first.reason;
  store.commit(first);

  emulators_[1]->stop();
  const CapturedSet lost = capture.capture();
  EXPECT_FALSE(lost.complete);
  ASSERT_FALSE(lost.problems.empty());
  for (const CameraProblem& p : lost.problems) EXPECT_EQ(p.camera, "b") << p.message;
  EXPECT_THROW(store.commit(lost), std::invalid_argument);
  EXPECT_EQ(list_set_ids((dir.path() / "s").string()), (std::vector<int>{1}));
}

TEST_F(AravisEmulators, ReconnectWhoseConfigurationFailsStaysDisconnectedUntilItStreams) {
  test::ScratchDir dir("aravis-refuse");
  RigCapture capture(rig_);
  capture.open();
  ASSERT_TRUE(capture.capture().complete);

  // Camera b comes back (power cycle) as a camera that refuses TriggerSource=Software, once.
  std::string xml = emulators_[1]->genicam_xml();
  const std::string entry = "<EnumEntry Name=\"Software\"";
  ASSERT_NE(xml.find(entry), std::string::npos);
  xml.replace(xml.find(entry), entry.size(), "<EnumEntry Name=\"Internal\"");
  const std::string refusing = (dir.path() / "refusing.xml").string();
  std::ofstream(refusing) << xml;
  const std::string address = addresses_[1]->address();
  emulators_[1].reset();  // one emulator per address: the old one must let go of the port first
  emulators_[1] = std::make_unique<test::GvEmulator>(address, serials_[1], kW, kH,
                                                     test::recorded_frames(3, 3, kW, kH), refusing);
  ASSERT_TRUE(emulators_[1]->running());
  EXPECT_FALSE(capture.reconnect(1));
  EXPECT_FALSE(capture.camera(1).connected()) << "announced back though it does not stream";
  EXPECT_FALSE(capture.status()[1].connected);
  EXPECT_NE(capture.status()[1].last_error.find("TriggerSource"), std::string::npos)
      << capture.status()[1].last_error;
  const CapturedSet refused = capture.capture();
  ASSERT_EQ(refused.problems.size(), 1u) << refused.reason;
  EXPECT_EQ(refused.problems[0].cause, RejectCause::kDisconnected);

  emulators_[1].reset();
  emulators_[1] =
      std::make_unique<test::GvEmulator>(address, serials_[1], kW, kH, test::recorded_frames(3, 3, kW, kH));
  ASSERT_TRUE(emulators_[1]->running());
  ASSERT_TRUE(capture.reconnect(1)) << capture.status()[1].last_error;
  EXPECT_TRUE(capture.camera(1).connected());
  const CapturedSet back = capture.capture();
  EXPECT_TRUE(back.complete) << back.reason;
}

TEST_F(AravisEmulators, HardwareTriggerThatNeverArrivesTimesOutPerCamera) {
  rig_.trigger.mode = TriggerMode::kHardware;
  rig_.trigger.line = "Line0";
  rig_.trigger.timeout_ms = 500;
  RigCapture capture(rig_);
  capture.open();
  EXPECT_EQ(capture.camera(0).get_feature("TriggerSource"), "Line0");
  const CapturedSet set = capture.capture();
  EXPECT_FALSE(set.complete);
  ASSERT_EQ(set.problems.size(), std::size_t(kCameras));
  for (int c = 0; c < kCameras; ++c) {
    EXPECT_EQ(set.problems[c].camera, rig_.cameras[c].name);
    EXPECT_EQ(set.problems[c].cause, RejectCause::kMissing);
  }
  EXPECT_NE(set.reason.find("no frame within 500 ms"), std::string::npos) << set.reason;
}

}  // namespace
}  // namespace rigcal
