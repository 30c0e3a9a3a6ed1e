// The Aravis backend through the real GigE Vision stack: three Aravis emulators, each on its
// own loopback address, at the acA2500's 2592x2048, sending recorded photographs.

#include "rigcal/acquire/aravis_camera.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <sstream>

#include "rigcal/acquire/rig_capture.h"
#include "rigcal/acquire/session_store.h"
#include "rigcal/calib/formats/session.h"
#include "support/gv_emulator.h"
#include "support/test_rig.h"

namespace rigcal {
namespace {

constexpr int kW = 2592, kH = 2048, kCameras = 3;

// Which way Aravis receives the stream here, for reading a failure: its AF_PACKET ring (32 MB,
// needs CAP_NET_RAW) or plain UDP sockets, whose buffer the kernel caps at rmem_max.
std::string stream_path() {
  std::ifstream status("/proc/self/status");
  std::string line;
  std::uint64_t effective = 0;
  while (std::getline(status, line))
    if (line.rfind("CapEff:", 0) == 0) effective = std::stoull(line.substr(7), nullptr, 16);
  constexpr int kCapNetRaw = 13;
  if (effective >> kCapNetRaw & 1) return "AF_PACKET ring";
  std::ifstream rmem("/proc/sys/net/core/rmem_max");
  std::string bytes = "?";
  rmem >> bytes;
  return "UDP sockets, net.core.rmem_max " + bytes;
}

class AravisEmulators : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!test::can_run_emulators()) GTEST_SKIP() << "needs root to add loopback addresses 127.0.0.11-13";
    // Aravis's own stream warnings to stderr, for a failing run's log (unless ARV_DEBUG asks for
    // more): a packet ring that could not be set up leaves a stream dead with no other trace. Its
    // device warnings are noise here.
    static const bool aravis_warnings =
        std::getenv("ARV_DEBUG") != nullptr || arv_debug_enable("stream:1,stream-thread:1");
    ASSERT_TRUE(aravis_warnings);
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
      // Jumbo frames, as a rig of 5 MP GigE cameras is set up: 650 packets a frame, not 3 800
      // at the 1400 bytes Aravis falls back to for an emulator (it cannot fire test packets). Each
      // packet the emulator blasts through loopback is one more a loaded host can drop.
      rig_.cameras[i].packet_size = 8192;
    }
    rig_.trigger.timeout_ms = 10000;    // a loaded 2-core CI host moves 3 x 5 MB through loopback slowly
    rig_.trigger.max_spread_ms = 1000;  // loopback, one CPU core per 5 MB stream: not a sync test
  }

  // Frames the emulator of camera `name` sent since it had sent `fill` (0 for no such camera).
  int sent_since(const std::string& name, const std::vector<int>& fill) const {
    const int c = rig_.camera_index(name);
    return c < 0 ? 0 : emulators_[std::size_t(c)]->frames_filled() - fill[std::size_t(c)];
  }

  // What a failed set needs for its reading: per camera, what its emulator sent for the trigger
  // and what its stream received since the capture opened.
  std::string annotate(RigCapture& capture, const CapturedSet& set, const std::vector<int>& fill) {
    std::ostringstream os;
    const std::vector<CameraStatus> status = capture.status();
    for (const CameraProblem& p : set.problems) {
      const int c = rig_.camera_index(p.camera);
      if (c < 0) continue;
      const CameraCounters& n = status[std::size_t(c)].counters;
      os << " [emulator of " << p.camera << " sent " << sent_since(p.camera, fill)
         << " frames; its stream: " << n.received_packets << " packets received, " << n.missing_packets
         << " missing, " << n.completed << " frames completed, " << n.failed << " failed]";
    }
    os << " [" << set.stale_frames << " stale frames; stream path: " << stream_path() << "]";
    return os.str();
  }

  // A set that must complete. The emulator has no packet resend (Aravis 0.8.26), so on a loaded
  // host a packet it sent can be lost for good and its frame with it; a real camera resends it.
  // So a camera whose emulator did send a frame for the trigger may be triggered again (three
  // times at most: a loaded host can lose frames for seconds); a camera whose emulator sent
  // nothing fails the set at once.
  struct EmulatedSet {
    CapturedSet set;
    std::vector<int> fill;  // per camera: the emulator's frame index this trigger sent
    int retriggers = 0;     // triggers whose sent frame was lost
  };
  EmulatedSet capture_complete(RigCapture& capture) {
    EmulatedSet out;
    for (int attempt = 1;; ++attempt) {
      out.fill.clear();
      for (const auto& e : emulators_) out.fill.push_back(e->frames_filled());
      out.set = capture.capture();
      if (out.set.complete) return out;
      bool lost_in_transit = attempt < 4;
      for (const CameraProblem& p : out.set.problems)
        lost_in_transit = lost_in_transit && sent_since(p.camera, out.fill) > 0 &&
                          (p.cause == RejectCause::kMissing || p.cause == RejectCause::kBadStatus);
      out.set.reason += annotate(capture, out.set, out.fill);
      if (!lost_in_transit) return out;
      ++out.retriggers;
      std::fprintf(stderr, "attempt %d lost a frame the emulator sent (%s); triggering again\n", attempt,
                   out.set.reason.c_str());
    }
  }

  std::vector<std::unique_ptr<test::LoopbackAddress>> addresses_;
  std::vector<std::unique_ptr<test::GvEmulator>> emulators_;
  std::vector<std::string> serials_;
  RigConfig rig_;
};

