#pragma once
// rigcal-app driven without a person: the buttons the tests and the documentation's screenshots
// press at given frames, the moment everything asked for has arrived, and the summary printed at
// exit (docs/gui.md, "Screenshots and tests").

#include <chrono>
#include <string>

#include "app.h"

namespace rigcal::app {

struct Script {
  std::string screenshot;  // empty: an interactive session
  int frames = 120;        // with a screenshot: render at least this many frames
  int capture_after = -1;  // -1: never
  int calibrate_after = -1;
  int doctor_after = -1;
  int auto_capture_after = -1;
  int wait_auto_captures = 0;
  double timeout_s = 60;
};

class ScriptedRun {
 public:
  explicit ScriptedRun(Script script) : script_(std::move(script)), start_(Clock::now()) {}

  // Presses what is due at this frame; call after ImGui::NewFrame, before App::frame.
  void press_due_buttons(App& app, int frame);
  // After a frame was drawn: notes when the previews first all arrived.
  void note_frame(const App& app, int frame);
  // With a screenshot: everything asked for has arrived, or the timeout has passed (then
  // gave_up() is true and the reason went to stderr).
  bool screenshot_due(const App& app, int frame);
  bool gave_up() const { return gave_up_; }
  // What happened, on stdout: frame rate once the previews arrived, the capture, the doctor, the
  // guidance, auto-capture. The tests read these lines.
  void print_summary(const App& app, int frames_drawn) const;

 private:
  using Clock = std::chrono::steady_clock;
  Script script_;
  Clock::time_point start_;
  Clock::time_point previews_at_{};
  int previews_frame_ = -1;
  bool calibrate_pressed_ = false;
  bool doctor_pressed_ = false;
  bool auto_capture_pressed_ = false;
  bool gave_up_ = false;
};

}  // namespace rigcal::app
