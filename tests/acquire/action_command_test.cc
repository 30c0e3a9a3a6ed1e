// GVCP ACTION_CMD: the bytes on the wire (GigE Vision 2.0 spec, section 16.1, table 16-1 and
// 16-2) and delivery to a UDP listener on loopback that parses them.

#include "rigcal/acquire/action_command.h"

#include "rigcal/acquire/rig_capture.h"
#include "support/test_rig.h"

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

namespace rigcal {
namespace {

TEST(ActionCommand, WireFormatMatchesTheSpecification) {
  ActionCommand cmd;
  cmd.device_key = 0x12345678;
  cmd.group_key = 0x00000001;
  cmd.group_mask = 0xffffffff;
  cmd.request_id = 0x0102;
  cmd.acknowledge = true;
  const std::vector<std::uint8_t> expected = {
      0x42, 0x01, 0x01, 0x00, 0x00, 0x0c, 0x01, 0x02,  // key, flags (ack), ACTION_CMD, length 12, req id
      0x12, 0x34, 0x56, 0x78,                          // device key
      0x00, 0x00, 0x00, 0x01,                          // group key
      0xff, 0xff, 0xff, 0xff};                         // group mask
  EXPECT_EQ(encode_action_command(cmd), expected);

  cmd.acknowledge = false;
  cmd.action_time_ns = 0x0000000a00000001ULL;
  const std::vector<std::uint8_t> scheduled = encode_action_command(cmd);
  ASSERT_EQ(scheduled.size(), 28u);
  EXPECT_EQ(scheduled[1], 0x80);  // scheduled action flag
  EXPECT_EQ(scheduled[5], 20);    // payload grows by the 64-bit action time
  EXPECT_EQ(std::vector<std::uint8_t>(scheduled.begin() + 20, scheduled.end()),
            (std::vector<std::uint8_t>{0, 0, 0, 0x0a, 0, 0, 0, 1}));
}

TEST(ActionCommand, DecodeRejectsOtherPackets) {
  ActionCommand cmd{1, 2, 3, std::nullopt, false, 7};
  std::vector<std::uint8_t> p = encode_action_command(cmd);
  ASSERT_TRUE(decode_action_command(p.data(), p.size()));
  p[3] = 0x80;  // READREG_CMD
  EXPECT_FALSE(decode_action_command(p.data(), p.size()));
  p[3] = 0x00;
  EXPECT_FALSE(decode_action_command(p.data(), p.size() - 1));
  p[0] = 0x43;
  EXPECT_FALSE(decode_action_command(p.data(), p.size()));
}

// A stand-in camera: a UDP socket on loopback that parses what arrives.
class Listener {
 public:
  explicit Listener(std::uint16_t port = 0) {
    fd_ = socket(AF_INET, SOCK_DGRAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    a.sin_port = htons(port);
    bound_ = bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
    socklen_t len = sizeof a;
    getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &len);
    port_ = ntohs(a.sin_port);
  }
  ~Listener() { close(fd_); }
  bool bound() const { return bound_; }
  std::uint16_t port() const { return port_; }
  std::optional<ActionCommand> receive(int timeout_ms = 2000) {
    pollfd p{fd_, POLLIN, 0};
    if (poll(&p, 1, timeout_ms) != 1) return std::nullopt;
    std::uint8_t buf[1500];
    const ssize_t n = recv(fd_, buf, sizeof buf, 0);
    if (n <= 0) return std::nullopt;
    return decode_action_command(buf, static_cast<std::size_t>(n));
  }

