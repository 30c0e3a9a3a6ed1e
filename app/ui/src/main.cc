// rigcal-app: the operator GUI. Talks to rigcal-acquire through its control socket only
// (docs/protocol.md); see docs/gui.md.

#include <GLFW/glfw3.h>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_opengl3.h>
#include <imgui.h>

#include <csignal>
#include <cstdio>
#include <thread>

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include "app.h"
#include "rigcal/calib/formats/format_error.h"
#include "rigcal/calib/formats/rig_config.h"
#include "rigcal/version.h"
#include "screenshot.h"

namespace {

void glfw_error(int code, const char* what) { spdlog::error("GLFW error {}: {}", code, what); }

}  // namespace

int main(int argc, char** argv) {
  CLI::App cli{"rigcal-app: operator GUI for rigcal-acquire (docs/gui.md)"};
  cli.set_version_flag("--version", std::string("rigcal-app ") + rigcal::kVersion);
  rigcal::app::AppOptions options;
  std::string screenshot;
  int frames = 120;
  int capture_after = -1;
  int calibrate_after = -1;
  int doctor_after = -1;
  int auto_capture_after = -1;
  int wait_auto_captures = 0;
  double max_fps = 60;
  double timeout_s = 60;
  int width = 1600;
  int height = 1000;
  cli.add_option("--config", options.rig_path, "rig.yaml")->required();
  cli.add_option("--socket", options.socket, "control socket (default: daemon.socket of the rig file)");
  cli.add_option("--screenshot", screenshot, "render, save this PNG (and PNG.json with the tile layout), exit");
  cli.add_option("--frames", frames, "with --screenshot: render at least this many frames")->check(CLI::Range(1, 1000000));
  cli.add_option("--capture-after", capture_after, "press the capture button at this frame (tests)")
      ->check(CLI::Range(0, 1000000));
  cli.add_option("--calibrate-after", calibrate_after, "press Calibrate at this frame (tests, screenshots)")
      ->check(CLI::Range(0, 1000000));
  cli.add_option("--tab", options.initial_tab, "side panel shown first")
      ->check(CLI::IsMember({"guidance", "sets", "coverage", "calibrate", "doctor"}));
  cli.add_option("--intrinsic", options.intrinsic_camera, "start in intrinsic capture mode for this camera");
  cli.add_option("--doctor-after", doctor_after, "press Run doctor at this frame (tests, screenshots)")
      ->check(CLI::Range(0, 1000000));
  cli.add_option("--auto-capture-after", auto_capture_after,
                 "tick the auto-capture box at this frame (tests, screenshots)")
      ->check(CLI::Range(0, 1000000));
  cli.add_option("--wait-auto-captures", wait_auto_captures,
                 "with --screenshot: wait until this many auto-captures were announced")
      ->check(CLI::Range(0, 1000000));
  cli.add_option("--timeout", timeout_s, "with --screenshot: stop waiting for previews and sets after this many s")
      ->check(CLI::Range(1.0, 3600.0));
  cli.add_option("--max-fps", max_fps, "frame-rate cap, 0 = uncapped")->check(CLI::Range(0.0, 1000.0));
  cli.add_option("--preview-fps", options.preview_fps, "preview frames per second per camera")
      ->check(CLI::Range(0.1, 30.0));
  cli.add_option("--preview-width", options.preview_width, "preview width in pixels")->check(CLI::Range(16, 4096));
  cli.add_option("--width", width, "window width")->check(CLI::Range(640, 8192));
  cli.add_option("--height", height, "window height")->check(CLI::Range(480, 8192));
  try {
    cli.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return cli.exit(e) == 0 ? 0 : 2;
  }

  rigcal::RigConfig rig;
  try {
    rig = rigcal::load_rig_config(options.rig_path);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rigcal-app: %s\n", e.what());
    return 2;
  }
  if (!options.intrinsic_camera.empty() && rig.camera_index(options.intrinsic_camera) < 0) {
    std::fprintf(stderr, "rigcal-app: --intrinsic %s: no such camera in %s\n", options.intrinsic_camera.c_str(),
                 options.rig_path.c_str());
    return 2;
  }
  std::signal(SIGPIPE, SIG_IGN);
  std::signal(SIGCHLD, SIG_IGN);  // viewers started from the Calibrate panel reap themselves

  glfwSetErrorCallback(glfw_error);
  if (!glfwInit()) {
    std::fprintf(stderr, "rigcal-app: cannot initialise GLFW (no display? run under xvfb-run)\n");
    return 1;
  }
  glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
  glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
  GLFWwindow* window = glfwCreateWindow(width, height, ("rigcal - " + rig.name).c_str(), nullptr, nullptr);
  if (!window) {
    std::fprintf(stderr, "rigcal-app: cannot create an OpenGL 3.3 window\n");
    glfwTerminate();
    return 1;
  }
  glfwMakeContextCurrent(window);
  glfwSwapInterval(screenshot.empty() && max_fps > 0 ? 1 : 0);

  IMGUI_CHECKVERSION();
  ImGui::CreateContext();
  ImGui::GetIO().IniFilename = nullptr;  // fixed layout: nothing to remember
  ImGui::StyleColorsDark();
  ImGui_ImplGlfw_InitForOpenGL(window, true);
  ImGui_ImplOpenGL3_Init("#version 330");

  int status = 0;
  {
    rigcal::app::App app(options, rig);
    app.start();
    using Clock = std::chrono::steady_clock;
    const auto t0 = Clock::now();
    auto previews_at = Clock::time_point{};
    int previews_frame = -1;
    int frame = 0;
    bool calibrate_pressed = false;
    bool doctor_pressed = false;
    bool auto_capture_pressed = false;
    auto next_frame = Clock::now();
    while (!glfwWindowShouldClose(window)) {
      glfwPollEvents();
      ImGui_ImplOpenGL3_NewFrame();
      ImGui_ImplGlfw_NewFrame();
      ImGui::NewFrame();
      if (frame == capture_after) app.capture();
      // Calibrate needs the session's path from the first status reply: press it once known.
      if (calibrate_after >= 0 && frame >= calibrate_after && !calibrate_pressed && !app.status().session.empty()) {
        app.calibrate();
        calibrate_pressed = true;
      }
      if (doctor_after >= 0 && frame >= doctor_after && !doctor_pressed && app.client().connected()) {
        app.run_doctor();
        doctor_pressed = true;
      }
      // The toggle needs the daemon's auto-capture state from a first status reply.
      if (auto_capture_after >= 0 && frame >= auto_capture_after && !auto_capture_pressed &&
          app.auto_capture().known) {
        app.set_auto_capture(true);
        auto_capture_pressed = true;
      }
      app.frame();
      ImGui::Render();
      int fb_w = 0;
      int fb_h = 0;
      glfwGetFramebufferSize(window, &fb_w, &fb_h);
      glViewport(0, 0, fb_w, fb_h);
      const ImVec4 bg = ImGui::GetStyle().Colors[ImGuiCol_WindowBg];  // the main window draws no background
      glClearColor(bg.x, bg.y, bg.z, 1.0f);
      glClear(GL_COLOR_BUFFER_BIT);
      ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
      ++frame;
      if (previews_frame < 0 && app.all_previews_arrived()) {
        previews_frame = frame;
        previews_at = Clock::now();
      }
      if (!screenshot.empty() && frame >= frames) {
        const bool captured = capture_after < 0 || app.capture_state().answered > 0;
        const auto job = app.calibration().state;
        using State = rigcal::app::CalibrationJob::State;
        const bool calibrated = calibrate_after < 0 || job == State::kFailed ||
                                (job == State::kDone && app.residuals().has_value());
        const bool doctored = doctor_after < 0 || (doctor_pressed && !app.doctor().in_flight);
        // A screenshot of the Guidance tab waits for the daemon's guidance.
        const bool guided = options.initial_tab != "guidance" || app.guidance_settled();
        const bool toggled = (auto_capture_after < 0 || (auto_capture_pressed && !app.auto_capture().in_flight)) &&
                             app.auto_capture().announcements >= wait_auto_captures;
        const bool ready =
            app.all_previews_arrived() && captured && calibrated && doctored && guided && toggled && app.sets_settled();
        const double waited = std::chrono::duration<double>(Clock::now() - t0).count();
        if (ready || waited > timeout_s) {
          if (!ready) {
            std::fprintf(stderr, "rigcal-app: gave up waiting after %.0f s (previews %s, capture %s, guidance %s)\n",
                         waited, app.all_previews_arrived() ? "arrived" : "missing",
                         captured ? "answered" : "unanswered", guided ? "arrived" : "missing");
            status = 3;
          }
          std::string error;
          const float scale = ImGui::GetIO().DisplayFramebufferScale.x;
          if (!rigcal::app::save_screenshot(screenshot, fb_w, fb_h, &error) ||
              !rigcal::app::save_layout(screenshot + ".json", fb_w, fb_h, scale, app.tile_rects(), &error)) {
            std::fprintf(stderr, "rigcal-app: %s\n", error.c_str());
            status = 1;
          }
          break;
        }
      }
      glfwSwapBuffers(window);
      if (max_fps > 0) {
        next_frame += std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / max_fps));
        const auto now = Clock::now();
        if (next_frame > now) {
          std::this_thread::sleep_until(next_frame);
        } else {
          next_frame = now;
        }
      }
    }
    const auto end = Clock::now();
    if (previews_frame >= 0 && frame > previews_frame) {
      const double s = std::chrono::duration<double>(end - previews_at).count();
      std::printf("rigcal-app: %d frames in %.2f s with %zu cameras previewing: %.1f fps\n", frame - previews_frame, s,
                  rig.cameras.size(), (frame - previews_frame) / s);
    } else {
      std::printf("rigcal-app: %d frames, previews never arrived from every camera\n", frame);
    }
    if (app.capture_state().requests > 0) {
      std::printf("rigcal-app: capture: %s\n", app.capture_state().message.c_str());
    }
    if (doctor_pressed) {
      const rigcal::app::DoctorState& d = app.doctor();
      if (d.has_result) {
        std::printf("rigcal-app: doctor: %d errors, %d warnings, %zu checks\n", d.result.errors, d.result.warnings,
                    d.result.checks.size());
      } else {
        std::printf("rigcal-app: doctor: no report: %s\n", d.error.c_str());
      }
    }
    if (app.guidance().received) {
      const rigcal::app::Guidance& g = app.guidance().guidance;
      std::string on;
      if (const rigcal::app::PoseSuggestionView* s = app.suggestion()) {
        for (const auto& [camera, outline] : s->outline) on += " " + camera;
      }
      std::printf("rigcal-app: guidance: %s, %d global + %d intrinsic sets, %s, next pose on:%s\n",
                  rigcal::app::to_string(g.state), g.global_sets, g.intrinsic_sets,
                  !g.has_targets ? "no targets" : g.enough ? "enough" : ("limiting " + g.limiting).c_str(),
                  on.empty() ? " none" : on.c_str());
    }
    if (auto_capture_pressed) {
      const rigcal::app::AutoCaptureView& a = app.auto_capture();
      std::printf("rigcal-app: auto-capture: %s%s\n", a.status.enabled ? "on" : "off",
                  a.error.empty() ? "" : (", refused: " + a.error).c_str());
    }
    if (app.auto_capture().announcements > 0) {
      std::printf("rigcal-app: %d auto-captures announced, the last: %s\n", app.auto_capture().announcements,
                  app.auto_capture().announcement.c_str());
    }
  }
  ImGui_ImplOpenGL3_Shutdown();
  ImGui_ImplGlfw_Shutdown();
  ImGui::DestroyContext();
  glfwDestroyWindow(window);
  glfwTerminate();
  return status;
}
