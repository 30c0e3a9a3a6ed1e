# Acquisition library and daemon tests.

rigcal_add_test(rig_capture_test SOURCES rig_capture_test.cc LIBS rigcal::acquire LABELS "acquire;unit")
rigcal_add_test(session_store_test SOURCES session_store_test.cc LIBS rigcal::acquire LABELS "acquire;unit")
rigcal_add_test(set_index_test SOURCES set_index_test.cc LIBS rigcal_acquire_daemon LABELS "acquire;unit")
rigcal_add_test(board_motion_test SOURCES board_motion_test.cc LIBS rigcal_acquire_daemon LABELS "acquire;unit")
rigcal_add_test(auto_capture_test SOURCES auto_capture_test.cc LIBS rigcal_acquire_daemon LABELS "acquire;unit")
rigcal_add_test(action_command_test SOURCES action_command_test.cc LIBS rigcal::acquire LABELS "acquire;integration")
rigcal_add_test(aravis_camera_test COST 35 SOURCES aravis_camera_test.cc LIBS rigcal::acquire PkgConfig::ARAVIS LABELS "acquire;integration;slow")
rigcal_add_test(control_protocol_test SOURCES control_protocol_test.cc LIBS rigcal_acquire_control LABELS "acquire;unit")
rigcal_add_test(status_text_test SOURCES status_text_test.cc LIBS rigcal_acquire_control LABELS "acquire;unit")
rigcal_add_test(protocol_messages_test SOURCES protocol_messages_test.cc LIBS rigcal_acquire_control rigcal_acquire_daemon rigcal_acquire_doctor LABELS "acquire;unit")
rigcal_add_test(guidance_message_test SOURCES guidance_message_test.cc LIBS rigcal_acquire_daemon LABELS "acquire;unit")
rigcal_add_test(control_server_test SOURCES control_server_test.cc LIBS rigcal_acquire_control rigcal::acquire LABELS "acquire;unit")
# 100 SIGKILLed writer processes: seconds in the release pass, over five minutes under ASan, where it
# adds nothing (the property is what reaches the disk), hence "slow": not in the sanitizer pass.
rigcal_add_test(session_crash_test SOURCES session_crash_test.cc LIBS rigcal::acquire LABELS "acquire;integration;slow")
# Runs the real rigcal-acquire and rigcal-ctl binaries.
rigcal_add_test(acquisition_daemon_test COST 50 SOURCES acquisition_daemon_test.cc
  LIBS rigcal_acquire_control rigcal_calib_formats PkgConfig::ARAVIS opencv_imgcodecs opencv_imgproc
  LABELS "acquire;integration;slow" TIMEOUT 900)
target_compile_definitions(acquisition_daemon_test PRIVATE
  RIGCAL_ACQUIRE_BIN="$<TARGET_FILE:rigcal-acquire>" RIGCAL_CTL_BIN="$<TARGET_FILE:rigcal-ctl>"
  RIGCAL_SIM_BIN="$<TARGET_FILE:rigcal-sim>" RIGCAL_RUN_BIN="$<TARGET_FILE:rigcal-run>")
add_dependencies(acquisition_daemon_test rigcal-acquire rigcal-ctl rigcal-sim rigcal-run)
rigcal_add_test(pixel_format_test SOURCES pixel_format_test.cc LIBS rigcal::acquire LABELS "acquire;unit")
# rigcal-doctor's rules from recorded sysfs/procfs trees (data/doctor/) and plain facts.
rigcal_add_test(doctor_checks_test SOURCES doctor_checks_test.cc LIBS rigcal_acquire_doctor LABELS "acquire;unit")
# The rigcal-doctor binary (and rigcal-acquire's start-up report) against stock Aravis emulators in a
# network namespace (root).
rigcal_add_test(rigcal_doctor_test SOURCES rigcal_doctor_test.cc LIBS nlohmann_json::nlohmann_json rigcal_calib_formats opencv_core
  LABELS "acquire;integration" TIMEOUT 300)
target_compile_definitions(rigcal_doctor_test PRIVATE RIGCAL_DOCTOR_BIN="$<TARGET_FILE:rigcal-doctor>"
  RIGCAL_ACQUIRE_BIN="$<TARGET_FILE:rigcal-acquire>" RIGCAL_CTL_BIN="$<TARGET_FILE:rigcal-ctl>")
add_dependencies(rigcal_doctor_test rigcal-doctor rigcal-acquire rigcal-ctl)
# The daemon in-process over fake cameras with injected faults (no binaries, no emulators).
rigcal_add_test(daemon_faults_test SOURCES daemon_faults_test.cc
  LIBS rigcal_acquire_daemon LABELS "acquire;integration")
# The daemon's READY=1 and watchdog pings through a fake NOTIFY_SOCKET, with its loops stalled by test hooks.
rigcal_add_test(service_notify_test SOURCES service_notify_test.cc
  LIBS rigcal_acquire_service LABELS "acquire;integration")
target_compile_definitions(service_notify_test PRIVATE RIGCAL_ACQUIRE_BIN="$<TARGET_FILE:rigcal-acquire>")
add_dependencies(service_notify_test rigcal-acquire)
# The live guidance and the simulated operator, in-process over fake cameras showing the simulator's frames.
rigcal_add_test(daemon_guidance_test SOURCES daemon_guidance_test.cc
  LIBS rigcal_acquire_daemon rigcal_calib_sim opencv_imgcodecs LABELS "acquire;integration" TIMEOUT 600)
# Motion at capture: a replay of a sliding, then still board.
rigcal_add_test(daemon_motion_test SOURCES daemon_motion_test.cc
  LIBS rigcal_acquire_daemon rigcal_calib_sim opencv_imgcodecs LABELS "acquire;integration" TIMEOUT 300)
rigcal_add_test(daemon_auto_capture_test COST 30 SOURCES daemon_auto_capture_test.cc
  LIBS rigcal_acquire_daemon rigcal_calib_sim opencv_imgcodecs LABELS "acquire;integration" TIMEOUT 600)
# The soak: 100 sets in the normal pass, 2000 in the slow one (the same binary).
rigcal_add_test(daemon_soak_test SOURCES daemon_soak_test.cc
  LIBS rigcal_acquire_daemon opencv_imgcodecs opencv_imgproc LABELS "acquire;integration")
add_test(NAME daemon_soak_long_test COMMAND daemon_soak_test)
set_tests_properties(daemon_soak_long_test PROPERTIES
  LABELS "acquire;integration;slow" TIMEOUT 900 COST 120 ENVIRONMENT RIGCAL_SOAK_SETS=2000)

# The threaded acquisition code under ThreadSanitizer (scripts/test builds only these, with
# RIGCAL_TSAN): capture, the control server and protocol, the session store, the daemon in-process.
set(RIGCAL_THREAD_TESTS rig_capture_test control_server_test control_protocol_test session_store_test
  auto_capture_test board_motion_test daemon_guidance_test daemon_auto_capture_test daemon_motion_test daemon_faults_test daemon_soak_test service_notify_test)
add_custom_target(acquire_thread_tests DEPENDS ${RIGCAL_THREAD_TESTS})
set_property(TEST ${RIGCAL_THREAD_TESTS} APPEND PROPERTY LABELS threads)
