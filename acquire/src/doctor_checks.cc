#include "rigcal/acquire/doctor_checks.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "rigcal/acquire/pixel_format.h"
#include "rigcal/calib/formats/string_join.h"

namespace rigcal {

namespace {

constexpr double kMiB = 1024.0 * 1024.0;
// The rate a USB link moves stream data at in practice (USB 3.0: ~350 MB/s of its 5 Gb/s).
constexpr double kUsbSuperSpeedBytesPerS = 350e6;
constexpr double kUsbSuperSpeedPlusBytesPerS = 700e6;
constexpr double kUsbHighSpeedBytesPerS = 40e6;
constexpr int kJumboMtu = 9000;
constexpr int kGvspOverhead = 36;  // IP 20 + UDP 8 + GVSP 8 bytes per stream packet

Check make(CheckLevel level, std::string area, std::string subject, std::string name, std::string message,
           std::string fix = {}) {
  return Check{level,           std::move(area),    std::move(subject),
               std::move(name), std::move(message), std::move(fix)};
}

std::string mib_text(double bytes) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f MiB", bytes / kMiB);
  return buf;
}

std::string ms_text(double ms) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f ms", ms);
  return buf;
}

std::string usb_subject(const UsbDevice& d) {
  return "usb " + d.port_path + (d.serial.empty() ? "" : " serial " + d.serial);
}

bool contains(const std::vector<std::string>& list, const std::string& item) {
  return std::find(list.begin(), list.end(), item) != list.end();
}

std::string list_or_none(const std::vector<std::string>& list) {
  return list.empty() ? "(none)" : join(list);
}

std::string octal(unsigned mode) {
  char buf[8];
  std::snprintf(buf, sizeof buf, "%04o", mode & 07777);
  return buf;
}

const UsbDevice* usb_device_with_serial(const std::vector<UsbDevice>& devices, const std::string& serial) {
  for (const auto& d : devices) {
    if (!serial.empty() && d.serial == serial) return &d;
  }
  return nullptr;
}

std::string permission_fix(const UserFacts& user, bool udev_rule_installed,
                           const std::string& devnode_group) {
  if (!udev_rule_installed) {
    return std::string("install the udev rule: install -m 644 udev/") + kUdevRuleName +
           " /etc/udev/rules.d/ && udevadm control --reload && udevadm trigger --subsystem-match=usb "
           "--attr-match=idVendor=2676 (it gives Basler devices mode 0660, group rigcal)";
  }
  if (devnode_group != kRigcalGroup) {
    return std::string("the rule ") + kUdevRuleName +
           " is installed but has not been applied to this device: "
           "udevadm control --reload && udevadm trigger --subsystem-match=usb --attr-match=idVendor=2676, or "
           "replug it";
  }
  if (user.listed_in_rigcal_group) {
    return "user " + user.name +
           " is in the group rigcal since the last login: log in again (or run newgrp rigcal)";
  }
  return "add the user to the group the udev rule grants: usermod -aG rigcal " + user.name +
         ", then log in again";
}

}  // namespace

const char* to_string(CheckLevel level) {
  switch (level) {
    case CheckLevel::kOk:
      return "ok";
    case CheckLevel::kWarning:
      return "warning";
    case CheckLevel::kError:
      return "error";
  }
  return "?";
}

int DoctorReport::count(CheckLevel level) const {
  return static_cast<int>(
      std::count_if(checks.begin(), checks.end(), [&](const Check& c) { return c.level == level; }));
}

int DoctorReport::exit_code() const {
  if (count(CheckLevel::kError) > 0) return 2;
  return count(CheckLevel::kWarning) > 0 ? 1 : 0;
}

std::string format_check(const Check& c) {
  char head[96];
  std::snprintf(head, sizeof head, "%-7s %-6s ", to_string(c.level), c.area.c_str());
  std::string line = head + c.subject + "  " + c.name + ": " + c.message;
  if (!c.fix.empty()) line += "  -> " + c.fix;
  return line;
}

// ---- USB ------------------------------------------------------------------------------------

const char* to_string(UsbSpeed speed) {
  switch (speed) {
    case UsbSpeed::kLow:
      return "LowSpeed (USB 1, 1.5 Mb/s)";
    case UsbSpeed::kFull:
      return "FullSpeed (USB 1, 12 Mb/s)";
    case UsbSpeed::kHigh:
      return "HighSpeed (USB 2, 480 Mb/s)";
    case UsbSpeed::kSuper:
      return "SuperSpeed (USB 3, 5 Gb/s)";
    case UsbSpeed::kSuperPlus:
      return "SuperSpeed+ (USB 3.1+, 10 Gb/s or more)";
    case UsbSpeed::kUnknown:
      break;
  }
  return "unknown speed";
}

