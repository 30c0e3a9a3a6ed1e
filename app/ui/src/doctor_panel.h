#pragma once
// The Doctor tab: rigcal-doctor's report, made on demand by the daemon (which owns the cameras)
// through the control protocol's doctor request: one line per check — USB ports, GigE
// interfaces, each camera, the host — coloured by verdict, with what to do.

namespace rigcal::app {

class App;
void draw_doctor_panel(App& app);

}  // namespace rigcal::app
