#pragma once
// The Guidance tab: the daemon's live uncertainty after every committed set against the rig
// file's targets (each figure green when met, orange when not), "ENOUGH" or what holds the
// session back, the trend over the sets captured, the suggested next pose's predicted figures and
// the auto-capture state.

#include <imgui.h>

namespace rigcal::app {

class App;

// Colours of met / not-met figures, also what the GUI test looks for in a screenshot.
inline const ImVec4 kMetColour = ImVec4(0.4f, 1.0f, 0.4f, 1.0f);
inline const ImVec4 kNotMetColour = ImVec4(1.0f, 0.6f, 0.2f, 1.0f);

void draw_guidance_panel(App& app);

}  // namespace rigcal::app