UsbSpeed usb_speed_from_mbps(const std::string& text) {
  std::istringstream in(text);
  double mbps = 0;
  if (!(in >> mbps)) return UsbSpeed::kUnknown;
  if (mbps >= 10000) return UsbSpeed::kSuperPlus;
  if (mbps >= 5000) return UsbSpeed::kSuper;
  if (mbps >= 480) return UsbSpeed::kHigh;
  if (mbps >= 12) return UsbSpeed::kFull;
  if (mbps > 0) return UsbSpeed::kLow;
  return UsbSpeed::kUnknown;
}

std::vector<Check> check_usb_device(const UsbDevice& d, const UserFacts& user, bool udev_rule_installed) {
  std::vector<Check> out;
  const std::string subject = usb_subject(d);
  const std::string what = d.product.empty() ? "Basler device" : d.product;
  switch (d.speed) {
    case UsbSpeed::kSuper:
    case UsbSpeed::kSuperPlus:
      out.push_back(make(CheckLevel::kOk, "usb", subject, "speed", what + " at " + to_string(d.speed)));
      break;
    case UsbSpeed::kUnknown:
      out.push_back(make(CheckLevel::kWarning, "usb", subject, "speed",
                         what + ": the negotiated speed is not reported",
                         "check that port " + d.port_path +
                             " is a USB3 (SuperSpeed, blue) port, directly or through a USB3 hub"));
      break;
    default:
      out.push_back(
          make(CheckLevel::kError, "usb", subject, "speed",
               what + " on port " + d.port_path + " runs at " + to_string(d.speed) +
                   ": a USB3 Vision camera streams a fraction of its rate there, or not at full resolution",
               "plug it into a USB3 (SuperSpeed) port or hub, with a USB3 cable; port " + d.port_path +
                   " (bus " + std::to_string(d.bus) + ") or a hub on the way is USB2 only"));
  }
  if (d.can_open) {
    out.push_back(make(CheckLevel::kOk, "usb", subject, "permission",
                       user.name + " can open " + (d.devnode.empty() ? "it" : d.devnode)));
  } else {
    std::string msg = user.name + " cannot open " + (d.devnode.empty() ? "it" : d.devnode);
    if (!d.devnode_group.empty())
      msg += " (mode " + octal(d.devnode_mode) + ", group " + d.devnode_group + ")";
    if (!d.open_error.empty()) msg += ": " + d.open_error;
    msg += "; Aravis then silently does not list the camera";
    out.push_back(make(CheckLevel::kError, "usb", subject, "permission", msg,
                       permission_fix(user, udev_rule_installed, d.devnode_group)));
  }
  return out;
}

Check check_usbfs_memory(std::optional<long> usbfs_mb, const std::vector<UsbStreamNeed>& needs) {
  double need = 0;
  std::vector<std::string> cameras;
  for (const auto& n : needs) {
    need += static_cast<double>(n.frame_bytes) * n.n_buffers;
    cameras.push_back(n.camera);
  }
  const std::string who = join(cameras);
  const long need_mb = static_cast<long>(std::ceil(need / kMiB));
  const std::string fix =
      "raise it: echo 1000 > /sys/module/usbcore/parameters/usbfs_memory_mb now, and for every boot "
      "usbcore.usbfs_memory_mb=1000 on the kernel command line (or udev/rigcal-usbfs.conf into "
      "/etc/modprobe.d/ "
      "when usbcore is a module); the udev rule " +
      std::string(kUdevRuleName) + " raises it when a camera is plugged in";
  const std::string subject = "usbfs";
  if (!usbfs_mb) {
    return make(needs.empty() ? CheckLevel::kOk : CheckLevel::kWarning, "usb", subject, "usbfs_memory",
                "/sys/module/usbcore/parameters/usbfs_memory_mb is not readable (no usbcore?)",
                needs.empty() ? "" : "check that the kernel has USB support");
  }
  if (needs.empty()) {
    return make(CheckLevel::kOk, "usb", subject, "usbfs_memory",
                "usbfs_memory_mb " + std::to_string(*usbfs_mb) + " (no USB camera in the rig)");
  }
  const std::string needs_text = std::to_string(needs.size()) + " USB camera" +
                                 (needs.size() == 1 ? "" : "s") + " (" + who + ") need " +
                                 std::to_string(need_mb) + " MiB of stream buffers";
  if (*usbfs_mb == 0) {
    return make(CheckLevel::kOk, "usb", subject, "usbfs_memory",
                "usbfs_memory_mb 0 (no limit); " + needs_text);
  }
  if (*usbfs_mb < need_mb) {
    return make(CheckLevel::kError, "usb", subject, "usbfs_memory",
                "usbfs_memory_mb " + std::to_string(*usbfs_mb) + " < " + std::to_string(need_mb) + ": " +
                    needs_text + "; streaming stops with LIBUSB_ERROR_NO_MEM",
                fix);
  }
  return make(
      CheckLevel::kOk, "usb", subject, "usbfs_memory",
      "usbfs_memory_mb " + std::to_string(*usbfs_mb) + " >= " + std::to_string(need_mb) + ": " + needs_text);
}

