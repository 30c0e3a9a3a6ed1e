# Benchmarks (Google Benchmark, or bench tools that print figures). Built in CI, run by hand:
# the figures they print are the ones quoted in docs/.
foreach(bench refractive_projection_bench rig_calibration_bench)
  add_executable(${bench} ${bench}.cc)
  target_include_directories(${bench} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_link_libraries(${bench} PRIVATE rigcal_calib_solve benchmark::benchmark)
  rigcal_target_defaults(${bench})
endforeach()

# The smallest camera move the solve finds, at the paper rig's noise (prints a table).
add_executable(camera_move_bench camera_move_bench.cc)
target_include_directories(camera_move_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(camera_move_bench PRIVATE rigcal_calib_solve)
rigcal_target_defaults(camera_move_bench)

add_executable(board_renderer_bench board_renderer_bench.cc)
target_link_libraries(board_renderer_bench PRIVATE rigcal_calib_sim benchmark::benchmark)
rigcal_target_defaults(board_renderer_bench)

add_executable(acquisition_bench acquisition_bench.cc)
target_include_directories(acquisition_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(acquisition_bench PRIVATE rigcal::acquire PkgConfig::ARAVIS opencv_imgproc opencv_imgcodecs CLI11::CLI11)
rigcal_target_defaults(acquisition_bench)

add_executable(board_detector_bench board_detector_bench.cc ${PROJECT_SOURCE_DIR}/tests/support/checkerboard_render.cc)
target_include_directories(board_detector_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(board_detector_bench PRIVATE rigcal_calib_detect rigcal_calib_sim benchmark::benchmark)
rigcal_target_defaults(board_detector_bench)

# The detector's own error on noise-free renders, per square size and tilt (prints a table).
add_executable(detector_bias_bench detector_bias_bench.cc ${PROJECT_SOURCE_DIR}/tests/support/checkerboard_render.cc)
target_include_directories(detector_bias_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(detector_bias_bench PRIVATE rigcal_calib_detect Eigen3::Eigen)
rigcal_target_defaults(detector_bias_bench)

# rigcal-acquire through rigcal-ctl: trigger-to-committed, preview latency, memory.
add_executable(acquisition_daemon_bench acquisition_daemon_bench.cc)
target_include_directories(acquisition_daemon_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(acquisition_daemon_bench PRIVATE rigcal_acquire_daemon rigcal_calib_formats nlohmann_json::nlohmann_json opencv_imgproc opencv_imgcodecs CLI11::CLI11)
target_compile_definitions(acquisition_daemon_bench PRIVATE
  RIGCAL_ACQUIRE_BIN="$<TARGET_FILE:rigcal-acquire>" RIGCAL_CTL_BIN="$<TARGET_FILE:rigcal-ctl>")
add_dependencies(acquisition_daemon_bench rigcal-acquire rigcal-ctl)
rigcal_target_defaults(acquisition_daemon_bench)

# A session's PNGs decoded by cv::imdecode and by rigcal's decode_png, per image on one thread.
add_executable(png_decoder_bench png_decoder_bench.cc)
target_link_libraries(png_decoder_bench PRIVATE rigcal_calib_detect rigcal_calib_sim CLI11::CLI11 opencv_imgcodecs)
target_include_directories(png_decoder_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_definitions(png_decoder_bench PRIVATE RIGCAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
rigcal_target_defaults(png_decoder_bench)

# rigcal-run's pipeline against decoding the same PNGs with the same threads.
add_executable(rigcal_run_bench rigcal_run_bench.cc)
target_link_libraries(rigcal_run_bench PRIVATE rigcal::calib CLI11::CLI11 TBB::tbb opencv_imgcodecs)
target_compile_definitions(rigcal_run_bench PRIVATE RIGCAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
rigcal_target_defaults(rigcal_run_bench)

# The live estimate's update and the next-pose suggestion on the paper rig, one core.
add_executable(live_estimate_bench live_estimate_bench.cc)
target_include_directories(live_estimate_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(live_estimate_bench PRIVATE rigcal_calib_guidance CLI11::CLI11)
target_compile_definitions(live_estimate_bench PRIVATE RIGCAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
rigcal_target_defaults(live_estimate_bench)

# The simulated operator through the daemon: sets to the targets, suggested against random poses,
# and capture-to-guidance latency.
add_executable(operator_guidance_bench operator_guidance_bench.cc)
target_include_directories(operator_guidance_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(operator_guidance_bench PRIVATE rigcal_acquire_daemon rigcal_calib_sim nlohmann_json::nlohmann_json
  opencv_imgcodecs CLI11::CLI11 spdlog::spdlog)
rigcal_target_defaults(operator_guidance_bench)

# Triangulation per observation, with and without covariance; the 3D acceptance test against the
# solve on the paper rig.
add_executable(triangulation_bench triangulation_bench.cc)
target_include_directories(triangulation_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(triangulation_bench PRIVATE rigcal::calib benchmark::benchmark)
rigcal_target_defaults(triangulation_bench)