TEST_F(AravisEmulators, OpensBySerialAndProbesAceGigENames) {
  CameraConfig negotiated = rig_.cameras[0];
  negotiated.packet_size = 0;
  AravisCamera automatic(negotiated);
  automatic.open();
  automatic.configure(rig_.trigger);
  const int packet = std::stoi(automatic.get_feature("GevSCPSPacketSize"));
  EXPECT_GT(packet, 0);
  EXPECT_LE(packet, 1500) << "the emulator fires no test packets: a size that fits the standard MTU";
  automatic.close();
  AravisCamera cam(rig_.cameras[1]);
  cam.open();
  EXPECT_EQ(cam.serial(), serials_[1]);
  EXPECT_EQ(cam.gige_address(), "127.0.0.12");
  EXPECT_EQ(cam.exposure_feature(), "ExposureTimeAbs");
  EXPECT_EQ(cam.gain_feature(), "GainRaw");
  cam.configure(rig_.trigger);
  EXPECT_EQ(cam.get_feature("TriggerSource"), "Software");
  EXPECT_EQ(cam.get_feature("GevSCPSPacketSize"), "8192");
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
  std::vector<std::vector<int>> fills;
  int retriggers = 0;
  for (int k = 0; k < kSets; ++k) {
    const EmulatedSet sent = capture_complete(capture);
    ASSERT_TRUE(sent.set.complete) << "set " << k << ": " << sent.set.reason;
    EXPECT_EQ(store.commit(sent.set), k + 1);
    fills.push_back(sent.fill);
    retriggers += sent.retriggers;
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
      EXPECT_TRUE(test::same_pixels(stored, emulators_[c]->frame(fills[k][c])))
          << "set " << k + 1 << " camera " << c;
    }
    // One id per frame sent, including across the emulator's 16-bit wrap (it starts at 65000).
    if (k > 0) {
      const SetRecord prev = load_set_record((dir.path() / "s" / "sets" / set_dir_name(k)).string());
      EXPECT_EQ(rec.frames[0].frame_id,
                prev.frames[0].frame_id + std::uint64_t(fills[k][0] - fills[k - 1][0]));
    }
  }
  for (const CameraStatus& s : capture.status()) {  // every trigger sent a frame to every camera
    EXPECT_GE(s.counters.completed, std::uint64_t(kSets)) << s.name;
    EXPECT_LE(s.counters.completed + s.counters.failed, std::uint64_t(kSets + retriggers)) << s.name;
  }
}

TEST_F(AravisEmulators, EmulatorStoppedMidCaptureIsReportedAndNoPartialSetStored) {
  test::ScratchDir dir("aravis-stop");
  RigCapture capture(rig_);
  capture.open();
  SessionStore store((dir.path() / "s").string(), rig_);
  const CapturedSet first = capture_complete(capture).set;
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
  const CapturedSet first = capture_complete(capture).set;
  ASSERT_TRUE(first.complete) << first.reason;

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
  const CapturedSet back = capture_complete(capture).set;
  EXPECT_TRUE(back.complete) << back.reason;
}

