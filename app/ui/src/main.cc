// rigcal-app: the operator GUI. Talks to rigcal-acquire through its control socket only
// (docs/protocol.md); see docs/gui.md.

#include <GLFW/glfw3.h>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_opengl3.h>
#include <imgui.h>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <optional>
#include <thread>

#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include "app.h"
#include "rigcal/calib/formats/rig_config.h"
#include "rigcal/version.h"
#include "screenshot.h"
#include "scripted_run.h"

namespace {

struct CommandLine {
  rigcal::app::AppOptions app;
  rigcal::app::Script script;
  double max_fps = 60;
  int width = 1600;
  int height = 1000;
};

// The parsed command line, or the exit code CLI11 asks for (0 for --help and --version).
std::optional<CommandLine> parse_command_line(int argc, char** argv, int* exit_code) {
  CLI::App cli{"rigcal-app: operator GUI for rigcal-acquire (docs/gui.md)"};
  cli.set_version_flag("--version", std::string("rigcal-app ") + rigcal::kVersion);
  CommandLine c;
  rigcal::app::Script& s = c.script;
  cli.add_option("--config", c.app.rig_path, "rig.yaml")->required();
  cli.add_option("--socket", c.app.socket, "control socket (default: daemon.socket of the rig file)");
  cli.add_option("--screenshot", s.screenshot,
                 "render, save this PNG (and PNG.json with the tile layout), exit");
  cli.add_option("--frames", s.frames, "with --screenshot: render at least this many frames")
      ->check(CLI::Range(1, 1000000));
  cli.add_option("--capture-after", s.capture_after, "press the capture button at this frame (tests)")
      ->check(CLI::Range(0, 1000000));
  cli.add_option("--calibrate-after", s.calibrate_after, "press Calibrate at this frame (tests, screenshots)")
      ->check(CLI::Range(0, 1000000));
  cli.add_option("--tab", c.app.initial_tab, "side panel shown first")
      ->check(CLI::IsMember({"guidance", "sets", "coverage", "calibrate", "doctor"}));
  cli.add_option("--intrinsic", c.app.intrinsic_camera, "start in intrinsic capture mode for this camera");
  cli.add_option("--doctor-after", s.doctor_after, "press Run doctor at this frame (tests, screenshots)")
      ->check(CLI::Range(0, 1000000));
  cli.add_option("--auto-capture-after", s.auto_capture_after,
                 "tick the auto-capture box at this frame (tests, screenshots)")
      ->check(CLI::Range(0, 1000000));
  cli.add_option("--wait-auto-captures", s.wait_auto_captures,
                 "with --screenshot: wait until this many auto-captures were announced")
      ->check(CLI::Range(0, 1000000));
  cli.add_option("--timeout", s.timeout_s,
                 "with --screenshot: stop waiting for previews and sets after this many s")
      ->check(CLI::Range(1.0, 3600.0));
  cli.add_option("--max-fps", c.max_fps, "frame-rate cap, 0 = uncapped")->check(CLI::Range(0.0, 1000.0));
  cli.add_option("--preview-fps", c.app.preview_fps, "preview frames per second per camera")
      ->check(CLI::Range(0.1, 30.0));
  cli.add_option("--preview-width", c.app.preview_width, "preview width in pixels")
      ->check(CLI::Range(16, 4096));
  cli.add_option("--width", c.width, "window width")->check(CLI::Range(640, 8192));
  cli.add_option("--height", c.height, "window height")->check(CLI::Range(480, 8192));
  try {
    cli.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    *exit_code = cli.exit(e) == 0 ? 0 : 2;
    return std::nullopt;
  }
  return c;
}

// The rig file, with --intrinsic checked against it; nullopt after printing why.
std::optional<rigcal::RigConfig> load_rig(const CommandLine& c) {
  rigcal::RigConfig rig;
  try {
    rig = rigcal::load_rig_config(c.app.rig_path);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rigcal-app: %s\n", e.what());
    return std::nullopt;
  }
  if (!c.app.intrinsic_camera.empty() && rig.camera_index(c.app.intrinsic_camera) < 0) {
    std::fprintf(stderr, "rigcal-app: --intrinsic %s: no such camera in %s\n", c.app.intrinsic_camera.c_str(),
                 c.app.rig_path.c_str());
    return std::nullopt;
  }
  return rig;
}

void glfw_error(int code, const char* what) { spdlog::error("GLFW error {}: {}", code, what); }

// An OpenGL 3.3 core window with Dear ImGui on it; nullptr after printing why.
GLFWwindow* open_window(const CommandLine& c, const std::string& title) {
  glfwSetErrorCallback(glfw_error);
  if (!glfwInit()) {
    std::fprintf(stderr, "rigcal-app: cannot initialise GLFW (no display? run under xvfb-run)\n");
    return nullptr;
  }
  glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
  glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
  GLFWwindow* window = glfwCreateWindow(c.width, c.height, title.c_str(), nullptr, nullptr);
  if (!window) {
    std::fprintf(stderr, "rigcal-app: cannot create an OpenGL 3.3 window\n");
    glfwTerminate();
    return nullptr;
  }
  glfwMakeContextCurrent(window);
  glfwSwapInterval(c.script.screenshot.empty() && c.max_fps > 0 ? 1 : 0);
  IMGUI_CHECKVERSION();
  ImGui::CreateContext();
  ImGui::GetIO().IniFilename = nullptr;  // fixed layout: nothing to remember
  ImGui::StyleColorsDark();
  ImGui_ImplGlfw_InitForOpenGL(window, true);
  ImGui_ImplOpenGL3_Init("#version 330");
  return window;
}

void close_window(GLFWwindow* window) {
  ImGui_ImplOpenGL3_Shutdown();
  ImGui_ImplGlfw_Shutdown();
  ImGui::DestroyContext();
  glfwDestroyWindow(window);
  glfwTerminate();
}

// Draws one frame of the app into the back buffer; returns the framebuffer's size.
void draw_frame(GLFWwindow* window, rigcal::app::App& app, rigcal::app::ScriptedRun& script, int frame,
                int* fb_w, int* fb_h) {
  glfwPollEvents();
  ImGui_ImplOpenGL3_NewFrame();
  ImGui_ImplGlfw_NewFrame();
  ImGui::NewFrame();
  script.press_due_buttons(app, frame);
  app.frame();
  ImGui::Render();
  glfwGetFramebufferSize(window, fb_w, fb_h);
  glViewport(0, 0, *fb_w, *fb_h);
  const ImVec4 bg = ImGui::GetStyle().Colors[ImGuiCol_WindowBg];  // the main window draws no background
  glClearColor(bg.x, bg.y, bg.z, 1.0f);
  glClear(GL_COLOR_BUFFER_BIT);
  ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
}

// The screenshot and its tile layout; 0, or 1 after printing why.
int save_screenshot_and_layout(rigcal::app::App& app, const std::string& path, int fb_w, int fb_h) {
  std::string error;
  const float scale = ImGui::GetIO().DisplayFramebufferScale.x;
  if (!rigcal::app::save_screenshot(path, fb_w, fb_h, &error) ||
      !rigcal::app::save_layout(path + ".json", fb_w, fb_h, scale, app.tile_rects(), &error)) {
    std::fprintf(stderr, "rigcal-app: %s\n", error.c_str());
    return 1;
  }
  return 0;
}

// The frame loop until the window closes or the script's screenshot is taken; the exit status.
int run(GLFWwindow* window, const CommandLine& c, rigcal::app::App& app) {
  using Clock = std::chrono::steady_clock;
  rigcal::app::ScriptedRun script(c.script);
  int status = 0;
  int frame = 0;
  auto next_frame = Clock::now();
  while (!glfwWindowShouldClose(window)) {
    int fb_w = 0;
    int fb_h = 0;
    draw_frame(window, app, script, frame, &fb_w, &fb_h);
    ++frame;
    script.note_frame(app, frame);
    if (script.screenshot_due(app, frame)) {
      status = script.gave_up() ? 3 : 0;
      if (save_screenshot_and_layout(app, c.script.screenshot, fb_w, fb_h) != 0) status = 1;
      break;
    }
    glfwSwapBuffers(window);
    if (c.max_fps > 0) {
      next_frame +=
          std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / c.max_fps));
      const auto now = Clock::now();
      if (next_frame > now) {
        std::this_thread::sleep_until(next_frame);
      } else {
        next_frame = now;
      }
    }
  }
  script.print_summary(app, frame);
  return status;
}

}  // namespace

int main(int argc, char** argv) {
  int exit_code = 0;
  const std::optional<CommandLine> c = parse_command_line(argc, argv, &exit_code);
  if (!c) return exit_code;
  const std::optional<rigcal::RigConfig> rig = load_rig(*c);
  if (!rig) return 2;
  std::signal(SIGPIPE, SIG_IGN);
  std::signal(SIGCHLD, SIG_IGN);  // viewers started from the Calibrate panel reap themselves
  GLFWwindow* window = open_window(*c, "rigcal - " + rig->name);
  if (!window) return 1;
  int status = 0;
  {
    rigcal::app::App app(c->app, *rig);
    app.start();
    status = run(window, *c, app);
  }
  close_window(window);
  return status;
}
