#pragma once
// The captured sets, newest first: thumbnails per camera with the detected corners, the
// daemon's per-frame quality and the board tilt and sharpness found here; deleting a set asks
// for confirmation first.

namespace rigcal::app {

class App;
void draw_sets_panel(App& app);

}  // namespace rigcal::app
