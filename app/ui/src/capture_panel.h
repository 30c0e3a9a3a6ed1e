#pragma once
// Capture controls: global or intrinsic mode (with the camera for intrinsic sets), the capture
// button (also the space key) and the daemon's answer, a refusal shown with its reason.

namespace rigcal::app {

class App;
void draw_capture_panel(App& app);

}  // namespace rigcal::app
