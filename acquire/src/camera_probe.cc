#include "rigcal/acquire/camera_probe.h"

#include <arv.h>

#include <chrono>

#include "rigcal/acquire/aravis_camera.h"

namespace rigcal {

namespace {

std::string text(const char* s) { return s ? s : ""; }

std::vector<std::string> take_strings(const char** list, guint n) {
  std::vector<std::string> out;
  for (guint i = 0; list && i < n; ++i) out.push_back(text(list[i]));
  g_free(list);
  return out;
}

// What the device offers, read through a connection of our own, closed before AravisCamera opens.
void read_offers(const std::string& id, CameraProbe& p, CameraConfig& adopt, bool adopt_current) {
  GError* err = nullptr;
  ArvCamera* cam = arv_camera_new(id.c_str(), &err);
  if (!cam) {
    p.open_error = err && err->message ? err->message : "arv_camera_new failed";
    g_clear_error(&err);
    return;
  }
  guint n = 0;
  p.pixel_formats = take_strings(arv_camera_dup_available_pixel_formats_as_strings(cam, &n, &err), n);
  g_clear_error(&err);
  n = 0;
  p.trigger_sources = take_strings(arv_camera_dup_available_trigger_sources(cam, &n, &err), n);
  g_clear_error(&err);
  gint lo = 0, hi = 0;
  arv_camera_get_width_bounds(cam, &lo, &hi, &err);
  g_clear_error(&err);
  p.max_width = hi;
  arv_camera_get_height_bounds(cam, &lo, &hi, &err);
  g_clear_error(&err);
  p.max_height = hi;
  if (adopt_current) {
    adopt.pixel_format = text(arv_camera_get_pixel_format_as_string(cam, &err));
    g_clear_error(&err);
    gint x = 0, y = 0, w = 0, h = 0;
    arv_camera_get_region(cam, &x, &y, &w, &h, &err);
    g_clear_error(&err);
    adopt.width = w;
    adopt.height = h;
    if (arv_camera_is_exposure_time_available(cam, &err))
      adopt.exposure_us = arv_camera_get_exposure_time(cam, &err);
    g_clear_error(&err);
    if (arv_camera_is_gain_available(cam, &err)) adopt.gain_db = arv_camera_get_gain(cam, &err);
    g_clear_error(&err);
  }
  g_object_unref(cam);
}

}  // namespace

std::vector<DiscoveredDevice> discover_devices() {
  std::vector<DiscoveredDevice> out;
  std::lock_guard<std::mutex> lock(discovery_mutex());
  arv_update_device_list();
  for (unsigned i = 0; i < arv_get_n_devices(); ++i) {
    out.push_back({text(arv_get_device_id(i)), text(arv_get_device_serial_nbr(i)),
                   text(arv_get_device_model(i)), text(arv_get_device_vendor(i)),
                   text(arv_get_device_protocol(i)), text(arv_get_device_address(i))});
  }
  return out;
}

CameraProbe probe_camera(const CameraConfig& camera, const TriggerConfig& trigger,
                         const std::vector<DiscoveredDevice>& devices, bool adopt_current, bool take_frame) {
  CameraProbe p;
  p.camera = camera.name;
  const DiscoveredDevice* dev = find_device(devices, camera.device);
  if (!dev) return p;
  p.device = *dev;
  CameraConfig config = camera;
  config.backend = Backend::kAravis;
  config.device = dev->id;
  read_offers(dev->id, p, config, adopt_current);
  if (!p.open_error.empty()) return p;
  p.pixel_format = config.pixel_format;
  p.width = config.width;
  p.height = config.height;

  AravisCamera cam(config);
  try {
    cam.open();
  } catch (const CameraError& e) {
    p.open_error = e.what();
    return p;
  }
  p.opened = true;
  try {
    cam.configure(trigger);
    if (dev->is_gige()) p.packet_size = std::stoi(cam.get_feature("GevSCPSPacketSize"));
  } catch (const std::exception& e) {
    p.configure_error = e.what();
  }
  p.exposure_us = config.exposure_us;
  if (!cam.exposure_feature().empty() && cam.exposure_feature() != "ExposureTimeRaw") {
    try {
      p.exposure_us = std::stod(cam.get_feature(cam.exposure_feature()));
    } catch (const std::exception&) {
      // keep the configured value
    }
  }
  p.frame_bytes = stored_frame_bytes(config);
  if (take_frame) {
    p.frame_tried = true;
    try {
      TriggerConfig software = trigger;
      software.mode = TriggerMode::kSoftware;
      cam.configure(software);
      cam.start();
      const auto t0 = std::chrono::steady_clock::now();
      cam.trigger(TriggerPurpose::kPreview);
      const auto deadline = t0 + std::chrono::milliseconds(trigger.timeout_ms);
      std::optional<Frame> f;
      while (!f && std::chrono::steady_clock::now() < deadline) {
        f = cam.pop_frame(std::chrono::duration_cast<std::chrono::milliseconds>(
            deadline - std::chrono::steady_clock::now()));
        if (!cam.connected()) break;
      }
      p.frame_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      if (!f) {
        p.frame_status = cam.connected() ? "no frame arrived" : "connection lost: " + cam.last_error();
      } else {
        p.frame_ok = f->status == FrameStatus::kSuccess;
        p.frame_status = to_string(f->status);
        if (p.frame_ok) p.frame_bytes = f->image.total() * f->image.elemSize();
      }
    } catch (const std::exception& e) {
      p.frame_status = e.what();
    }
  }
  cam.close();
  return p;
}

}  // namespace rigcal
