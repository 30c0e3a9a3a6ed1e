#include "rigcal/acquire/doctor.h"

#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <map>

#include <spdlog/spdlog.h>

#include "rigcal/acquire/camera_probe.h"
#include "rigcal/acquire/host_probe.h"
#include "rigcal/acquire/network_probe.h"
#include "rigcal/acquire/usb_probe.h"

namespace rigcal {

namespace {

const UsbDevice* usb_with_serial(const std::vector<UsbDevice>& devices, const std::string& serial) {
  for (const auto& d : devices) {
    if (!serial.empty() && d.serial == serial) return &d;
  }
  return nullptr;
}

void append(std::vector<Check>& to, std::vector<Check> checks) {
  for (auto& c : checks) to.push_back(std::move(c));
}

// The rig's Aravis cameras with what probing each found, and the settings judged for it.
struct ProbedCameras {
  std::vector<const CameraConfig*> configs;
  std::vector<CameraProbe> probes;      // parallel to configs
  std::vector<CameraConfig> effective;  // parallel: without a rig file, the camera's own settings
};

Check usb_enumeration_check(const UsbProbe& usb) {
  if (!usb.ok) {
    return {CheckLevel::kWarning,
            "usb",
            "libusb",
            "enumeration",
            "cannot list USB devices: " + usb.error,
            "check that /dev/bus/usb is mounted (usbfs)"};
  }
  return {CheckLevel::kOk,
          "usb",
          "libusb",
          "enumeration",
          std::to_string(usb.devices_on_bus) + " USB devices, " + std::to_string(usb.devices.size()) +
              " of them Basler (vendor 2676)",
          ""};
}

// The cameras to probe; a fake camera gets its "nothing to check" line instead.
std::vector<const CameraConfig*> aravis_cameras(const RigConfig& rig, std::vector<Check>& checks) {
  std::vector<const CameraConfig*> cameras;
  for (const auto& c : rig.cameras) {
    if (c.backend == Backend::kAravis) {
      cameras.push_back(&c);
    } else {
      checks.push_back({CheckLevel::kOk, "camera", c.name, "backend",
                        "backend fake (replays " + c.device + "): nothing to check", ""});
    }
  }
  return cameras;
}

Check no_camera_check() {
  return {CheckLevel::kError,
          "camera",
          "(none)",
          "found",
          "no camera: Aravis lists no device and libusb no Basler USB device",
          "check cables and power; USB3 cameras need the udev rule and the group rigcal, GigE "
          "cameras an address in the subnet of the interface they are cabled to"};
}

ProbedCameras probe_cameras(std::vector<const CameraConfig*> configs, const RigConfig& rig,
                            const std::vector<DiscoveredDevice>& devices, const DoctorOptions& options,
                            const CameraProber& prober, bool adopt_current) {
  ProbedCameras out;
  out.configs = std::move(configs);
  for (const CameraConfig* c : out.configs) {
    const DiscoveredDevice* dev = find_device(devices, c->device);
    CameraProbe p;
    if (prober) {
      p = prober(*c, dev);
    } else if (options.probe_cameras) {
      p = probe_camera(*c, rig.trigger, devices, adopt_current);
    } else {
      p.camera = c->name;
      if (dev) p.device = *dev;
      p.frame_bytes = stored_frame_bytes(*c);
    }
    CameraConfig judged = *c;
    if (adopt_current && !p.pixel_format.empty()) {
      judged.pixel_format = p.pixel_format;
      judged.width = p.width;
      judged.height = p.height;
    }
    out.probes.push_back(std::move(p));
    out.effective.push_back(judged);
  }
  return out;
}

// A frame's bytes: from the settings judged, else what the probe measured.
std::uint64_t frame_bytes(const ProbedCameras& cameras, std::size_t i) {
  const std::uint64_t bytes = stored_frame_bytes(cameras.effective[i]);
  return bytes != 0 ? bytes : cameras.probes[i].frame_bytes;
}

// usbfs: what the USB cameras need.
Check usbfs_check(const ProbedCameras& cameras, const UsbProbe& usb, const DoctorOptions& options) {
  std::vector<UsbStreamNeed> needs;
  for (std::size_t i = 0; i < cameras.configs.size(); ++i) {
    const CameraProbe& p = cameras.probes[i];
    const bool is_usb = (p.device && p.device->is_usb()) ||
                        (!p.device && usb_with_serial(usb.devices, cameras.configs[i]->device));
    if (is_usb) needs.push_back({cameras.configs[i]->name, frame_bytes(cameras, i), options.n_buffers});
  }
  return check_usbfs_memory(read_usbfs_memory_mb(options.sys_root), needs);
}

// GigE: the interfaces that reach a camera, then each camera.
std::vector<Check> gige_checks(const ProbedCameras& cameras, const std::vector<DiscoveredDevice>& devices,
                               const std::vector<NetInterface>& interfaces, const DoctorOptions& options) {
  const NetSysctls sysctls = read_net_sysctls(options.proc_root);
  std::vector<GigeCamera> all_gige;
  for (const auto& d : devices) {
    if (d.is_gige()) all_gige.push_back({d.id, d.serial, d.address, 0});
  }
  std::vector<GigeCamera> rig_gige;
  for (std::size_t i = 0; i < cameras.configs.size(); ++i) {
    const CameraProbe& p = cameras.probes[i];
    if (!p.device || !p.device->is_gige()) continue;
    rig_gige.push_back(
        {cameras.configs[i]->name, p.device->serial, p.device->address, frame_bytes(cameras, i)});
  }
  std::map<std::string, std::vector<GigeCamera>> by_interface;
  for (const auto& g : rig_gige) {
    const auto a = parse_ipv4(g.address);
    if (const NetInterface* i = a ? interface_for(interfaces, a->value) : nullptr)
      by_interface[i->name].push_back(g);
  }
  std::vector<Check> checks;
  for (const auto& i : interfaces) {
    if (auto it = by_interface.find(i.name); it != by_interface.end())
      append(checks, check_gige_interface(i, interfaces, sysctls, it->second));
  }
  for (const auto& g : rig_gige) append(checks, check_gige_camera(g, interfaces, all_gige));
  return checks;
}

// Per rig camera, then their timing together.
std::vector<Check> camera_checks(const ProbedCameras& cameras, const RigConfig& rig, const UsbProbe& usb,
                                 const std::vector<DiscoveredDevice>& devices,
                                 const std::vector<NetInterface>& interfaces) {
  std::vector<Check> checks;
  std::vector<CameraTiming> timings;
  for (std::size_t i = 0; i < cameras.configs.size(); ++i) {
    const CameraProbe& p = cameras.probes[i];
    append(checks, check_rig_camera(cameras.effective[i], rig.trigger, p, usb.devices, devices));
    if (!p.device || !p.opened) continue;
    CameraTiming t;
    t.camera = cameras.configs[i]->name;
    t.exposure_us = p.exposure_us > 0 ? p.exposure_us : cameras.configs[i]->exposure_us;
    t.frame_bytes = p.frame_bytes;
    t.link_bytes_per_s = link_bytes_per_s(p, interfaces, usb.devices);
    if (p.frame_ok) t.measured_ms = p.frame_ms;
    timings.push_back(t);
  }
  append(checks, check_timing(timings, rig.trigger));
  return checks;
}

std::vector<Check> host_checks(const RigConfig& rig, const std::vector<CameraConfig>& effective,
                               const UserFacts& user, const DoctorOptions& options) {
  ServiceUser service = probe_service_user(options.service_user.empty() ? user.name : options.service_user);
  if (!service.exists && !user.name.empty()) service = probe_service_user(user.name);
  return {
      check_storage(probe_storage(rig.storage.root), effective),
      check_socket_dir(probe_dir(std::filesystem::path(rig.daemon.socket).parent_path().string()), service),
      check_rigcal_group(group_exists(kRigcalGroup), user)};
}

// One block per area, in the order of the docs' table; within an area, the order checked.
void sort_by_area(std::vector<Check>& checks) {
  const auto rank = [](const Check& c) {
    static const std::vector<std::string> order = {"usb", "gige", "camera", "host"};
    return std::find(order.begin(), order.end(), c.area) - order.begin();
  };
  std::stable_sort(checks.begin(), checks.end(),
                   [&](const Check& a, const Check& b) { return rank(a) < rank(b); });
}

}  // namespace

RigConfig rig_of_devices(const std::vector<DiscoveredDevice>& devices) {
  RigConfig rig;
  rig.name = "every camera Aravis sees";
  for (const auto& d : devices) {
    CameraConfig c;
    c.name = d.id;
    c.device = d.id;
    c.backend = Backend::kAravis;
    c.exposure_us = 0;
    rig.cameras.push_back(c);
  }
  if (!rig.cameras.empty()) rig.master = rig.cameras.front().name;
  return rig;
}

DoctorReport run_doctor(const std::optional<RigConfig>& given, const DoctorOptions& options,
                        const CameraProber& prober) {
  const UsbProbe usb = probe_usb(options.sys_root, options.dev_root);
  // Discovery waits about a second for GigE answers: only when there is an Aravis camera to find.
  const bool need_aravis =
      !given || std::any_of(given->cameras.begin(), given->cameras.end(),
                            [](const CameraConfig& c) { return c.backend == Backend::kAravis; });
  const std::vector<DiscoveredDevice> devices =
      need_aravis ? discover_devices() : std::vector<DiscoveredDevice>{};
  const RigConfig rig = given ? *given : rig_of_devices(devices);
  const bool adopt_current = !given;

  DoctorReport report;
  std::vector<Check>& checks = report.checks;
  checks.push_back(usb_enumeration_check(usb));
  std::vector<const CameraConfig*> configs = aravis_cameras(rig, checks);
  if (!given && devices.empty() && usb.devices.empty()) checks.push_back(no_camera_check());

  const UserFacts user = probe_current_user();
  const bool rule = udev_rule_installed(options.etc_root);
  for (const auto& d : usb.devices) append(checks, check_usb_device(d, user, rule));

  const ProbedCameras cameras =
      probe_cameras(std::move(configs), rig, devices, options, prober, adopt_current);
  checks.push_back(usbfs_check(cameras, usb, options));
  const std::vector<NetInterface> interfaces = probe_interfaces(options.sys_root, options.proc_root);
  append(checks, gige_checks(cameras, devices, interfaces, options));
  append(checks, camera_checks(cameras, rig, usb, devices, interfaces));
  append(checks, host_checks(rig, cameras.effective, user, options));
  sort_by_area(checks);
  return report;
}

protocol::DoctorReply doctor_reply(const DoctorReport& report) {
  protocol::DoctorReply m;
  for (const auto& c : report.checks) {
    m.checks.push_back({to_string(c.level), c.area, c.subject, c.name, c.message, c.fix, format_check(c)});
  }
  m.errors = report.count(CheckLevel::kError);
  m.warnings = report.count(CheckLevel::kWarning);
  m.exit_code = report.exit_code();
  return m;
}

nlohmann::json report_to_json(const DoctorReport& report) { return doctor_reply(report); }

void log_startup_doctor(const std::string& config_path, const std::string& socket_path,
                        const std::string& session_dir) {
  RigConfig rig;
  try {
    rig = load_rig_config(config_path);
  } catch (const std::exception&) {
    return;
  }
  if (!socket_path.empty()) rig.daemon.socket = socket_path;
  if (!session_dir.empty()) rig.storage.root = session_dir;
  DoctorOptions options;
  options.probe_cameras = false;  // the daemon opens them next and says why one fails
  options.service_user.clear();   // whoever runs the daemon
  const DoctorReport report = run_doctor(rig, options);
  for (const Check& c : report.checks) {
    if (c.level == CheckLevel::kError)
      spdlog::error("doctor: {}", format_check(c));
    else if (c.level == CheckLevel::kWarning)
      spdlog::warn("doctor: {}", format_check(c));
  }
  if (report.exit_code() != 0) {
    spdlog::info("doctor: {} errors, {} warnings (rigcal-doctor --config {} for the whole report)",
                 report.count(CheckLevel::kError), report.count(CheckLevel::kWarning), config_path);
  }
}

}  // namespace rigcal
