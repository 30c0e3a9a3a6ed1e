# The operator GUI rigcal-app: Dear ImGui on GLFW + OpenGL 3. It talks to rigcal-acquire only
# through the control socket (docs/protocol.md).

# Everything that needs no window: the control client, preview decoding, the set analysis,
# coverage, residuals, the guidance and the calibration job (unit-testable without a display).
add_library(rigcal_app_core STATIC
  src/base64.cc
  src/control_client.cc
  src/preview_feed.cc
  src/daemon_state.cc
  src/guidance.cc
  src/set_analyzer.cc
  src/coverage.cc
  src/residuals.cc
  src/calibration_job.cc)
target_include_directories(rigcal_app_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(rigcal_app_core PUBLIC rigcal_calib_pipeline nlohmann_json::nlohmann_json opencv_core opencv_imgproc
  Threads::Threads PRIVATE spdlog::spdlog)
rigcal_target_defaults(rigcal_app_core)

add_executable(rigcal-app
  src/main.cc
  src/app.cc
  src/preview_textures.cc
  src/camera_tile.cc
  src/capture_panel.cc
  src/sets_panel.cc
  src/coverage_panel.cc
  src/calibrate_panel.cc
  src/doctor_panel.cc
  src/guidance_panel.cc
  src/status_bar.cc
  src/screenshot.cc)
target_link_libraries(rigcal-app PRIVATE rigcal_app_core PkgConfig::IMGUI PkgConfig::GLFW OpenGL::GL
  rigcal_version CLI11::CLI11 spdlog::spdlog opencv_imgcodecs)
rigcal_target_defaults(rigcal-app)
install(TARGETS rigcal-app RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