// ---- GigE -----------------------------------------------------------------------------------

std::optional<Ipv4Address> parse_ipv4(const std::string& text) {
  unsigned a, b, c, d;
  char tail = 0;
  if (std::sscanf(text.c_str(), "%u.%u.%u.%u%c", &a, &b, &c, &d, &tail) != 4) return std::nullopt;
  if (a > 255 || b > 255 || c > 255 || d > 255) return std::nullopt;
  return Ipv4Address{(a << 24) | (b << 16) | (c << 8) | d, 32};
}

std::string to_string(const Ipv4Address& address) {
  const std::uint32_t v = address.value;
  return std::to_string(v >> 24) + "." + std::to_string((v >> 16) & 255) + "." +
         std::to_string((v >> 8) & 255) + "." + std::to_string(v & 255);
}

bool same_subnet(const Ipv4Address& interface_address, std::uint32_t other) {
  const int p = std::clamp(interface_address.prefix, 0, 32);
  const std::uint32_t mask = p == 0 ? 0 : ~std::uint32_t{0} << (32 - p);
  return (interface_address.value & mask) == (other & mask);
}

const NetInterface* interface_for(const std::vector<NetInterface>& interfaces, std::uint32_t address) {
  const NetInterface* best = nullptr;
  int best_prefix = -1;
  for (const auto& i : interfaces) {
    for (const auto& a : i.addresses) {
      if (same_subnet(a, address) && a.prefix > best_prefix) {
        best = &i;
        best_prefix = a.prefix;
      }
    }
  }
  return best;
}

int gige_packet_size_for_mtu(int mtu) { return std::clamp(mtu, 0, 65535); }

