#include "scripted_run.h"

#include <cstdio>

namespace rigcal::app {

void ScriptedRun::press_due_buttons(App& app, int frame) {
  if (frame == script_.capture_after) app.capture();
  // Calibrate needs the session's path from the first status reply: press it once known.
  if (script_.calibrate_after >= 0 && frame >= script_.calibrate_after && !calibrate_pressed_ &&
      !app.status().session.empty()) {
    app.calibrate();
    calibrate_pressed_ = true;
  }
  if (script_.doctor_after >= 0 && frame >= script_.doctor_after && !doctor_pressed_ &&
      app.client().connected()) {
    app.run_doctor();
    doctor_pressed_ = true;
  }
  // The toggle needs the daemon's auto-capture state from a first status reply.
  if (script_.auto_capture_after >= 0 && frame >= script_.auto_capture_after && !auto_capture_pressed_ &&
      app.auto_capture().known) {
    app.set_auto_capture(true);
    auto_capture_pressed_ = true;
  }
}

void ScriptedRun::note_frame(const App& app, int frame) {
  if (previews_frame_ < 0 && app.all_previews_arrived()) {
    previews_frame_ = frame;
    previews_at_ = Clock::now();
  }
}

bool ScriptedRun::screenshot_due(const App& app, int frame) {
  if (script_.screenshot.empty() || frame < script_.frames) return false;
  const bool captured = script_.capture_after < 0 || app.capture_state().answered > 0;
  const auto job = app.calibration().state;
  using State = CalibrationJob::State;
  const bool calibrated = script_.calibrate_after < 0 || job == State::kFailed ||
                          (job == State::kDone && app.residuals().has_value());
  const bool doctored = script_.doctor_after < 0 || (doctor_pressed_ && !app.doctor().in_flight);
  // A screenshot of the Guidance tab waits for the daemon's guidance.
  const bool guided = app.options().initial_tab != "guidance" || app.guidance_settled();
  const bool toggled =
      (script_.auto_capture_after < 0 || (auto_capture_pressed_ && !app.auto_capture().in_flight)) &&
      app.auto_capture().announcements >= script_.wait_auto_captures;
  const bool ready = app.all_previews_arrived() && captured && calibrated && doctored && guided && toggled &&
                     app.sets_settled();
  const double waited = std::chrono::duration<double>(Clock::now() - start_).count();
  if (ready) return true;
  if (waited <= script_.timeout_s) return false;
  std::fprintf(stderr, "rigcal-app: gave up waiting after %.0f s (previews %s, capture %s, guidance %s)\n",
               waited, app.all_previews_arrived() ? "arrived" : "missing",
               captured ? "answered" : "unanswered", guided ? "arrived" : "missing");
  gave_up_ = true;
  return true;
}

void ScriptedRun::print_summary(const App& app, int frames_drawn) const {
  if (previews_frame_ >= 0 && frames_drawn > previews_frame_) {
    const double s = std::chrono::duration<double>(Clock::now() - previews_at_).count();
    std::printf("rigcal-app: %d frames in %.2f s with %zu cameras previewing: %.1f fps\n",
                frames_drawn - previews_frame_, s, app.rig().cameras.size(),
                (frames_drawn - previews_frame_) / s);
  } else {
    std::printf("rigcal-app: %d frames, previews never arrived from every camera\n", frames_drawn);
  }
  if (app.capture_state().requests > 0) {
    std::printf("rigcal-app: capture: %s\n", app.capture_state().message.c_str());
  }
  if (doctor_pressed_) {
    const DoctorState& d = app.doctor();
    if (d.has_result) {
      std::printf("rigcal-app: doctor: %d errors, %d warnings, %zu checks\n", d.result.errors,
                  d.result.warnings, d.result.checks.size());
    } else {
      std::printf("rigcal-app: doctor: no report: %s\n", d.error.c_str());
    }
  }
  if (app.guidance().received) {
    const Guidance& g = app.guidance().guidance;
    std::string on;
    if (const PoseSuggestionView* s = app.suggestion()) {
      for (const auto& [camera, outline] : s->outline) on += " " + camera;
    }
    const std::string verdict = g.state == GuidanceState::kRejected ? g.rejection
                                : !g.has_targets                    ? "no targets"
                                : g.enough                          ? "enough"
                                                                    : "limiting " + g.limiting;
    std::printf("rigcal-app: guidance: %s, %d global + %d intrinsic sets, %s, next pose on:%s\n",
                to_string(g.state), g.global_sets, g.intrinsic_sets, verdict.c_str(),
                on.empty() ? " none" : on.c_str());
  }
  if (auto_capture_pressed_) {
    const AutoCaptureView& a = app.auto_capture();
    std::printf("rigcal-app: auto-capture: %s%s\n", a.status.enabled ? "on" : "off",
                a.error.empty() ? "" : (", refused: " + a.error).c_str());
  }
  if (app.auto_capture().announcements > 0) {
    std::printf("rigcal-app: %d auto-captures announced, the last: %s\n", app.auto_capture().announcements,
                app.auto_capture().announcement.c_str());
  }
}

}  // namespace rigcal::app