// A frame that loses packets on the way (the emulator drops them; Aravis asks for them again and
// nothing comes): the set is refused, nothing is stored, and the next trigger's frame is stored,
// not the broken one.
TEST_F(AravisEmulators, FrameThatLostPacketsIsRefusedAsIncompleteAndTheNextTriggerIsStored) {
  rig_.trigger.timeout_ms = 4000;
  test::ScratchDir dir("aravis-loss");
  RigCapture capture(rig_);
  capture.open();
  SessionStore store((dir.path() / "s").string(), rig_);
  const CapturedSet first = capture_complete(capture).set;
  ASSERT_TRUE(first.complete) << first.reason;
  EXPECT_EQ(store.commit(first), 1);

  emulators_[2]->set_lost_packet_ratio(0.01);  // ~39 of the frame's 3 900 packets
  const int sent_before = emulators_[2]->frames_filled();
  const CapturedSet lossy = capture.capture();
  emulators_[2]->set_lost_packet_ratio(0);
  EXPECT_EQ(emulators_[2]->frames_filled(), sent_before + 1) << "the emulator sent the frame";
  EXPECT_FALSE(lossy.complete);
  ASSERT_EQ(lossy.problems.size(), 1u) << lossy.reason;
  EXPECT_EQ(lossy.problems[0].camera, "c");
  // Aravis closes the frame half the timeout after its last packet, before the deadline, and the
  // set says it is incomplete, also when the leader was lost (the reader dates the frame then).
  // When only the leader came before a lost packet (1 % here), Aravis 0.8.26 keeps the frame open
  // until the next one: then the set finds no frame, and says that packets did arrive.
  const RejectCause cause = lossy.problems[0].cause;
  EXPECT_TRUE(cause == RejectCause::kBadStatus || cause == RejectCause::kMissing) << lossy.reason;
  if (cause == RejectCause::kBadStatus) {
    EXPECT_NE(lossy.reason.find("incomplete"), std::string::npos) << lossy.reason;
  } else {
    EXPECT_NE(lossy.reason.find("stream packets arrived, none of them completing a frame"), std::string::npos)
        << lossy.reason;
  }
  EXPECT_THROW(store.commit(lossy), std::invalid_argument);

  const EmulatedSet next = capture_complete(capture);
  ASSERT_TRUE(next.set.complete) << next.set.reason;
  EXPECT_EQ(next.fill[2], sent_before + 1) << "a frame after the broken one";
  const int id = store.commit(next.set);
  EXPECT_EQ(list_set_ids((dir.path() / "s").string()), (std::vector<int>{1, 2}));
  const std::string set_dir = (dir.path() / "s" / "sets" / set_dir_name(id)).string();
  const SetRecord rec = load_set_record(set_dir);
  const cv::Mat stored = cv::imread(set_dir + "/" + rec.frames[2].file, cv::IMREAD_UNCHANGED);
  EXPECT_TRUE(test::same_pixels(stored, emulators_[2]->frame(next.fill[2])));
  EXPECT_GT(capture.status()[2].counters.missing_packets, 0u);
  EXPECT_EQ(capture.status()[2].counters.failed, 1u);
}

// A camera that answers on its control channel but whose stream never arrives (every packet
// dropped on the way): the set names it and says that no packet came, and the next trigger, once
// the stream flows again, is stored.
TEST_F(AravisEmulators, CameraThatAnswersButSendsNothingIsNamedAndNoPacketIsReported) {
  rig_.trigger.timeout_ms = 3000;
  test::ScratchDir dir("aravis-silent");
  RigCapture capture(rig_);
  capture.open();
  SessionStore store((dir.path() / "s").string(), rig_);

  emulators_[0]->set_lost_packet_ratio(1);
  const int sent_before = emulators_[0]->frames_filled();
  const CapturedSet silent = capture.capture();
  emulators_[0]->set_lost_packet_ratio(0);
  EXPECT_EQ(emulators_[0]->frames_filled(), sent_before + 1) << "the emulator answered the trigger";
  EXPECT_TRUE(capture.camera(0).connected());
  ASSERT_EQ(silent.problems.size(), 1u) << silent.reason;
  EXPECT_EQ(silent.problems[0].camera, "a");
  EXPECT_EQ(silent.problems[0].cause, RejectCause::kMissing);
  EXPECT_NE(
      silent.reason.find("no frame within 3000 ms of the trigger (no stream packet arrived from the camera)"),
      std::string::npos)
      << silent.reason;
  EXPECT_THROW(store.commit(silent), std::invalid_argument);

  const EmulatedSet next = capture_complete(capture);
  ASSERT_TRUE(next.set.complete) << next.set.reason;
  const int id = store.commit(next.set);
  const std::string set_dir = (dir.path() / "s" / "sets" / set_dir_name(id)).string();
  const cv::Mat stored =
      cv::imread(set_dir + "/" + load_set_record(set_dir).frames[0].file, cv::IMREAD_UNCHANGED);
  EXPECT_TRUE(test::same_pixels(stored, emulators_[0]->frame(next.fill[0])));
  EXPECT_GT(capture.status()[0].counters.received_packets, 0u);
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
  EXPECT_NE(
      set.reason.find("no frame within 500 ms of the trigger (no stream packet arrived from the camera)"),
      std::string::npos)
      << set.reason;
}

}  // namespace
}  // namespace rigcal