std::vector<Check> check_gige_interface(const NetInterface& iface,
                                        const std::vector<NetInterface>& interfaces,
                                        const NetSysctls& sysctls, const std::vector<GigeCamera>& cameras) {
  std::vector<Check> out;
  const std::string& subject = iface.name;
  std::vector<std::string> camera_names;
  std::uint64_t frame = 0;
  for (const auto& c : cameras) {
    camera_names.push_back(c.name);
    frame = std::max(frame, c.frame_bytes);
  }
  const std::string names = join(camera_names);
  const std::string reaches = " (reaches " + names + ")";

  const int packet = gige_packet_size_for_mtu(iface.mtu);
  const std::string packets = "packet_size 0 negotiates stream packets of at most " + std::to_string(packet) +
                              " bytes (" + std::to_string(std::max(0, packet - kGvspOverhead)) +
                              " of pixels), or the camera's maximum if lower";
  if (iface.mtu >= kJumboMtu) {
    out.push_back(make(CheckLevel::kOk, "gige", subject, "mtu",
                       "MTU " + std::to_string(iface.mtu) + ": " + packets + reaches));
  } else {
    out.push_back(
        make(CheckLevel::kWarning, "gige", subject, "mtu",
             "MTU " + std::to_string(iface.mtu) + ": " + packets +
                 "; every packet costs the host an interrupt and a copy" + reaches,
             "enable jumbo frames: ip link set dev " + iface.name +
                 " mtu 9000 (and make it permanent in the interface's configuration; a switch on the way "
                 "must carry them too)"));
  }

  if (iface.loopback || !iface.speed_mbps || *iface.speed_mbps <= 0) {
    out.push_back(
        make(CheckLevel::kOk, "gige", subject, "link_speed",
             iface.loopback ? "loopback (no link speed)" : "the link speed is not reported (virtual link)"));
  } else if (*iface.speed_mbps < 1000) {
    out.push_back(
        make(CheckLevel::kError, "gige", subject, "link_speed",
             "link at " + std::to_string(*iface.speed_mbps) + " Mb/s: GigE cameras need 1000 Mb/s" + reaches,
             "check the cable (Cat5e or better), the switch port and ethtool " + iface.name));
  } else {
    out.push_back(make(CheckLevel::kOk, "gige", subject, "link_speed",
                       "link at " + std::to_string(*iface.speed_mbps) + " Mb/s"));
  }

  const std::string frame_text = mib_text(static_cast<double>(frame));
  const std::string sysctl_fix =
      "install -m 644 config/sysctl.d/60-rigcal-gige.conf /etc/sysctl.d/ && sysctl --system (rmem_max 32 MB, "
      "rmem_default 1 MB)";
  if (!sysctls.rmem_max) {
    out.push_back(make(CheckLevel::kWarning, "gige", subject, "receive_buffer",
                       "/proc/sys/net/core/rmem_max is not readable", sysctl_fix));
  } else {
    const std::string values =
        "net.core.rmem_max " + std::to_string(*sysctls.rmem_max) + ", rmem_default " +
        (sysctls.rmem_default ? std::to_string(*sysctls.rmem_default) : std::string("?"));
    if (static_cast<std::uint64_t>(*sysctls.rmem_max) < frame) {
      out.push_back(
          make(CheckLevel::kWarning, "gige", subject, "receive_buffer",
               values + " < one frame per stream (" + frame_text +
                   "): packets that arrive while the stream thread waits are dropped, frames come out "
                   "missing_packets",
               sysctl_fix));
    } else {
      out.push_back(make(CheckLevel::kOk, "gige", subject, "receive_buffer",
                         values + " >= one frame per stream (" + frame_text + ")"));
    }
  }

  // Strict filtering drops a packet whose source is routed out of another interface: harmless
  // while the camera's subnet is reached through this interface alone, fatal when a second
  // interface holds an address in that subnet and the route prefers it.
  std::vector<std::string> shared;
  for (const auto& other : interfaces) {
    if (other.name == iface.name) continue;
    bool overlaps = false;
    for (const auto& c : cameras) {
      const auto a = parse_ipv4(c.address);
      for (const auto& o : other.addresses) overlaps = overlaps || (a && same_subnet(o, a->value));
    }
    if (overlaps) shared.push_back(other.name);
  }
  if (iface.rp_filter == 1 && !shared.empty()) {
    out.push_back(make(CheckLevel::kWarning, "gige", subject, "rp_filter",
                       "strict reverse-path filtering (rp_filter 1) and the cameras' subnet is also on " +
                           list_or_none(shared) +
                           ": GVSP packets arriving on the interface the route does not prefer are "
                           "dropped",
                       "sysctl -w net.ipv4.conf." + iface.name +
                           ".rp_filter=2 (loose), or give each interface its "
                           "own subnet"));
  } else {
    out.push_back(make(CheckLevel::kOk, "gige", subject, "rp_filter",
                       "rp_filter " + std::to_string(iface.rp_filter) +
                           (iface.rp_filter == 0   ? " (off)"
                            : iface.rp_filter == 1 ? " (strict; the cameras' subnet is on no other interface)"
                                                   : " (loose)")));
  }
  return out;
}

