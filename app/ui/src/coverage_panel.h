#pragma once
// Per camera: a heat map of where corners fell on the image over the captured sets, the view
// counts, the spread of board tilts and the readiness verdict (thresholds: docs/gui.md).

namespace rigcal::app {

class App;
void draw_coverage_panel(App& app);

}  // namespace rigcal::app
