# The acquisition library rigcal::acquire (camera backends, triggering, session store), the
# daemon rigcal-acquire and the control client rigcal-ctl. Depends on rigcal::calib for the
# shared file formats, never the other way round.

add_library(rigcal_acquire STATIC
  src/camera.cc
  src/pixel_format.cc
  src/action_command.cc
  src/fake_camera.cc
  src/aravis_camera.cc
  src/frame_sync.cc
  src/rig_capture.cc
  src/session_lock.cc
  src/session_store.cc)
target_include_directories(rigcal_acquire PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(rigcal_acquire
  PUBLIC rigcal_calib_formats opencv_core
  PRIVATE PkgConfig::ARAVIS opencv_imgcodecs opencv_imgproc Threads::Threads spdlog::spdlog)
rigcal_target_defaults(rigcal_acquire)
rigcal_declare_component(rigcal_acquire)
add_library(rigcal::acquire ALIAS rigcal_acquire)

# rigcal-doctor's rules (pure functions over plain facts) and the collectors that read libusb,
# /sys, /proc and Aravis (docs/acquisition.md, "Before the first capture").
add_library(rigcal_acquire_doctor STATIC
  src/doctor_checks.cc
  src/sys_value.cc
  src/usb_probe.cc
  src/network_probe.cc
  src/host_probe.cc
  src/camera_probe.cc
  src/doctor.cc)
target_include_directories(rigcal_acquire_doctor PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(rigcal_acquire_doctor
  PUBLIC rigcal_calib_formats nlohmann_json::nlohmann_json
  PRIVATE rigcal_acquire PkgConfig::ARAVIS PkgConfig::LIBUSB spdlog::spdlog)
rigcal_target_defaults(rigcal_acquire_doctor)
rigcal_declare_component(rigcal_acquire_doctor)

# The control protocol and its socket server (no camera code: unit-testable alone).
add_library(rigcal_acquire_control STATIC
  src/base64.cc
  src/protocol_fields.cc
  src/protocol_messages.cc
  src/control_protocol.cc
  src/status_text.cc
  src/control_server.cc)
target_include_directories(rigcal_acquire_control PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(rigcal_acquire_control PUBLIC nlohmann_json::nlohmann_json PRIVATE rigcal_calib_formats)
rigcal_target_defaults(rigcal_acquire_control)
rigcal_declare_component(rigcal_acquire_control)

# The daemon's core: cameras + session + control server + preview/detection pump.
# The live guidance (the live estimate after every set) and auto-capture ride along.
add_library(rigcal_acquire_daemon STATIC src/acquisition_daemon.cc src/daemon_requests.cc src/daemon_capture.cc src/daemon_previews.cc
  src/daemon_auto_capture.cc src/daemon_set_index.cc src/daemon_signals.cc src/daemon_doctor.cc src/set_index.cc
  src/daemon_motion.cc src/auto_capture.cc src/board_motion.cc src/guidance_message.cc src/live_guidance.cc)
target_link_libraries(rigcal_acquire_daemon
  PUBLIC rigcal_acquire rigcal_acquire_control rigcal_calib_detect rigcal_calib_guidance rigcal_calib_formats opencv_core
    TBB::tbb
  PRIVATE rigcal_acquire_doctor PkgConfig::ARAVIS opencv_imgproc Threads::Threads spdlog::spdlog)
rigcal_target_defaults(rigcal_acquire_daemon)
rigcal_declare_component(rigcal_acquire_daemon)

# The daemon under systemd: READY=1 and WATCHDOG=1 pings while it makes progress (sd_notify).
add_library(rigcal_acquire_service STATIC src/service_notify.cc)
target_link_libraries(rigcal_acquire_service
  PUBLIC rigcal_acquire_daemon
  PRIVATE rigcal_acquire_control PkgConfig::LIBSYSTEMD nlohmann_json::nlohmann_json spdlog::spdlog)
rigcal_target_defaults(rigcal_acquire_service)
rigcal_declare_component(rigcal_acquire_service)

add_executable(rigcal-acquire tools/rigcal_acquire.cc)
target_link_libraries(rigcal-acquire PRIVATE rigcal_acquire_service rigcal_acquire_daemon rigcal_acquire_doctor
  rigcal_version CLI11::CLI11 spdlog::spdlog)
rigcal_target_defaults(rigcal-acquire)
rigcal_declare_component(rigcal-acquire)

add_executable(rigcal-doctor tools/rigcal_doctor.cc)
target_link_libraries(rigcal-doctor PRIVATE rigcal_acquire_doctor rigcal_version CLI11::CLI11 spdlog::spdlog)
rigcal_target_defaults(rigcal-doctor)
rigcal_declare_component(rigcal-doctor)

add_executable(rigcal-ctl tools/rigcal_ctl.cc)
target_link_libraries(rigcal-ctl PRIVATE rigcal_acquire_control rigcal_calib_formats rigcal_version CLI11::CLI11)
rigcal_target_defaults(rigcal-ctl)
rigcal_declare_component(rigcal-ctl)
rigcal_install_programs(rigcal-acquire rigcal-ctl rigcal-doctor)