std::vector<Check> check_gige_camera(const GigeCamera& camera, const std::vector<NetInterface>& interfaces,
                                     const std::vector<GigeCamera>& all_devices) {
  std::vector<Check> out;
  const std::string subject = camera.name;
  const auto address = parse_ipv4(camera.address);
  if (!address) {
    out.push_back(make(CheckLevel::kError, "gige", subject, "subnet",
                       "Aravis reports no usable IPv4 address (\"" + camera.address + "\")",
                       "give the camera a persistent IP address (arv-tool-0.8 or Basler's IP configurator)"));
    return out;
  }
  const NetInterface* iface = interface_for(interfaces, address->value);
  if (!iface) {
    std::vector<std::string> subnets;
    for (const auto& i : interfaces) {
      for (const auto& a : i.addresses)
        subnets.push_back(i.name + " " + to_string(a) + "/" + std::to_string(a.prefix));
    }
    const std::string host = join(subnets);
    out.push_back(
        make(CheckLevel::kError, "gige", subject, "subnet",
             "camera at " + camera.address + " is on no subnet of this host (" +
                 (host.empty() ? "no IPv4 address" : host) +
                 "): discovery may see it by broadcast, but control and stream packets are routed away",
             "give the camera an address in the subnet of the interface it is cabled to (or that "
             "interface an address in the camera's subnet)"));
  } else {
    out.push_back(make(CheckLevel::kOk, "gige", subject, "subnet",
                       "camera at " + camera.address + " via " + iface->name));
  }

  std::vector<std::string> clashes;
  for (const auto& other : all_devices) {
    if (other.address == camera.address && other.serial != camera.serial) clashes.push_back(other.name);
  }
  const bool loopback = (address->value >> 24) == 127;
  std::string host_clash;
  if (!loopback) {
    for (const auto& i : interfaces) {
      for (const auto& a : i.addresses) {
        if (a.value == address->value) host_clash = i.name;
      }
    }
  }
  if (!clashes.empty() || !host_clash.empty()) {
    std::string msg = "address " + camera.address + " is also used by ";
    if (!clashes.empty()) msg += "device " + list_or_none(clashes);
    if (!host_clash.empty())
      msg += (clashes.empty() ? "" : " and ") + std::string("this host's ") + host_clash;
    out.push_back(make(CheckLevel::kError, "gige", subject, "ip_conflict", msg,
                       "give every camera its own address, outside the host's own"));
  } else {
    out.push_back(
        make(CheckLevel::kOk, "gige", subject, "ip_conflict", "no other device at " + camera.address));
  }
  return out;
}

// ---- Per rig camera -------------------------------------------------------------------------

const DiscoveredDevice* find_device(const std::vector<DiscoveredDevice>& devices, const std::string& device) {
  for (const auto& d : devices) {
    if (d.id == device || d.serial == device || d.address == device) return &d;
  }
  return nullptr;
}

namespace {

// The rig's camera is not among the devices Aravis lists: why, from what the USB bus and Aravis see.
Check camera_not_found_check(const CameraConfig& cam, const std::vector<UsbDevice>& usb_devices,
                             const std::vector<DiscoveredDevice>& devices) {
  std::string why;
  std::string fix;
  if (const UsbDevice* usb = usb_device_with_serial(usb_devices, cam.device)) {
    if (!usb->can_open) {
      why = "a Basler USB device with serial " + cam.device + " is on port " + usb->port_path +
            " but this user cannot open it (see the usb permission line)";
      fix = "fix the USB permission (udev rule " + std::string(kUdevRuleName) + ", group rigcal)";
    } else {
      why = "a Basler USB device with serial " + cam.device + " is on port " + usb->port_path + " at " +
            to_string(usb->speed) + ", but Aravis does not list it";
      fix = usb->speed == UsbSpeed::kHigh || usb->speed == UsbSpeed::kFull
                ? "plug it into a USB3 port"
                : "replug it; check dmesg for USB errors";
    }
  } else {
    std::vector<std::string> seen_devices;
    for (const auto& d : devices)
      seen_devices.push_back(d.id + " (serial " + d.serial + ", " + d.address + ")");
    const std::string seen = join(seen_devices);
    why = "no device with serial, id or address \"" + cam.device + "\"; Aravis sees " +
          (seen.empty() ? std::string("no device") : seen);
    fix =
        "check the cable and power, the serial in the rig file (arv-tool-0.8 lists devices), and for GigE "
        "the camera's IP configuration";
  }
  return make(CheckLevel::kError, "camera", cam.name, "found", why, fix);
}

Check pixel_format_check(const CameraConfig& cam, const CameraProbe& probe) {
  const PixelFormatInfo info = pixel_format_info(cam.pixel_format);
  if (!info.supported()) {
    return make(CheckLevel::kError, "camera", cam.name, "pixel_format",
                cam.pixel_format + " cannot be stored by rigcal", "use an unpacked Mono or Bayer format");
  }
  if (!probe.pixel_formats.empty() && !contains(probe.pixel_formats, cam.pixel_format)) {
    return make(CheckLevel::kError, "camera", cam.name, "pixel_format",
                cam.pixel_format + " is not offered; the camera has " + list_or_none(probe.pixel_formats),
                "set pixel_format in the rig file to one of them");
  }
  return make(CheckLevel::kOk, "camera", cam.name, "pixel_format", cam.pixel_format);
}

Check image_size_check(const CameraConfig& cam, const CameraProbe& probe) {
  const std::string size = std::to_string(cam.width) + "x" + std::to_string(cam.height);
  const std::string max = std::to_string(probe.max_width) + "x" + std::to_string(probe.max_height);
  if (probe.max_width > 0 && (cam.width > probe.max_width || cam.height > probe.max_height)) {
    return make(CheckLevel::kError, "camera", cam.name, "image_size",
                "image_size " + size + " exceeds the camera's " + max,
                "set image_size to at most " + max + " in the rig file");
  }
  return make(CheckLevel::kOk, "camera", cam.name, "image_size",
              size + (probe.max_width > 0 ? " (camera max " + max + ")" : " (accepted by the camera)"));
}

// The TriggerSource the rig's trigger mode sets.
std::string trigger_source(const TriggerConfig& trigger) {
  switch (trigger.mode) {
    case TriggerMode::kSoftware:
      return "Software";
    case TriggerMode::kAction:
      return "Action1";
    case TriggerMode::kHardware:
      return trigger.line;
  }
  return "";
}

Check trigger_check(const CameraConfig& cam, const TriggerConfig& trigger, const CameraProbe& probe) {
  const std::string source = trigger_source(trigger);
  if (!probe.trigger_sources.empty() && !contains(probe.trigger_sources, source)) {
    return make(CheckLevel::kError, "camera", cam.name, "trigger",
                std::string("trigger mode ") + to_string(trigger.mode) + " needs TriggerSource=" + source +
                    "; the camera offers " + list_or_none(probe.trigger_sources),
                "choose another trigger.mode/trigger.line in the rig file");
  }
  if (!probe.configure_error.empty()) {
    return make(CheckLevel::kError, "camera", cam.name, "trigger",
                "configuring the rig file's settings failed: " + probe.configure_error,
                "fix that setting in the rig file");
  }
  std::string msg =
      std::string("trigger mode ") + to_string(trigger.mode) + " (TriggerSource=" + source + ") set";
  if (probe.packet_size > 0)
    msg += "; negotiated packet size " + std::to_string(probe.packet_size) + " bytes";
  return make(CheckLevel::kOk, "camera", cam.name, "trigger", msg);
}

Check test_frame_check(const CameraConfig& cam, const TriggerConfig& trigger, const CameraProbe& probe) {
  const std::string limit = "trigger.timeout_ms " + std::to_string(trigger.timeout_ms);
  if (probe.frame_ok) {
    return make(CheckLevel::kOk, "camera", cam.name, "test_frame",
                "one frame in " + ms_text(probe.frame_ms) + " (" + limit + ")");
  }
  return make(CheckLevel::kError, "camera", cam.name, "test_frame",
              "no complete frame within " + limit + ": " + probe.frame_status,
              probe.device->is_gige()
                  ? "see the gige lines (MTU, receive buffer, rp_filter) and the camera's packet delay; a "
                    "firewall must let UDP from the camera in"
                  : "see the usb lines (speed, usbfs memory)");
}

}  // namespace

