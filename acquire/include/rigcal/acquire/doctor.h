#pragma once
// rigcal-doctor: collects the facts (usb_probe.h, network_probe.h, host_probe.h,
// camera_probe.h) and applies the rules (doctor_checks.h) for a rig file's cameras, or for every
// camera Aravis sees. rigcal-acquire runs it at start (without opening cameras) and for the
// protocol's doctor request (with the cameras it owns).

#include <functional>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "rigcal/acquire/doctor_checks.h"
#include "rigcal/acquire/doctor_reply.h"
#include "rigcal/calib/formats/rig_config.h"

namespace rigcal {

struct DoctorOptions {
  std::string sys_root = "/sys";
  std::string proc_root = "/proc";
  std::string dev_root = "/dev";
  std::string etc_root = "/etc";
  // The daemon's user (config/rigcal-acquire.service); empty: this process's user. Missing: this
  // process's user too (who would run rigcal-acquire by hand).
  std::string service_user = "rigcal";
  bool probe_cameras = true;  // open each camera and take a test frame
  int n_buffers = 8;          // stream buffers per camera (AravisCamera's)
};

// How a camera is probed: by default probe_camera(); the daemon, which owns the cameras, asks
// its own. `device` is the discovered device the camera's `device` names, or null.
using CameraProber = std::function<CameraProbe(const CameraConfig& camera, const DiscoveredDevice* device)>;

// A rig of every device Aravis lists (name and device: its id), keeping each camera's settings.
RigConfig rig_of_devices(const std::vector<DiscoveredDevice>& devices);

// With rig: its Aravis cameras (fake ones are skipped); without: every camera Aravis sees.
DoctorReport run_doctor(const std::optional<RigConfig>& rig, const DoctorOptions& options,
                        const CameraProber& prober = {});

// The report as the doctor reply carries it and rigcal-doctor --json prints it.
protocol::DoctorReply doctor_reply(const DoctorReport& report);
nlohmann::json report_to_json(const DoctorReport& report);

// rigcal-acquire at start: the checks of the rig file at config_path that need no open camera,
// for the socket and session it will use; the errors and warnings, logged. A rig file that does
// not load is left to the daemon to report.
void log_startup_doctor(const std::string& config_path, const std::string& socket_path,
                        const std::string& session_dir);

}  // namespace rigcal
