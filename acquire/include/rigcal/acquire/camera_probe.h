#pragma once
// Collector for rigcal-doctor's camera rules, through Aravis: what discovery lists, and for one
// rig camera what the device offers (pixel formats, size bounds, trigger sources), whether the
// rig file's settings are accepted, and one software-triggered test frame.

#include <string>
#include <vector>

#include "rigcal/acquire/doctor_checks.h"

namespace rigcal {

std::vector<DiscoveredDevice> discover_devices();

// Opens the camera (as AravisCamera does), reads its answers, configures it from `camera` with
// the rig's trigger (recording a refusal), then takes one frame by TriggerSoftware within
// trigger.timeout_ms and closes it. With adopt_current the camera's own pixel format, size and
// exposure are kept (rigcal-doctor without a rig file).
CameraProbe probe_camera(const CameraConfig& camera, const TriggerConfig& trigger,
                         const std::vector<DiscoveredDevice>& devices, bool adopt_current,
                         bool take_frame = true);

}  // namespace rigcal