std::vector<Check> check_rig_camera(const CameraConfig& cam, const TriggerConfig& trigger,
                                    const CameraProbe& probe, const std::vector<UsbDevice>& usb_devices,
                                    const std::vector<DiscoveredDevice>& devices) {
  if (!probe.device) return {camera_not_found_check(cam, usb_devices, devices)};
  const DiscoveredDevice& dev = *probe.device;
  const std::string where = dev.protocol + " " + dev.address;
  if (!probe.opened && probe.open_error.empty()) {
    return {make(CheckLevel::kOk, "camera", cam.name, "found",
                 dev.id + " serial " + dev.serial + " (" + where + "); not opened")};
  }
  if (!probe.opened) {
    return {make(CheckLevel::kError, "camera", cam.name, "found",
                 "found " + dev.id + " (" + where + ") but cannot open it: " + probe.open_error,
                 "another process may own it (stop rigcal-acquire, or ask it: rigcal-app's Doctor panel); "
                 "for USB check the permission line")};
  }
  std::vector<Check> out;
  out.push_back(make(
      CheckLevel::kOk, "camera", cam.name, "found",
      dev.id + " serial " + dev.serial + " (" + (dev.model.empty() ? "" : dev.model + ", ") + where + ")"));
  out.push_back(pixel_format_check(cam, probe));
  if (cam.width > 0 && cam.height > 0) out.push_back(image_size_check(cam, probe));
  out.push_back(trigger_check(cam, trigger, probe));
  if (probe.frame_tried) out.push_back(test_frame_check(cam, trigger, probe));
  return out;
}

