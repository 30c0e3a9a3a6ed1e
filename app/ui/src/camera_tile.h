#pragma once
// A tile per camera: the live preview with the daemon's board detection drawn over it (green
// corners with the origin and the i / j axes when the whole board is found, red with the reason
// otherwise), the suggested next board pose as an orange outline (docs/gui.md) and the camera's
// exposure and gain controls.

#include <imgui.h>

#include "rigcal/calib/formats/rig_config.h"

namespace rigcal::app {

class App;

// Overlay colours, also what the GUI test looks for in a screenshot.
inline constexpr ImU32 kFoundColour = IM_COL32(0, 255, 0, 255);
inline constexpr ImU32 kNotFoundColour = IM_COL32(255, 40, 40, 255);
inline constexpr ImU32 kOriginColour = IM_COL32(255, 220, 0, 255);
inline constexpr ImU32 kAxisIColour = IM_COL32(255, 60, 255, 255);
inline constexpr ImU32 kAxisJColour = IM_COL32(0, 200, 255, 255);
inline constexpr ImU32 kSuggestionColour = IM_COL32(255, 130, 0, 255);

// Every camera of the rig in a grid filling the current child window.
void draw_camera_tiles(App& app);
void draw_camera_tile(App& app, const CameraConfig& camera, ImVec2 size);

}  // namespace rigcal::app
