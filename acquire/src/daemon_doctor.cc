// The control protocol's doctor request (docs/protocol.md): rigcal-doctor's report made by the
// daemon, which owns the cameras. USB, GigE and host facts are collected as rigcal-doctor does;
// each camera is judged from the daemon's own connection to it and one preview-purpose frame
// taken through it, instead of being opened a second time.

#include "rigcal/acquire/acquisition_daemon.h"
#include "rigcal/acquire/doctor.h"

namespace rigcal {

using nlohmann::json;

json AcquisitionDaemon::doctor(const Request& req) {
  const std::vector<CameraStatus> statuses = capture_->status();
  RigConfig rig = rig_;
  rig.daemon.socket = server_->path();
  rig.storage.root = store_->dir();
  DoctorOptions options;
  options.service_user.clear();  // the daemon's own user

  const CameraProber prober = [&](const CameraConfig& camera, const DiscoveredDevice* device) {
    CameraProbe p;
    p.camera = camera.name;
    if (device) p.device = *device;
    const int index = rig_.camera_index(camera.name);
    if (index < 0) return p;
    const auto i = static_cast<std::size_t>(index);
    p.pixel_format = camera.pixel_format;
    p.width = camera.width;
    p.height = camera.height;
    p.frame_bytes = stored_frame_bytes(camera);
    if (i >= statuses.size() || !statuses[i].connected) {
      p.open_error =
          "the daemon has lost it: " + (i < statuses.size() ? statuses[i].last_error : std::string("?"));
      return p;
    }
    // Open and configured at start: what the device offers was accepted then.
    p.opened = true;
    {
      std::lock_guard<std::mutex> lock(state_mutex_);
      p.exposure_us = cameras_[i].exposure_us;
    }
    if (!p.device) {
      // Reached by address or id that discovery did not list (routed elsewhere): still this camera.
      p.device = DiscoveredDevice{camera.device, statuses[i].serial, "", "", "", ""};
    }
    ++captures_waiting_;
    CapturedSet set;
    {
      std::lock_guard<std::mutex> rig_lock(rig_mutex_);
      --captures_waiting_;
      if (p.device->is_gige()) {
        try {
          p.packet_size = std::stoi(capture_->camera(i).get_feature("GevSCPSPacketSize"));
        } catch (const std::exception&) {
          p.packet_size = 0;
        }
      }
      set = capture_->capture(camera.name, TriggerPurpose::kPreview);
    }
    p.frame_tried = true;
    p.frame_ok = set.complete;
    p.frame_status = set.complete ? "success" : set.reason;
    if (set.complete) p.frame_ms = static_cast<double>(set.received_time_ns - set.trigger_time_ns) / 1e6;
    return p;
  };
  return ok_reply(req.id, doctor_reply(run_doctor(rig, options, prober)));
}

}  // namespace rigcal