std::optional<double> link_bytes_per_s(const CameraProbe& probe, const std::vector<NetInterface>& interfaces,
                                       const std::vector<UsbDevice>& usb_devices) {
  if (!probe.device) return std::nullopt;
  if (probe.device->is_gige()) {
    const auto a = parse_ipv4(probe.device->address);
    const NetInterface* i = a ? interface_for(interfaces, a->value) : nullptr;
    if (!i || i->loopback || !i->speed_mbps || *i->speed_mbps <= 0) return std::nullopt;
    return *i->speed_mbps * 1e6 / 8;
  }
  if (const UsbDevice* u = usb_device_with_serial(usb_devices, probe.device->serial)) {
    switch (u->speed) {
      case UsbSpeed::kSuperPlus:
        return kUsbSuperSpeedPlusBytesPerS;
      case UsbSpeed::kSuper:
        return kUsbSuperSpeedBytesPerS;
      case UsbSpeed::kHigh:
        return kUsbHighSpeedBytesPerS;
      default:
        return std::nullopt;
    }
  }
  return std::nullopt;
}

std::vector<Check> check_timing(const std::vector<CameraTiming>& cameras, const TriggerConfig& trigger) {
  std::vector<Check> out;
  if (cameras.empty()) return out;
  double shortest_us = cameras.front().exposure_us;
  for (const auto& c : cameras) shortest_us = std::min(shortest_us, c.exposure_us);
  for (const auto& c : cameras) {
    const double exposure_ms = c.exposure_us / 1000;
    std::string msg = "exposure " + ms_text(exposure_ms);
    double total_ms = exposure_ms;
    if (c.link_bytes_per_s && *c.link_bytes_per_s > 0) {
      const double transfer_ms = static_cast<double>(c.frame_bytes) / *c.link_bytes_per_s * 1000;
      total_ms += transfer_ms;
      msg += " + transfer " + ms_text(transfer_ms) + " (" + mib_text(static_cast<double>(c.frame_bytes)) +
             " at " + mib_text(*c.link_bytes_per_s) + "/s) = " + ms_text(total_ms);
    } else {
      msg += " + transfer (link rate unknown)";
    }
    if (c.measured_ms) {
      msg += "; test frame " + ms_text(*c.measured_ms);
      total_ms = std::max(total_ms, *c.measured_ms);
    }
    const double lag_ms = (c.exposure_us - shortest_us) / 1000;
    if (total_ms > trigger.timeout_ms) {
      out.push_back(make(CheckLevel::kError, "camera", c.camera, "timing",
                         msg + " > trigger.timeout_ms " + std::to_string(trigger.timeout_ms) +
                             ": every frame would be missing",
                         "raise trigger.timeout_ms or shorten the exposure"));
    } else if (lag_ms > trigger.max_spread_ms) {
      out.push_back(
          make(CheckLevel::kWarning, "camera", c.camera, "timing",
               msg + "; its frames begin arriving " + ms_text(lag_ms) +
                   " after those of the shortest exposure, more than trigger.max_spread_ms " +
                   ms_text(trigger.max_spread_ms) + ": every global set is rejected as spread",
               "give the cameras similar exposures (compensate with gain), or raise trigger.max_spread_ms"));
    } else {
      char spread[96];
      std::snprintf(spread, sizeof spread, "; within trigger.timeout_ms %d and max_spread_ms %.1f",
                    trigger.timeout_ms, trigger.max_spread_ms);
      out.push_back(make(CheckLevel::kOk, "camera", c.camera, "timing", msg + spread));
    }
  }
  return out;
}

// ---- Host -----------------------------------------------------------------------------------

std::uint64_t stored_frame_bytes(const CameraConfig& camera) {
  const PixelFormatInfo info = pixel_format_info(camera.pixel_format);
  return std::uint64_t(std::max(0, camera.width)) * std::uint64_t(std::max(0, camera.height)) *
         std::uint64_t(std::max(1, info.bytes_per_pixel()));
}

