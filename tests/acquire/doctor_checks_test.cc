// rigcal-doctor's rules, each from recorded inputs: sysfs/procfs trees under
// tests/acquire/data/doctor/ (untuned: a host before setup — a Basler camera in a USB2 port,
// usbfs at the kernel's 16 MB, the camera NIC at MTU 1500, receive buffers at the kernel's
// 212992, strict reverse-path filtering; tuned: the same host after docs/acquisition.md's setup)
// and plain facts as the collectors would report them.

#include "rigcal/acquire/doctor_checks.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/mount.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>

#include "rigcal/acquire/doctor.h"
#include "rigcal/acquire/host_probe.h"
#include "rigcal/acquire/network_probe.h"
#include "rigcal/acquire/usb_probe.h"
#include "support/test_rig.h"

namespace rigcal {
namespace {

using ::testing::HasSubstr;

const std::string kData = std::string(RIGCAL_SOURCE_DIR) + "/tests/acquire/data/doctor/";
const std::string kUntunedSys = kData + "untuned/sys";
const std::string kUntunedProc = kData + "untuned/proc";
const std::string kTunedSys = kData + "tuned/sys";
const std::string kTunedProc = kData + "tuned/proc";

constexpr int kW = 2592, kH = 2048;  // acA2500
constexpr std::uint64_t kFrame = std::uint64_t(kW) * kH;

const Check& find(const std::vector<Check>& checks, const std::string& name) {
  for (const auto& c : checks) {
    if (c.name == name) return c;
  }
  static const Check none{CheckLevel::kOk, "", "", "(missing)", "", ""};
  ADD_FAILURE() << "no check " << name;
  return none;
}

UserFacts operator_user() {
  UserFacts u;
  u.name = "alice";
  return u;
}

CameraConfig acA2500(const std::string& name, const std::string& serial,
                     const std::string& format = "Mono8") {
  CameraConfig c;
  c.name = name;
  c.device = serial;
  c.width = kW;
  c.height = kH;
  c.pixel_format = format;
  return c;
}

// ---- USB ------------------------------------------------------------------------------------

TEST(UsbRecordedTree, ListsTheVendorsDevicesNotInterfacesNorOtherVendors) {
  const std::vector<UsbDevice> devices = usb_devices_from_sysfs(kUntunedSys);
  ASSERT_EQ(devices.size(), 2u);
  EXPECT_EQ(devices[0].port_path, "2-1.3");
  EXPECT_EQ(devices[0].serial, "22000001");
  EXPECT_EQ(devices[0].product, "acA2500-60uc");
  EXPECT_EQ(devices[0].speed, UsbSpeed::kHigh);
  EXPECT_EQ(devices[0].bus, 2);
  EXPECT_EQ(devices[0].address, 5);
  EXPECT_EQ(devices[1].port_path, "4-2");
  EXPECT_EQ(devices[1].speed, UsbSpeed::kSuper);
  EXPECT_FALSE(devices[0].can_open);
}

TEST(UsbSpeedRule, HighSpeedBaslerIsAnErrorNamingThePort) {
  const std::vector<UsbDevice> devices = usb_devices_from_sysfs(kUntunedSys);
  ASSERT_EQ(devices.size(), 2u);
  const Check high = find(check_usb_device(devices[0], operator_user(), true), "speed");
  EXPECT_EQ(high.level, CheckLevel::kError);
  EXPECT_THAT(high.message, HasSubstr("port 2-1.3"));
  EXPECT_THAT(high.message, HasSubstr("HighSpeed"));
  EXPECT_THAT(high.fix, HasSubstr("USB3"));
  EXPECT_EQ(find(check_usb_device(devices[1], operator_user(), true), "speed").level, CheckLevel::kOk);
  // The same camera after moving it to a USB3 port (tuned tree).
  const std::vector<UsbDevice> moved = usb_devices_from_sysfs(kTunedSys);
  ASSERT_EQ(moved.size(), 1u);
  EXPECT_EQ(find(check_usb_device(moved[0], operator_user(), true), "speed").level, CheckLevel::kOk);
}

TEST(UsbSpeedRule, SysfsSpeedsMapToTheirNames) {
  EXPECT_EQ(usb_speed_from_mbps("1.5"), UsbSpeed::kLow);
  EXPECT_EQ(usb_speed_from_mbps("12"), UsbSpeed::kFull);
  EXPECT_EQ(usb_speed_from_mbps("480"), UsbSpeed::kHigh);
  EXPECT_EQ(usb_speed_from_mbps("5000"), UsbSpeed::kSuper);
  EXPECT_EQ(usb_speed_from_mbps("10000"), UsbSpeed::kSuperPlus);
  EXPECT_EQ(usb_speed_from_mbps("fast"), UsbSpeed::kUnknown);
}

TEST(UsbPermissionRule, ADeviceWithoutPermissionNamesTheRuleOrTheGroup) {
  UsbDevice d = usb_devices_from_sysfs(kTunedSys).at(0);
  d.can_open = false;
  d.open_error = "LIBUSB_ERROR_ACCESS";
  d.devnode = "/dev/bus/usb/002/007";
  d.devnode_group = "root";
  d.devnode_mode = 0664;
  UserFacts user = operator_user();

  // No rule installed: install it.
  Check c = find(check_usb_device(d, user, false), "permission");
  EXPECT_EQ(c.level, CheckLevel::kError);
  EXPECT_THAT(c.message, HasSubstr("/dev/bus/usb/002/007"));
  EXPECT_THAT(c.message, HasSubstr("group root"));
  EXPECT_THAT(c.message, HasSubstr("LIBUSB_ERROR_ACCESS"));
  EXPECT_THAT(c.fix, HasSubstr(kUdevRuleName));
  // Installed but the device node predates it: apply it.
  c = find(check_usb_device(d, user, true), "permission");
  EXPECT_THAT(c.fix, HasSubstr("udevadm trigger"));
  // Applied (group rigcal), the user is not a member: add them.
  d.devnode_group = "rigcal";
  d.devnode_mode = 0660;
  c = find(check_usb_device(d, user, true), "permission");
  EXPECT_THAT(c.fix, HasSubstr("usermod -aG rigcal alice"));
  // A member since the last login only.
  user.listed_in_rigcal_group = true;
  c = find(check_usb_device(d, user, true), "permission");
  EXPECT_THAT(c.fix, HasSubstr("log in again"));
  // Opened.
  d.can_open = true;
  EXPECT_EQ(find(check_usb_device(d, user, true), "permission").level, CheckLevel::kOk);
}

TEST(UsbfsRule, SixteenMegabytesAreTooFewForFourCameras) {
  const std::optional<long> recorded = read_usbfs_memory_mb(kUntunedSys);
  ASSERT_EQ(recorded, 16);
  std::vector<UsbStreamNeed> needs;
  for (int i = 0; i < 4; ++i) needs.push_back({"cam" + std::to_string(i + 1), kFrame, 8});
  // 4 cameras x 8 buffers x 5308416 bytes, in MiB, rounded up.
  const long need = static_cast<long>(std::ceil(4.0 * 8 * kFrame / (1024.0 * 1024.0)));
  ASSERT_EQ(need, 162);
  const Check c = check_usbfs_memory(recorded, needs);
  EXPECT_EQ(c.level, CheckLevel::kError);
  EXPECT_THAT(c.message, HasSubstr("16 < 162"));
  EXPECT_THAT(c.message, HasSubstr("LIBUSB_ERROR_NO_MEM"));
  EXPECT_THAT(c.fix, HasSubstr("usbcore.usbfs_memory_mb=1000"));

  EXPECT_EQ(check_usbfs_memory(read_usbfs_memory_mb(kTunedSys), needs).level, CheckLevel::kOk);
  EXPECT_EQ(check_usbfs_memory(0, needs).level, CheckLevel::kOk);  // 0: no limit
  // One camera fits in 16 MB only with fewer buffers: 8 x 5.06 MiB = 41 MiB does not.
  EXPECT_EQ(check_usbfs_memory(16, {{"cam1", kFrame, 8}}).level, CheckLevel::kError);
  EXPECT_EQ(check_usbfs_memory(16, {{"cam1", kFrame, 2}}).level, CheckLevel::kOk);
  EXPECT_EQ(check_usbfs_memory(16, {}).level, CheckLevel::kOk);  // no USB camera
}

TEST(UsbfsRule, TwoByteFormatsNeedTwiceTheMemory) {
  EXPECT_EQ(stored_frame_bytes(acA2500("a", "1", "Mono12")), 2 * kFrame);
  EXPECT_EQ(stored_frame_bytes(acA2500("a", "1", "BayerRG8")), kFrame);
  const Check c = check_usbfs_memory(100, {{"a", 2 * kFrame, 8}, {"b", 2 * kFrame, 8}});
  EXPECT_EQ(c.level, CheckLevel::kError);
  EXPECT_THAT(c.message, HasSubstr("< 162"));
}

// ---- GigE -----------------------------------------------------------------------------------

NetInterface recorded_interface(const std::string& name, const std::string& sys, const std::string& proc,
                                const std::string& address, int prefix) {
  NetInterface i;
  i.name = name;
  i.addresses.push_back({parse_ipv4(address)->value, prefix});
  read_interface_settings(i, sys, proc);
  return i;
}

TEST(GigeRecordedTree, ReadsMtuSpeedAndEffectiveRpFilter) {
  const NetInterface untuned = recorded_interface("eth1", kUntunedSys, kUntunedProc, "192.168.10.1", 24);
  EXPECT_EQ(untuned.mtu, 1500);
  EXPECT_EQ(untuned.speed_mbps, 1000);
  EXPECT_EQ(untuned.rp_filter, 1);  // max(all 0, eth1 1)
  EXPECT_FALSE(untuned.loopback);
  const NetInterface tuned = recorded_interface("eth1", kTunedSys, kTunedProc, "192.168.10.1", 24);
  EXPECT_EQ(tuned.mtu, 9000);
  EXPECT_EQ(tuned.rp_filter, 2);  // max(all 2, eth1 0)
  const NetInterface lo = recorded_interface("lo", kUntunedSys, kUntunedProc, "127.0.0.1", 8);
  EXPECT_TRUE(lo.loopback);
  EXPECT_FALSE(lo.speed_mbps.has_value());
  const NetSysctls s = read_net_sysctls(kUntunedProc);
  EXPECT_EQ(s.rmem_max, 212992);
  EXPECT_EQ(s.rmem_default, 212992);
  EXPECT_EQ(read_net_sysctls(kTunedProc).rmem_max, 33554432);
}

TEST(GigeInterfaceRule, Mtu1500IsAWarningWithThePacketSizeAndTheFix) {
  const NetInterface eth1 = recorded_interface("eth1", kUntunedSys, kUntunedProc, "192.168.10.1", 24);
  const std::vector<GigeCamera> cams = {{"cam1", "1", "192.168.10.11", kFrame}};
  const Check mtu = find(check_gige_interface(eth1, {eth1}, read_net_sysctls(kUntunedProc), cams), "mtu");
  EXPECT_EQ(mtu.level, CheckLevel::kWarning);
  EXPECT_THAT(mtu.message, HasSubstr("MTU 1500"));
  EXPECT_THAT(mtu.message, HasSubstr("1500 bytes (1464 of pixels)"));
  EXPECT_THAT(mtu.message, HasSubstr("cam1"));
  EXPECT_THAT(mtu.fix, HasSubstr("ip link set dev eth1 mtu 9000"));
  const NetInterface jumbo = recorded_interface("eth1", kTunedSys, kTunedProc, "192.168.10.1", 24);
  const Check ok = find(check_gige_interface(jumbo, {jumbo}, read_net_sysctls(kTunedProc), cams), "mtu");
  EXPECT_EQ(ok.level, CheckLevel::kOk);
  EXPECT_THAT(ok.message, HasSubstr("9000 bytes (8964 of pixels)"));
}

TEST(GigeInterfaceRule, KernelDefaultReceiveBufferIsBelowOneFrame) {
  const NetInterface eth1 = recorded_interface("eth1", kUntunedSys, kUntunedProc, "192.168.10.1", 24);
  const std::vector<GigeCamera> cams = {{"cam1", "1", "192.168.10.11", kFrame}};
  const Check c =
      find(check_gige_interface(eth1, {eth1}, read_net_sysctls(kUntunedProc), cams), "receive_buffer");
  EXPECT_EQ(c.level, CheckLevel::kWarning);
  EXPECT_THAT(c.message, HasSubstr("rmem_max 212992"));
  EXPECT_THAT(c.message, HasSubstr("5.1 MiB"));
  EXPECT_THAT(c.fix, HasSubstr("60-rigcal-gige.conf"));
  EXPECT_EQ(
      find(check_gige_interface(eth1, {eth1}, read_net_sysctls(kTunedProc), cams), "receive_buffer").level,
      CheckLevel::kOk);
  // A small frame fits even the default.
  const std::vector<GigeCamera> small = {{"cam1", "1", "192.168.10.11", 320 * 240}};
  EXPECT_EQ(
      find(check_gige_interface(eth1, {eth1}, read_net_sysctls(kUntunedProc), small), "receive_buffer").level,
      CheckLevel::kOk);
}

TEST(GigeInterfaceRule, StrictRpFilterWarnsWhenAnotherInterfaceSharesTheSubnet) {
  const NetInterface eth1 = recorded_interface("eth1", kUntunedSys, kUntunedProc, "192.168.10.1", 24);
  const std::vector<GigeCamera> cams = {{"cam1", "1", "192.168.10.11", kFrame}};
  const NetSysctls s = read_net_sysctls(kTunedProc);
  // Alone on the cameras' subnet, strict filtering passes their packets.
  const Check alone = find(check_gige_interface(eth1, {eth1}, s, cams), "rp_filter");
  EXPECT_EQ(alone.level, CheckLevel::kOk);
  EXPECT_THAT(alone.message, HasSubstr("strict"));
  // A second NIC on the same subnet: the route prefers one, packets arriving on the other are dropped.
  NetInterface eth2;
  eth2.name = "eth2";
  eth2.addresses = {{parse_ipv4("192.168.10.2")->value, 24}};
  const Check rp = find(check_gige_interface(eth1, {eth1, eth2}, s, cams), "rp_filter");
  EXPECT_EQ(rp.level, CheckLevel::kWarning);
  EXPECT_THAT(rp.message, HasSubstr("also on eth2"));
  EXPECT_THAT(rp.fix, HasSubstr("net.ipv4.conf.eth1.rp_filter=2"));
  // Loose filtering (the tuned tree: all 2) passes them either way.
  const NetInterface tuned = recorded_interface("eth1", kTunedSys, kTunedProc, "192.168.10.1", 24);
  EXPECT_EQ(find(check_gige_interface(tuned, {tuned, eth2}, s, cams), "rp_filter").level, CheckLevel::kOk);
}

TEST(GigeInterfaceRule, SlowLinksAreErrors) {
  NetInterface eth1 = recorded_interface("eth1", kUntunedSys, kUntunedProc, "192.168.10.1", 24);
  const std::vector<GigeCamera> cams = {{"cam1", "1", "192.168.10.11", kFrame}};
  const NetSysctls s = read_net_sysctls(kTunedProc);
  EXPECT_EQ(find(check_gige_interface(eth1, {eth1}, s, cams), "link_speed").level, CheckLevel::kOk);
  eth1.speed_mbps = 100;
  const Check slow = find(check_gige_interface(eth1, {eth1}, s, cams), "link_speed");
  EXPECT_EQ(slow.level, CheckLevel::kError);
  EXPECT_THAT(slow.message, HasSubstr("100 Mb/s"));
}

TEST(GigeCameraRule, ACameraOnAnotherSubnetIsAnError) {
  const std::vector<NetInterface> host = {
      recorded_interface("eth1", kTunedSys, kTunedProc, "192.168.10.1", 24)};
  const GigeCamera stray{"cam2", "22", "192.168.11.20", kFrame};
  const Check c = find(check_gige_camera(stray, host, {stray}), "subnet");
  EXPECT_EQ(c.level, CheckLevel::kError);
  EXPECT_THAT(c.message, HasSubstr("192.168.11.20"));
  EXPECT_THAT(c.message, HasSubstr("eth1 192.168.10.1/24"));
  const GigeCamera good{"cam1", "11", "192.168.10.20", kFrame};
  const Check ok = find(check_gige_camera(good, host, {good}), "subnet");
  EXPECT_EQ(ok.level, CheckLevel::kOk);
  EXPECT_THAT(ok.message, HasSubstr("via eth1"));
}

TEST(GigeCameraRule, TheLongestPrefixPicksTheInterface) {
  NetInterface wide, narrow;
  wide.name = "eth0";
  wide.addresses = {{parse_ipv4("10.0.0.1")->value, 8}};
  narrow.name = "eth1";
  narrow.addresses = {{parse_ipv4("10.1.2.1")->value, 24}};
  const std::vector<NetInterface> host = {wide, narrow};
  EXPECT_EQ(interface_for(host, parse_ipv4("10.1.2.7")->value)->name, "eth1");
  EXPECT_EQ(interface_for(host, parse_ipv4("10.9.9.9")->value)->name, "eth0");
  EXPECT_EQ(interface_for(host, parse_ipv4("11.0.0.1")->value), nullptr);
  EXPECT_FALSE(parse_ipv4("10.1.2"));
  EXPECT_FALSE(parse_ipv4("256.1.1.1"));
  EXPECT_FALSE(parse_ipv4("10.1.2.3x"));
  EXPECT_EQ(to_string(*parse_ipv4("192.168.10.11")), "192.168.10.11");
}

TEST(GigeCameraRule, TwoDevicesOrTheHostOnOneAddressConflict) {
  NetInterface eth1;
  eth1.name = "eth1";
  eth1.addresses = {{parse_ipv4("192.168.10.1")->value, 24}};
  const GigeCamera a{"cam1", "11", "192.168.10.20", kFrame};
  const GigeCamera b{"Basler-22", "22", "192.168.10.20", 0};
  Check c = find(check_gige_camera(a, {eth1}, {a, b}), "ip_conflict");
  EXPECT_EQ(c.level, CheckLevel::kError);
  EXPECT_THAT(c.message, HasSubstr("Basler-22"));
  EXPECT_EQ(find(check_gige_camera(a, {eth1}, {a}), "ip_conflict").level, CheckLevel::kOk);
  const GigeCamera on_host{"cam3", "33", "192.168.10.1", kFrame};
  c = find(check_gige_camera(on_host, {eth1}, {on_host}), "ip_conflict");
  EXPECT_EQ(c.level, CheckLevel::kError);
  EXPECT_THAT(c.message, HasSubstr("this host's eth1"));
  // An emulator on a loopback address of the host is not a conflict.
  NetInterface lo;
  lo.name = "lo";
  lo.loopback = true;
  lo.addresses = {{parse_ipv4("127.0.0.1")->value, 8}, {parse_ipv4("127.0.0.11")->value, 8}};
  const GigeCamera emulator{"e", "E", "127.0.0.11", kFrame};
  EXPECT_EQ(find(check_gige_camera(emulator, {lo}, {emulator}), "ip_conflict").level, CheckLevel::kOk);
}

// ---- Per rig camera -------------------------------------------------------------------------

CameraProbe emulator_probe(const std::string& name, const std::string& serial) {
  CameraProbe p;
  p.camera = name;
  p.device = DiscoveredDevice{"Aravis-Fake-" + serial, serial, "Fake", "Aravis", "GigEVision", "127.0.0.11"};
  p.opened = true;
  p.pixel_formats = {"Mono8", "Mono16", "BayerRG8"};
  p.max_width = kW;
  p.max_height = kH;
  p.trigger_sources = {"Line0", "Software"};  // what Aravis's emulator offers
  p.exposure_us = 10000;
  p.frame_bytes = kFrame;
  p.frame_tried = true;
  p.frame_ok = true;
  p.frame_status = "success";
  p.frame_ms = 90;
  return p;
}

TEST(RigCameraRule, AllAcceptedIsAllOk) {
  const CameraConfig cam = acA2500("cam1", "E1");
  const auto checks = check_rig_camera(cam, TriggerConfig{}, emulator_probe("cam1", "E1"), {}, {});
  ASSERT_EQ(checks.size(), 5u);
  for (const auto& c : checks) EXPECT_EQ(c.level, CheckLevel::kOk) << format_check(c);
}

TEST(RigCameraRule, NotFoundSaysWhy) {
  const CameraConfig cam = acA2500("cam3", "22000001");
  CameraProbe absent;
  absent.camera = "cam3";
  // A USB device with that serial that this user cannot open.
  std::vector<UsbDevice> usb = usb_devices_from_sysfs(kUntunedSys);
  Check c = check_rig_camera(cam, TriggerConfig{}, absent, usb, {}).at(0);
  EXPECT_EQ(c.level, CheckLevel::kError);
  EXPECT_THAT(c.message, HasSubstr("port 2-1.3"));
  EXPECT_THAT(c.message, HasSubstr("cannot open"));
  // Nothing anywhere: what Aravis does see.
  const std::vector<DiscoveredDevice> seen = {
      {"Basler-9", "9", "acA", "Basler", "GigEVision", "192.168.10.9"}};
  c = check_rig_camera(cam, TriggerConfig{}, absent, {}, seen).at(0);
  EXPECT_THAT(c.message, HasSubstr("\"22000001\""));
  EXPECT_THAT(c.message, HasSubstr("Basler-9 (serial 9, 192.168.10.9)"));
  // Found, but another process holds it.
  CameraProbe held = emulator_probe("cam3", "22000001");
  held.opened = false;
  held.open_error = "GigEVision write_memory timeout";
  c = check_rig_camera(cam, TriggerConfig{}, held, {}, {}).at(0);
  EXPECT_EQ(c.level, CheckLevel::kError);
  EXPECT_THAT(c.message, HasSubstr("cannot open it"));
}

TEST(RigCameraRule, FormatSizeTriggerAndFrameRefusals) {
  TriggerConfig hardware;
  hardware.mode = TriggerMode::kHardware;
  hardware.line = "Line1";
  CameraConfig cam = acA2500("cam1", "E1", "Mono12");
  CameraProbe p = emulator_probe("cam1", "E1");
  p.max_width = 2048;
  p.frame_ok = false;
  p.frame_status = "missing_packets";
  const auto checks = check_rig_camera(cam, hardware, p, {}, {});
  const Check format = find(checks, "pixel_format");
  EXPECT_EQ(format.level, CheckLevel::kError);
  EXPECT_THAT(format.message, HasSubstr("Mono8, Mono16, BayerRG8"));
  const Check size = find(checks, "image_size");
  EXPECT_EQ(size.level, CheckLevel::kError);
  EXPECT_THAT(size.message, HasSubstr("2592x2048 exceeds the camera's 2048x2048"));
  const Check trigger = find(checks, "trigger");
  EXPECT_EQ(trigger.level, CheckLevel::kError);
  EXPECT_THAT(trigger.message, HasSubstr("TriggerSource=Line1"));
  EXPECT_THAT(trigger.message, HasSubstr("Line0, Software"));
  const Check frame = find(checks, "test_frame");
  EXPECT_EQ(frame.level, CheckLevel::kError);
  EXPECT_THAT(frame.message, HasSubstr("missing_packets"));
  EXPECT_THAT(frame.fix, HasSubstr("MTU"));
  // A packed format is refused whatever the camera offers; a refused setting is reported.
  cam.pixel_format = "Mono12p";
  p.pixel_formats.push_back("Mono12p");
  p.configure_error = "camera cam1: ExposureTimeAbs=1e+09: out of range";
  const auto again = check_rig_camera(cam, TriggerConfig{}, p, {}, {});
  EXPECT_THAT(find(again, "pixel_format").message, HasSubstr("cannot be stored"));
  EXPECT_THAT(find(again, "trigger").message, HasSubstr("ExposureTimeAbs"));
}

TEST(TimingRule, ExposurePlusTransferAgainstTimeoutAndSpread) {
  NetInterface eth1;
  eth1.name = "eth1";
  eth1.addresses = {{parse_ipv4("192.168.10.1")->value, 24}};
  eth1.speed_mbps = 1000;
  CameraProbe p = emulator_probe("cam1", "1");
  p.device->address = "192.168.10.11";
  const std::optional<double> rate = link_bytes_per_s(p, {eth1}, {});
  ASSERT_TRUE(rate);
  EXPECT_DOUBLE_EQ(*rate, 125e6);
  // 5308416 bytes at 125 MB/s: 42.5 ms, plus 10 ms of exposure.
  TriggerConfig trigger;
  Check c = check_timing({{"cam1", 10000, kFrame, rate, std::nullopt}}, trigger).at(0);
  EXPECT_EQ(c.level, CheckLevel::kOk);
  EXPECT_THAT(c.message, HasSubstr("transfer 42.5 ms"));
  EXPECT_THAT(c.message, HasSubstr("= 52.5 ms"));
  trigger.timeout_ms = 40;
  EXPECT_EQ(check_timing({{"cam1", 10000, kFrame, rate, std::nullopt}}, trigger).at(0).level,
            CheckLevel::kError);
  // A camera exposing 8 ms longer than the others starts its frames 8 ms later: > max_spread_ms 5.
  trigger.timeout_ms = 1000;
  const auto spread = check_timing(
      {{"cam1", 10000, kFrame, rate, std::nullopt}, {"cam2", 18000, kFrame, rate, 70.0}}, trigger);
  EXPECT_EQ(spread[0].level, CheckLevel::kOk);
  EXPECT_EQ(spread[1].level, CheckLevel::kWarning);
  EXPECT_THAT(spread[1].message, HasSubstr("8.0 ms after"));
  EXPECT_THAT(spread[1].message, HasSubstr("test frame 70.0 ms"));
  // Loopback has no link rate.
  NetInterface lo;
  lo.name = "lo";
  lo.loopback = true;
  lo.addresses = {{parse_ipv4("127.0.0.1")->value, 8}};
  p.device->address = "127.0.0.11";
  EXPECT_FALSE(link_bytes_per_s(p, {lo}, {}));
}

// ---- Host -----------------------------------------------------------------------------------

TEST(StorageRule, AFullDiskHasRoomForNoSet) {
  const std::vector<CameraConfig> rig = {acA2500("a", "1"), acA2500("b", "2"), acA2500("c", "3"),
                                         acA2500("d", "4")};
  StorageFacts full{"/srv/rigcal/sessions", "/srv/rigcal/sessions", std::uint64_t{3} << 20, ""};
  Check c = check_storage(full, rig);
  EXPECT_EQ(c.level, CheckLevel::kError);
  EXPECT_THAT(c.message, HasSubstr("room for 0 global sets"));
  // 100 MiB: 4 sets of 4 x 5308416 bytes, fewer than a session's 20 + 15.
  StorageFacts small = full;
  small.available_bytes = std::uint64_t{100} << 20;
  c = check_storage(small, rig);
  EXPECT_EQ(c.level, CheckLevel::kWarning);
  EXPECT_THAT(c.message, HasSubstr("room for 4 global sets"));
  StorageFacts big = full;
  big.available_bytes = std::uint64_t{10} << 30;
  c = check_storage(big, rig);
  EXPECT_EQ(c.level, CheckLevel::kOk);
  EXPECT_THAT(c.message, HasSubstr("room for " + std::to_string((std::uint64_t{10} << 30) / (4 * kFrame))));
  StorageFacts missing{"/nonexistent", "/", std::nullopt, "Permission denied"};
  EXPECT_EQ(check_storage(missing, rig).level, CheckLevel::kError);
}

TEST(StorageProbe, AsksTheNearestExistingAncestor) {
  test::ScratchDir dir("doctor-storage");
  const StorageFacts s = probe_storage((dir.path() / "not" / "yet").string());
  EXPECT_EQ(s.probed, dir.str());
  ASSERT_TRUE(s.available_bytes);
  EXPECT_GT(*s.available_bytes, 0u);
}

// A real full disk: a 1 MB tmpfs filled to the last block (root only).
TEST(StorageProbe, AFilledTmpfsHasRoomForNoSet) {
  if (geteuid() != 0) GTEST_SKIP() << "needs root to mount a tmpfs";
  test::ScratchDir dir("doctor-tmpfs");
  const std::filesystem::path mnt = dir.path() / "mnt";
  std::filesystem::create_directories(mnt);
  if (mount("tmpfs", mnt.c_str(), "tmpfs", 0, "size=1m") != 0)
    GTEST_SKIP() << "cannot mount tmpfs: " << strerror(errno);
  struct Unmount {
    std::filesystem::path p;
    ~Unmount() { umount2(p.c_str(), MNT_DETACH); }
  } unmount{mnt};
  {
    std::ofstream fill(mnt / "fill", std::ios::binary);
    const std::string block(4096, 'x');
    while (fill.write(block.data(), block.size()) && fill.flush()) {
    }
  }
  const StorageFacts s = probe_storage((mnt / "sessions").string());
  EXPECT_EQ(s.probed, mnt.string());
  ASSERT_TRUE(s.available_bytes);
  EXPECT_EQ(*s.available_bytes, 0u);
  const Check c = check_storage(s, {acA2500("cam1", "1")});
  EXPECT_EQ(c.level, CheckLevel::kError);
  EXPECT_THAT(c.message, HasSubstr("room for 0 global sets"));
}

TEST(SocketDirRule, TheServiceUserMustBeAbleToCreateTheSocket) {
  ServiceUser rigcal{"rigcal", true, 990, {990}};
  DirFacts run{"/run/rigcal", true, true, 0, 0, 0755, "root", "root"};
  Check c = check_socket_dir(run, rigcal);
  EXPECT_EQ(c.level, CheckLevel::kError);
  EXPECT_THAT(c.message, HasSubstr("mode 0755"));
  EXPECT_THAT(c.fix, HasSubstr("chown rigcal:rigcal /run/rigcal"));
  run.gid = 990;
  run.mode = 0770;
  EXPECT_EQ(check_socket_dir(run, rigcal).level, CheckLevel::kOk);
  run.mode = 0750;  // group may enter, not create
  EXPECT_EQ(check_socket_dir(run, rigcal).level, CheckLevel::kError);
  run.uid = 990;  // owned by the service user
  EXPECT_EQ(check_socket_dir(run, rigcal).level, CheckLevel::kOk);
  DirFacts absent{"/run/rigcal", false, false, 0, 0, 0, "", ""};
  EXPECT_EQ(check_socket_dir(absent, rigcal).level, CheckLevel::kWarning);  // systemd makes it
  absent.path = "/srv/sock";
  EXPECT_EQ(check_socket_dir(absent, rigcal).level, CheckLevel::kError);
  EXPECT_EQ(check_socket_dir(run, ServiceUser{"rigcal", false, 0, {}}).level, CheckLevel::kError);
}

TEST(SocketDirProbe, ReadsOwnerAndMode) {
  test::ScratchDir dir("doctor-socket");
  std::filesystem::permissions(dir.path(), std::filesystem::perms(0750));
  const DirFacts d = probe_dir(dir.str());
  EXPECT_TRUE(d.exists);
  EXPECT_TRUE(d.is_dir);
  EXPECT_EQ(d.mode, 0750u);
  EXPECT_FALSE(probe_dir(dir.str() + "/none").exists);
}

TEST(GroupRule, TheGroupMustExistAndHoldTheUserInThisLogin) {
  UserFacts u = operator_user();
  EXPECT_EQ(check_rigcal_group(false, u).level, CheckLevel::kError);
  EXPECT_EQ(check_rigcal_group(true, u).level, CheckLevel::kError);
  u.listed_in_rigcal_group = true;
  const Check relogin = check_rigcal_group(true, u);
  EXPECT_EQ(relogin.level, CheckLevel::kWarning);
  EXPECT_THAT(relogin.fix, HasSubstr("log in again"));
  u.in_rigcal_group = true;
  EXPECT_EQ(check_rigcal_group(true, u).level, CheckLevel::kOk);
  UserFacts root{"root", true, false, false};
  EXPECT_EQ(check_rigcal_group(true, root).level, CheckLevel::kOk);
}

// ---- The report -----------------------------------------------------------------------------

TEST(DoctorReport, ExitCodeIsTheWorstLevel) {
  DoctorReport r;
  EXPECT_EQ(r.exit_code(), 0);
  r.checks.push_back({CheckLevel::kOk, "host", "group", "rigcal_group", "fine", ""});
  EXPECT_EQ(r.exit_code(), 0);
  r.checks.push_back({CheckLevel::kWarning, "gige", "eth1", "mtu", "MTU 1500", "ip link ..."});
  EXPECT_EQ(r.exit_code(), 1);
  r.checks.push_back({CheckLevel::kError, "usb", "usb 2-1.3", "speed", "HighSpeed", "USB3 port"});
  EXPECT_EQ(r.exit_code(), 2);
  const std::string line = format_check(r.checks.back());
  EXPECT_THAT(line, HasSubstr("error"));
  EXPECT_THAT(line, HasSubstr("usb 2-1.3  speed: HighSpeed  -> USB3 port"));
  const nlohmann::json j = report_to_json(r);
  EXPECT_EQ(j["errors"], 1);
  EXPECT_EQ(j["warnings"], 1);
  EXPECT_EQ(j["exit_code"], 2);
  EXPECT_EQ(j["checks"][2]["check"], "speed");
  EXPECT_EQ(j["checks"][2]["level"], "error");
}

}  // namespace
}  // namespace rigcal
