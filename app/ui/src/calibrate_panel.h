#pragma once
// Runs the calibration pipeline on the current session (worker thread) with its progress, then
// shows the result: per-camera RMS, the refractive index n +- sigma, the residual histogram and
// scatter plot, and the paths of the report and exports.

namespace rigcal::app {

class App;
void draw_calibrate_panel(App& app);

}  // namespace rigcal::app
