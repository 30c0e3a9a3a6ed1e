# The operator GUI rigcal-app: Dear ImGui on GLFW + OpenGL 3. It talks to rigcal-acquire only
# through the control socket (docs/protocol.md).

# Everything that needs no window: the control client, preview decoding, the set analysis,
# coverage, residuals, the guidance and the calibration job (unit-testable without a display).
add_library(rigcal_app_core STATIC
  core/src/control_client.cc
  core/src/preview_feed.cc
  core/src/daemon_state.cc
  core/src/guidance.cc
  core/src/set_analyzer.cc
  core/src/coverage.cc
  core/src/residuals.cc
  core/src/calibration_job.cc)
target_include_directories(rigcal_app_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/core/include)
target_link_libraries(rigcal_app_core PUBLIC rigcal_calib_pipeline rigcal_acquire_control nlohmann_json::nlohmann_json opencv_core opencv_imgproc
  Threads::Threads PRIVATE spdlog::spdlog)
rigcal_target_defaults(rigcal_app_core)
rigcal_declare_component(rigcal_app_core)

add_executable(rigcal-app
  ui/src/main.cc
  ui/src/app.cc
  ui/src/preview_textures.cc
  ui/src/camera_tile.cc
  ui/src/capture_panel.cc
  ui/src/sets_panel.cc
  ui/src/coverage_panel.cc
  ui/src/calibrate_panel.cc
  ui/src/doctor_panel.cc
  ui/src/guidance_panel.cc
  ui/src/status_bar.cc
  ui/src/screenshot.cc
  ui/src/scripted_run.cc)
target_link_libraries(rigcal-app PRIVATE rigcal_app_core PkgConfig::IMGUI PkgConfig::GLFW OpenGL::GL
  rigcal_version CLI11::CLI11 spdlog::spdlog opencv_imgcodecs)
rigcal_target_defaults(rigcal-app)
rigcal_declare_component(rigcal-app)
rigcal_install_programs(rigcal-app)
