#pragma once
// rigcal-doctor's rules: what stops a camera before the operator finds out (docs/acquisition.md,
// "Before the first capture"). Each rule is a function from plain facts — USB descriptors,
// /sys and /proc values, interface addresses, Aravis's answers, the host's users and disks — to
// check lines, so that every rule is tested from recorded inputs without hardware. The
// collectors that gather the facts are usb_probe.h, network_probe.h, host_probe.h and
// camera_probe.h; doctor.h puts them together.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "rigcal/calib/formats/rig_config.h"

namespace rigcal {

enum class CheckLevel { kOk, kWarning, kError };
const char* to_string(CheckLevel level);  // "ok", "warning", "error"

// One line of the report: what was checked, on what, the verdict, and what to do about it.
struct Check {
  CheckLevel level = CheckLevel::kOk;
  std::string area;     // usb, gige, camera, host
  std::string subject;  // "usb 2-1.3", "eth1", "cam3", "storage", ...
  std::string name;     // speed, permission, usbfs_memory, mtu, ...
  std::string message;  // what was found
  std::string fix;      // what to do (empty when ok)
};

struct DoctorReport {
  std::vector<Check> checks;
  int count(CheckLevel level) const;
  // 0 all ok, 1 warnings, 2 errors.
  int exit_code() const;
};

// "error   usb     2-1.3 serial 22000001  speed: ...  -> do: ..."
std::string format_check(const Check& check);

// ---- USB3 (libusb-1.0, /sys) ----------------------------------------------------------------

inline constexpr std::uint16_t kBaslerUsbVendorId = 0x2676;

enum class UsbSpeed { kUnknown, kLow, kFull, kHigh, kSuper, kSuperPlus };
const char* to_string(UsbSpeed speed);  // "SuperSpeed (5 Gb/s)", ...
// /sys/bus/usb/devices/*/speed holds Mb/s: 1.5, 12, 480, 5000, 10000, 20000.
UsbSpeed usb_speed_from_mbps(const std::string& sysfs_speed);

struct UsbDevice {
  int bus = 0;
  std::string port_path;  // sysfs name "2-1.3": bus 2, root port 1, hub port 3
  int address = 0;        // device number on the bus (/dev/bus/usb/002/005)
  std::uint16_t vendor_id = 0;
  std::uint16_t product_id = 0;
  std::string serial;  // iSerialNumber (Basler: the camera's serial number)
  std::string product;
  UsbSpeed speed = UsbSpeed::kUnknown;
  bool can_open = false;      // libusb_open() by this process succeeded
  std::string open_error;     // libusb's error name when it did not
  std::string devnode;        // /dev/bus/usb/BBB/DDD
  std::string devnode_group;  // its group and mode, to say which rule granted what
  unsigned devnode_mode = 0;
};

// Who asks, for the permission advice.
struct UserFacts {
  std::string name;
  bool root = false;
  bool in_rigcal_group = false;         // in this process's groups
  bool listed_in_rigcal_group = false;  // in /etc/group, perhaps only since the last login
};

// The udev rule that grants the cameras to the group rigcal (udev/70-rigcal-basler-usb.rules).
inline constexpr const char* kUdevRuleName = "70-rigcal-basler-usb.rules";
inline constexpr const char* kRigcalGroup = "rigcal";

// Negotiated speed (SuperSpeed required) and whether this user can open the device.
std::vector<Check> check_usb_device(const UsbDevice& device, const UserFacts& user, bool udev_rule_installed);

// What one USB camera of the rig needs of usbfs: its stream buffers in flight.
struct UsbStreamNeed {
  std::string camera;
  std::uint64_t frame_bytes = 0;
  int n_buffers = 8;
};

// usbfs_memory_mb (0: no limit; nullopt: not readable) against the sum of the needs.
Check check_usbfs_memory(std::optional<long> usbfs_memory_mb, const std::vector<UsbStreamNeed>& needs);

// ---- GigE (/sys/class/net, /proc/sys/net, interface addresses) --------------------------------

struct Ipv4Address {
  std::uint32_t value = 0;  // host byte order
  int prefix = 32;          // of the interface address; 32 for a camera's
};
std::optional<Ipv4Address> parse_ipv4(const std::string& text);  // "192.168.10.11" (no prefix)
std::string to_string(const Ipv4Address& address);               // without the prefix
bool same_subnet(const Ipv4Address& interface_address, std::uint32_t other);

struct NetInterface {
  std::string name;
  std::vector<Ipv4Address> addresses;
  int mtu = 0;
  std::optional<int> speed_mbps;  // /sys/class/net/X/speed; absent for loopback and virtual links
  int rp_filter = 0;              // effective: max(conf/all, conf/X)
  bool loopback = false;
};

struct NetSysctls {
  std::optional<long> rmem_max;
  std::optional<long> rmem_default;
};

// A GigE camera as the rules see it: a rig camera (name) or a discovered device.
struct GigeCamera {
  std::string name;
  std::string serial;
  std::string address;            // as Aravis reports it
  std::uint64_t frame_bytes = 0;  // one frame: what socket-buffer=auto asks the kernel for
};

// The interface whose subnet holds the address (longest prefix), or nullptr.
const NetInterface* interface_for(const std::vector<NetInterface>& interfaces, std::uint32_t address);

// The largest GVSP packet an interface of that MTU carries: GevSCPSPacketSize counts the IP and
// UDP headers, so it is the MTU (capped at the 16-bit field); 36 bytes of it are headers.
int gige_packet_size_for_mtu(int mtu);

// MTU, link speed, socket receive buffers and reverse-path filtering of an interface that
// reaches the given cameras (interfaces: all of the host's, for subnets shared with another).
std::vector<Check> check_gige_interface(const NetInterface& interface,
                                        const std::vector<NetInterface>& interfaces,
                                        const NetSysctls& sysctls, const std::vector<GigeCamera>& cameras);

// Same subnet as one of the host's interfaces; no other device and no host interface on its
// address (loopback addresses excepted: that is where emulators live).
std::vector<Check> check_gige_camera(const GigeCamera& camera, const std::vector<NetInterface>& interfaces,
                                     const std::vector<GigeCamera>& all_devices);

// ---- Per rig camera (Aravis) ----------------------------------------------------------------

// One device of arv_update_device_list().
struct DiscoveredDevice {
  std::string id, serial, model, vendor, protocol, address;  // protocol: GigEVision, USB3Vision
  bool is_usb() const { return protocol == "USB3Vision"; }
  bool is_gige() const { return protocol == "GigEVision"; }
};

// The device a rig camera's `device` names (id, serial or address, as AravisCamera::open
// matches them), or nullptr.
const DiscoveredDevice* find_device(const std::vector<DiscoveredDevice>& devices, const std::string& device);

// What opening one rig camera and taking one software-triggered frame told us.
struct CameraProbe {
  std::string camera;  // rig name
  std::optional<DiscoveredDevice> device;
  bool opened = false;
  std::string open_error;    // empty with opened false: not opened (found only)
  std::string pixel_format;  // the settings it was configured with
  int width = 0, height = 0;
  std::vector<std::string> pixel_formats;  // the camera's PixelFormat entries
  int max_width = 0, max_height = 0;       // Width/Height bounds
  std::vector<std::string> trigger_sources;
  std::string configure_error;  // configure() with the rig's trigger mode; empty when accepted
  int packet_size = 0;          // GevSCPSPacketSize after configure() (GigE)
  double exposure_us = 0;       // as the camera reports it after configure()
  std::uint64_t frame_bytes = 0;
  bool frame_tried = false;
  bool frame_ok = false;
  std::string frame_status;  // buffer status, or why no frame came
  double frame_ms = 0;       // software trigger to frame in the host
};

// Found by serial (or why not: a USB device of that serial that cannot be opened, or one at
// HighSpeed), pixel format and image size supported, trigger mode settable, the test frame.
std::vector<Check> check_rig_camera(const CameraConfig& camera, const TriggerConfig& trigger,
                                    const CameraProbe& probe, const std::vector<UsbDevice>& usb_devices,
                                    const std::vector<DiscoveredDevice>& devices);

// Bytes per second a camera's frames can move at: its link (GigE: the interface speed; USB:
// the negotiated speed's practical rate); nullopt when unknown (loopback, virtual links).
std::optional<double> link_bytes_per_s(const CameraProbe& probe, const std::vector<NetInterface>& interfaces,
                                       const std::vector<UsbDevice>& usb_devices);

struct CameraTiming {
  std::string camera;
  double exposure_us = 0;
  std::uint64_t frame_bytes = 0;
  std::optional<double> link_bytes_per_s;
  std::optional<double> measured_ms;  // the test frame, when there was one
};

// Exposure + transfer against trigger.timeout_ms (error: the frame can never arrive in time) and
// the exposure differences against trigger.max_spread_ms (frames of one trigger begin arriving
// that much apart: the set is rejected as spread).
std::vector<Check> check_timing(const std::vector<CameraTiming>& cameras, const TriggerConfig& trigger);

// ---- Host -----------------------------------------------------------------------------------

struct StorageFacts {
  std::string root;    // storage.root
  std::string probed;  // the existing directory statvfs() was asked about
  std::optional<std::uint64_t> available_bytes;
  std::string error;
};

// Sets recommended before calibrating (README: 20 or more global, 15 or more intrinsic per camera).
inline constexpr int kRecommendedGlobalSets = 20;
inline constexpr int kRecommendedIntrinsicSets = 15;

// Bytes of one camera's frame as stored (uncompressed: the PNG upper bound).
std::uint64_t stored_frame_bytes(const CameraConfig& camera);

// How many global sets fit, against the recommended session.
Check check_storage(const StorageFacts& storage, const std::vector<CameraConfig>& cameras);

struct DirFacts {
  std::string path;
  bool exists = false;
  bool is_dir = false;
  std::uint32_t uid = 0, gid = 0;
  unsigned mode = 0;
  std::string owner, group;
};

struct ServiceUser {
  std::string name;
  bool exists = false;
  std::uint32_t uid = 0;
  std::vector<std::uint32_t> gids;  // primary and supplementary
};

// Whether the daemon's user can create its socket in the directory.
Check check_socket_dir(const DirFacts& dir, const ServiceUser& user);

// The group rigcal exists, and the current user is in it (in this login, not only in /etc/group).
Check check_rigcal_group(bool group_exists, const UserFacts& user);

}  // namespace rigcal
