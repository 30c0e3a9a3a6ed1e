# The calibration library rigcal::calib, built from components so that each concept's code
# depends only on what it needs. It never depends on acquire/ or app/.

function(rigcal_calib_component name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(rigcal_calib_${name} STATIC ${ARG_SOURCES})
  target_include_directories(rigcal_calib_${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(rigcal_calib_${name} PUBLIC ${ARG_PUBLIC_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  rigcal_target_defaults(rigcal_calib_${name})
  set_property(GLOBAL APPEND PROPERTY RIGCAL_CALIB_COMPONENTS rigcal_calib_${name})
endfunction()

# File formats: rig.yaml, the session directory, calibration.yaml.
rigcal_calib_component(formats
  SOURCES
    src/format_error.cc
    src/atomic_file.cc
    src/yaml_io.cc
    src/rig_config.cc
    src/session.cc
    src/session_writer.cc
    src/calibration_file.cc
  PUBLIC_DEPS Eigen3::Eigen opencv_core opencv_imgcodecs
  PRIVATE_DEPS yaml-cpp OpenSSL::Crypto rigcal_version)

# Geometry and the calibration core (camera model, refraction, Zhang, rig solve).
rigcal_calib_component(core
  SOURCES
    src/pose.cc
    src/camera_model.cc
    src/refractive_projection.cc
    src/rig_initialization.cc
    src/lens_model.cc
    src/rig_reprojection_cost.cc
    src/rig_calibration.cc
    src/zhang_calibration.cc
    src/intrinsics_initialization.cc
    src/cross_validation.cc
    src/rig_solve_setup.cc
  PUBLIC_DEPS rigcal_calib_formats Eigen3::Eigen Ceres::ceres opencv_core opencv_calib3d)

# The paper's synthetic experiment (section 4.1): Monte Carlo trials of the rig solve (rigcal-sim experiment).
rigcal_calib_component(experiment
  SOURCES
    src/experiment.cc
  PUBLIC_DEPS rigcal_calib_core nlohmann_json::nlohmann_json
  PRIVATE_DEPS TBB::tbb)

# From a captured session to calibration.yaml, the report and the exports (rigcal-run).
rigcal_calib_component(pipeline
  SOURCES
    src/calibration_pipeline.cc
    src/calibration_comparison.cc
    src/calibration_difference.cc
    src/exports.cc
    src/plot.cc
    src/report.cc
  PUBLIC_DEPS rigcal_calib_detect rigcal_calib_core rigcal_calib_formats opencv_imgproc opencv_imgcodecs
  PRIVATE_DEPS TBB::tbb)

# The simulator: rig generator, board pose sampler, board renderer, sessions with truth (rigcal-sim).
rigcal_calib_component(sim
  SOURCES
    src/rig_generator.cc
    src/board_pose_sampler.cc
    src/board_renderer.cc
    src/sim_session.cc
    src/sim_scenario.cc
    src/detection_corpus.cc
  PUBLIC_DEPS rigcal_calib_core rigcal_calib_formats opencv_imgproc opencv_imgcodecs
  PRIVATE_DEPS TBB::tbb)

# The operator's guidance: the live estimate after every set, the covariance predicted after
# adding a pose, the next pose to show (docs/guidance.md).
rigcal_calib_component(guidance
  SOURCES
    src/predicted_covariance.cc
    src/live_estimate.cc
  PUBLIC_DEPS rigcal_calib_core rigcal_calib_sim)

# Board corner detection, numbering in the board frame, quality, corner cache, mrcal corners.vnl,
# the rig's detector options and a session's detections.
rigcal_calib_component(detect
  SOURCES
    src/board_detector.cc
    src/board_locator.cc
    src/corners_vnl.cc
    src/corner_cache.cc
    src/rig_detector_options.cc
    src/session_detections.cc
  PUBLIC_DEPS rigcal_calib_formats opencv_core opencv_imgproc opencv_calib3d opencv_imgcodecs
  PRIVATE_DEPS TBB::tbb nlohmann_json::nlohmann_json OpenSSL::Crypto)

add_library(rigcal_calib INTERFACE)
get_property(components GLOBAL PROPERTY RIGCAL_CALIB_COMPONENTS)
target_link_libraries(rigcal_calib INTERFACE ${components})
add_library(rigcal::calib ALIAS rigcal_calib)

# Headless tools: thin front ends over the library.
add_executable(rigcal-sim tools/rigcal_sim.cc)
target_link_libraries(rigcal-sim PRIVATE rigcal_calib_sim rigcal_calib_experiment rigcal_version CLI11::CLI11)
rigcal_target_defaults(rigcal-sim)

add_executable(rigcal-detect tools/rigcal_detect.cc)
target_link_libraries(rigcal-detect PRIVATE rigcal_calib_detect rigcal_version CLI11::CLI11 TBB::tbb opencv_core)
rigcal_target_defaults(rigcal-detect)

add_executable(rigcal-run tools/rigcal_run.cc)
target_link_libraries(rigcal-run PRIVATE rigcal_calib_pipeline rigcal_version CLI11::CLI11 nlohmann_json::nlohmann_json)
rigcal_target_defaults(rigcal-run)
install(TARGETS rigcal-run rigcal-detect rigcal-sim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
