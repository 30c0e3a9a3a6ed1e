#pragma once
// The bottom line: connection to the daemon, trigger mode, per-camera connected / fps / dropped
// frames, and the UI's own frame rate.

namespace rigcal::app {

class App;
void draw_status_bar(App& app);

}  // namespace rigcal::app