 private:
  int fd_ = -1;
  bool bound_ = false;
  std::uint16_t port_ = 0;
};

TEST(ActionSender, DeliversParsablePacketsWithIncreasingRequestIds) {
  Listener camera;
  ASSERT_TRUE(camera.bound());
  ActionSender sender(camera.port());
  ActionCommand cmd;
  cmd.device_key = 0xcafe0001;
  cmd.group_key = 7;
  cmd.group_mask = 0x3;
  sender.send(cmd, {"127.0.0.1"});
  sender.send(cmd, {"127.0.0.1"});
  const auto first = camera.receive();
  const auto second = camera.receive();
  ASSERT_TRUE(first);
  ASSERT_TRUE(second);
  EXPECT_EQ(first->device_key, 0xcafe0001u);
  EXPECT_EQ(first->group_key, 7u);
  EXPECT_EQ(first->group_mask, 3u);
  EXPECT_FALSE(first->action_time_ns);
  EXPECT_NE(first->request_id, 0);
  EXPECT_EQ(second->request_id, first->request_id + 1);
  EXPECT_THROW(sender.send(cmd, {"not-an-address"}), std::system_error);
}

// A GigE camera that honours action commands the way the standard says: it fires when the
// device key and group key equal its own and the group masks share a bit.
class ActionCamera : public Camera {
 public:
  ActionCamera(CameraConfig c, std::uint32_t own_mask)
      : Camera(std::move(c)), listener_(kGvcpPort), mask_(own_mask) {}
  bool bound() const { return listener_.bound(); }
  void open() override { open_ = true; }
  void close() override { open_ = false; }
  bool is_open() const override { return open_; }
  bool connected() const override { return open_; }
  bool reconnect() override { return open_ = true; }
  std::uint64_t generation() const override { return 1; }
  std::string serial() const override { return "action-" + name(); }
  std::string model() const override { return "test"; }
  std::string gige_address() const override { return "127.0.0.1"; }
  void configure(const TriggerConfig& t) override {
    keys_ = t;
    source_ = t.mode == TriggerMode::kAction ? "Action1" : "?";
  }
  void set_feature(const std::string&, const std::string&) override {}
  std::string get_feature(const std::string&) override { return source_; }
  void start() override {}
  void stop() override {}
  void trigger(TriggerPurpose) override { ++software_triggers; }
  std::optional<Frame> pop_frame(std::chrono::milliseconds timeout) override {
    const auto cmd = listener_.receive(static_cast<int>(timeout.count()));
    if (!cmd || cmd->device_key != keys_.action_device_key || cmd->group_key != keys_.action_group_key ||
        (cmd->group_mask & mask_) == 0)
      return std::nullopt;
    Frame f;
    f.camera = name();
    f.serial = serial();
    f.frame_id = ++frames_;
    f.system_timestamp_ns = host_time_ns();
    f.image = test::noise_image(8, 8, static_cast<int>(frames_));
    return f;
  }
  int drain() override { return 0; }
  CameraCounters counters() const override { return {}; }
  std::string last_error() const override { return {}; }
  int software_triggers = 0;

 private:
  Listener listener_;
  std::uint32_t mask_;
  TriggerConfig keys_;
  std::string source_;
  bool open_ = false;
  std::uint64_t frames_ = 0;
};

TEST(RigCapture, ActionModeFiresGigECamerasWithOneActionCommand) {
  RigConfig rig = test::fake_rig("/nonexistent", {"gige"}, 8, 8);
  rig.cameras[0].backend = Backend::kAravis;
  rig.trigger.mode = TriggerMode::kAction;
  rig.trigger.action_device_key = 0x0badcafe;
  rig.trigger.action_group_key = 42;
  rig.trigger.action_group_mask = 0x4;
  auto cam = std::make_unique<ActionCamera>(rig.cameras[0], 0x6);
  if (!cam->bound()) GTEST_SKIP() << "UDP port 3956 on 127.0.0.1 is taken";
  ActionCamera* raw = cam.get();
  std::vector<std::unique_ptr<Camera>> cams;
  cams.push_back(std::move(cam));
  RigCapture capture(rig, std::move(cams));
  capture.open();
  EXPECT_EQ(raw->get_feature("TriggerSource"), "Action1");
  for (int k = 0; k < 3; ++k) {
    const CapturedSet set = capture.capture();
    ASSERT_TRUE(set.complete) << set.reason;
    EXPECT_EQ(set.frames[0].frame_id, std::uint64_t(k + 1));
  }
  EXPECT_EQ(raw->software_triggers, 0);
}

}  // namespace
}  // namespace rigcal