Check check_storage(const StorageFacts& s, const std::vector<CameraConfig>& cameras) {
  const std::string subject = "storage";
  if (!s.available_bytes) {
    return make(CheckLevel::kError, "host", subject, "space",
                "cannot query " + (s.probed.empty() ? s.root : s.probed) + ": " + s.error,
                "create storage.root (" + s.root + ") or point it at a mounted disk");
  }
  std::uint64_t global_set = 0;
  for (const auto& c : cameras) global_set += stored_frame_bytes(c);
  const std::uint64_t avail = *s.available_bytes;
  const std::string where =
      s.root + (s.probed != s.root && !s.probed.empty() ? " (on " + s.probed + ")" : "");
  if (global_set == 0) {
    return make(CheckLevel::kOk, "host", subject, "space",
                mib_text(static_cast<double>(avail)) + " free at " + where);
  }
  const std::uint64_t n = avail / global_set;
  const std::uint64_t recommended =
      kRecommendedGlobalSets * global_set + kRecommendedIntrinsicSets * global_set;
  const std::string msg = mib_text(static_cast<double>(avail)) + " free at " + where + ": room for " +
                          std::to_string(n) + " global sets of " + mib_text(static_cast<double>(global_set)) +
                          " (uncompressed)";
  if (n < 1) {
    return make(CheckLevel::kError, "host", subject, "space", msg + ": not even one set can be stored",
                "free space there or set storage.root to a disk with room");
  }
  if (avail < recommended) {
    return make(CheckLevel::kWarning, "host", subject, "space",
                msg + "; a calibration session (" + std::to_string(kRecommendedGlobalSets) + " global + " +
                    std::to_string(kRecommendedIntrinsicSets) + " intrinsic sets per camera) needs " +
                    mib_text(static_cast<double>(recommended)),
                "free space there or set storage.root to a disk with room");
  }
  return make(CheckLevel::kOk, "host", subject, "space", msg);
}

Check check_socket_dir(const DirFacts& dir, const ServiceUser& user) {
  const std::string subject = "socket";
  if (!user.exists) {
    return make(CheckLevel::kError, "host", subject, "socket_dir",
                "the service user " + user.name + " does not exist",
                "create it (docs/daemon.md, \"Installing the service\"): useradd --system --gid rigcal "
                "--no-create-home --shell /usr/sbin/nologin rigcal");
  }
  if (!dir.exists) {
    if (dir.path == "/run/rigcal") {
      return make(
          CheckLevel::kWarning, "host", subject, "socket_dir",
          dir.path + " does not exist: systemd creates it (RuntimeDirectory=rigcal) when the service starts",
          "running rigcal-acquire by hand: install -d -o " + user.name + " -g rigcal -m 0750 " + dir.path);
    }
    return make(
        CheckLevel::kError, "host", subject, "socket_dir", dir.path + " does not exist",
        "install -d -o " + user.name + " -g rigcal -m 0750 " + dir.path + ", or set daemon.socket elsewhere");
  }
  if (!dir.is_dir) {
    return make(CheckLevel::kError, "host", subject, "socket_dir", dir.path + " is not a directory",
                "set daemon.socket to a path in a directory");
  }
  bool can = false;
  if (user.uid == 0) {
    can = true;
  } else if (user.uid == dir.uid) {
    can = (dir.mode & 0300) == 0300;
  } else if (std::find(user.gids.begin(), user.gids.end(), dir.gid) != user.gids.end()) {
    can = (dir.mode & 0030) == 0030;
  } else {
    can = (dir.mode & 0003) == 0003;
  }
  const std::string facts =
      dir.path + " (owner " + dir.owner + ", group " + dir.group + ", mode " + octal(dir.mode) + ")";
  if (!can) {
    return make(CheckLevel::kError, "host", subject, "socket_dir",
                user.name + " cannot create the control socket in " + facts,
                "chown " + user.name + ":rigcal " + dir.path + " && chmod 0750 " + dir.path);
  }
  return make(CheckLevel::kOk, "host", subject, "socket_dir",
              user.name + " can create the control socket in " + facts);
}

Check check_rigcal_group(bool group_exists, const UserFacts& user) {
  const std::string subject = "group";
  if (!group_exists) {
    return make(CheckLevel::kError, "host", subject, "rigcal_group",
                "the group rigcal does not exist: the udev rule and the control socket grant it access",
                "groupadd --system rigcal && usermod -aG rigcal " + user.name + " (then log in again)");
  }
  if (user.in_rigcal_group) {
    return make(CheckLevel::kOk, "host", subject, "rigcal_group", user.name + " is in the group rigcal");
  }
  if (user.root) {
    return make(CheckLevel::kOk, "host", subject, "rigcal_group",
                "the group rigcal exists; root needs no membership");
  }
  if (user.listed_in_rigcal_group) {
    return make(CheckLevel::kWarning, "host", subject, "rigcal_group",
                user.name + " was added to the group rigcal after logging in: this session does not have it",
                "log in again (or newgrp rigcal)");
  }
  return make(CheckLevel::kError, "host", subject, "rigcal_group",
              user.name + " is not in the group rigcal: cannot open the USB cameras nor talk to the daemon",
              "usermod -aG rigcal " + user.name + ", then log in again");
}

}  // namespace rigcal
