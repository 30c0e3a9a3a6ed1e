# Calibration library tests; each file tests the concept it is named after.
rigcal_add_test(calib_camera_model_test SOURCES geometry/camera_model_test.cc LIBS rigcal::calib LABELS "calib;unit")
rigcal_add_test(calib_exports_test SOURCES pipeline/exports_test.cc LIBS rigcal::calib LABELS "calib;unit")
rigcal_add_test(calib_zhang_calibration_test SOURCES solve/zhang_calibration_test.cc LIBS rigcal_calib_solve opencv_imgproc opencv_imgcodecs LABELS "calib;unit")
rigcal_add_test(calib_refractive_projection_test SOURCES geometry/refractive_projection_test.cc LIBS rigcal_calib_solve LABELS "calib;unit")
# The late-frame Bouguet session runs the view screen that calib_view_consistency_test runs under
# the sanitizers; there it would detect 56 more images at -O1.
rigcal_add_test(calib_calibration_pipeline_test COST 40 SOURCES pipeline/calibration_pipeline_test.cc LIBS rigcal::calib nlohmann_json::nlohmann_json
  LABELS "calib;integration"
  SANITIZER_SKIP BouguetSession.AFrameOfTheNextPairIsNamedAndTakenOut)
# The pipeline twice on a rendered rig, for its figures: calib_calibration_pipeline_test and
# calib_rigcal_run_corners_test run the same pipeline under the sanitizers; hence sanitizer-slow.
rigcal_add_test(calib_rendered_rig_regression_test SOURCES pipeline/rendered_rig_regression_test.cc LIBS rigcal::calib
  LABELS "calib;integration;sanitizer-slow")
# Bad sets in rendered sessions through the pipeline (three renders, seven pipeline runs); the
# screen's code paths run under the sanitizers in calib_view_consistency_test and
# calib_camera_move_detection_test.
rigcal_add_test(calib_rendered_bad_sets_test COST 60 SOURCES pipeline/rendered_bad_sets_test.cc LIBS rigcal::calib rigcal_calib_sim
  LABELS "calib;integration;sanitizer-slow")
rigcal_add_test(calib_rig_config_test SOURCES formats/rig_config_test.cc LIBS rigcal_calib_formats LABELS "calib;unit")
rigcal_add_test(calib_session_test SOURCES formats/session_test.cc LIBS rigcal_calib_formats LABELS "calib;unit")
rigcal_add_test(calib_calibration_file_test SOURCES formats/calibration_file_test.cc LIBS rigcal_calib_formats LABELS "calib;unit")
rigcal_add_test(calib_sha256_test SOURCES formats/sha256_test.cc LIBS rigcal_calib_formats LABELS "calib;unit")
rigcal_add_test(calib_string_join_test SOURCES formats/string_join_test.cc LIBS rigcal_calib_formats LABELS "calib;unit")
rigcal_add_test(calib_atomic_file_test SOURCES formats/atomic_file_test.cc LIBS rigcal_calib_formats LABELS "calib;unit")
rigcal_add_test(calib_rig_calibration_test SANITIZER_OPTIMIZED COST 45 SOURCES solve/rig_calibration_test.cc LIBS rigcal_calib_solve LABELS "calib;unit"
  SANITIZER_SKIP RigCalibration.NoisyErrorsAreConsistentWithReportedSigma
                 JointProblem.NoisyErrorsAreConsistentWithTheJointCovariance)
rigcal_add_test(calib_cross_validation_test SANITIZER_OPTIMIZED SOURCES solve/cross_validation_test.cc LIBS rigcal_calib_solve LABELS "calib;unit")
rigcal_add_test(calib_view_consistency_test SANITIZER_OPTIMIZED SOURCES solve/view_consistency_test.cc LIBS rigcal_calib_solve LABELS "calib;unit")
rigcal_add_test(calib_camera_move_detection_test SANITIZER_OPTIMIZED SOURCES solve/camera_move_detection_test.cc LIBS rigcal_calib_solve LABELS "calib;unit")
# Under the sanitizers the two cases that run the field's estimate and covariance once each; the
# Monte Carlo case repeats that code 24 times for its figure (39 s under ASan).
rigcal_add_test(calib_view_error_field_test SANITIZER_OPTIMIZED SOURCES solve/view_error_field_test.cc LIBS rigcal_calib_solve LABELS "calib;unit"
  SANITIZER_SKIP ViewErrorField.TheCovarianceCarryingTheFieldsIsHonest)
rigcal_add_test(calib_calibration_difference_test SOURCES pipeline/calibration_difference_test.cc LIBS rigcal::calib LABELS "calib;unit")
# rigcal-run on the rendered 20-camera linear array, global sets only (100 full-size frames).
rigcal_add_test(calib_rendered_linear_array_test COST 25 SOURCES pipeline/rendered_linear_array_test.cc LIBS rigcal::calib rigcal_calib_sim
  LABELS "calib;slow")
target_compile_definitions(calib_rendered_linear_array_test PRIVATE RIGCAL_RUN_EXE="$<TARGET_FILE:rigcal-run>")
add_dependencies(calib_rendered_linear_array_test rigcal-run)
rigcal_add_test(calib_rendered_validation_test SOURCES pipeline/rendered_validation_test.cc LIBS rigcal::calib rigcal_calib_sim LABELS "calib;slow")
rigcal_add_test(calib_closed_form_reprojection_cost_test SOURCES solve/closed_form_reprojection_cost_test.cc LIBS rigcal_calib_solve LABELS "calib;unit")
rigcal_add_test(calib_corner_numbering_test SANITIZER_OPTIMIZED SOURCES detect/corner_numbering_test.cc LIBS rigcal_test_checkerboard rigcal_calib_detect LABELS "calib;unit")
rigcal_add_test(calib_board_detector_test SANITIZER_OPTIMIZED SOURCES detect/board_detector_test.cc LIBS rigcal_test_checkerboard rigcal_calib_detect LABELS "calib;unit")
rigcal_add_test(calib_experiment_test SOURCES experiment/experiment_test.cc LIBS rigcal_calib_experiment LABELS "calib;unit")
rigcal_add_test(calib_experiment_efficiency_test SOURCES experiment/experiment_efficiency_test.cc LIBS rigcal_calib_experiment LABELS "calib;slow")
rigcal_add_test(calib_joint_efficiency_test COST 60 SOURCES solve/joint_efficiency_test.cc LIBS rigcal_calib_solve LABELS "calib;slow" TIMEOUT 1800)
rigcal_add_test(calib_board_renderer_test SANITIZER_OPTIMIZED SOURCES sim/board_renderer_test.cc LIBS rigcal_calib_sim rigcal_calib_detect TBB::tbb LABELS "calib;unit")
rigcal_add_test(calib_corners_vnl_test SOURCES detect/corners_vnl_test.cc LIBS rigcal_calib_detect LABELS "calib;unit")
rigcal_add_test(calib_session_detections_test SOURCES detect/session_detections_test.cc LIBS rigcal_calib_detect rigcal_calib_sim LABELS "calib;integration")
# rigcal-run --corners with rigcal-detect's, OpenCV's and mrgingham's corners.
rigcal_add_test(calib_rigcal_run_corners_test SOURCES pipeline/rigcal_run_corners_test.cc LIBS rigcal::calib LABELS "calib;integration")
target_compile_definitions(calib_rigcal_run_corners_test PRIVATE
  RIGCAL_RUN_EXE="$<TARGET_FILE:rigcal-run>" RIGCAL_DETECT_EXE="$<TARGET_FILE:rigcal-detect>")
add_dependencies(calib_rigcal_run_corners_test rigcal-run rigcal-detect)
# The full-size session frame is left out under the sanitizers: the corpus frames run the same code.
rigcal_add_test(calib_png_decoder_test SOURCES detect/png_decoder_test.cc
  LIBS rigcal_calib_detect rigcal_calib_sim PkgConfig::LIBDEFLATE LABELS "calib;unit"
  SANITIZER_SKIP PngDecoder.SimulatorSessionFramesMatchOpenCv)
rigcal_add_test(calib_corner_cache_test SOURCES detect/corner_cache_test.cc LIBS rigcal_test_checkerboard rigcal_calib_detect LABELS "calib;unit")
rigcal_add_test(calib_rigcal_detect_test SOURCES detect/rigcal_detect_test.cc LIBS rigcal_test_checkerboard rigcal_calib_detect LABELS "calib;integration")
target_compile_definitions(calib_rigcal_detect_test PRIVATE RIGCAL_DETECT_EXE="$<TARGET_FILE:rigcal-detect>")
add_dependencies(calib_rigcal_detect_test rigcal-detect)
rigcal_add_test(calib_board_detector_accuracy_test COST 290 SOURCES detect/board_detector_accuracy_test.cc LIBS rigcal_test_checkerboard rigcal_calib_detect rigcal_calib_sim LABELS "calib;slow" TIMEOUT 900)
rigcal_add_test(calib_rig_initialization_test SOURCES solve/rig_initialization_test.cc LIBS rigcal_calib_solve LABELS "calib;unit")
rigcal_add_test(calib_rig_generator_test SOURCES sim/rig_generator_test.cc LIBS rigcal_calib_sim LABELS "calib;unit")
# Renders every shipped rig for 20 seeds: seconds in a release build, over three minutes under the
# sanitizers, which see the same rendering code in calib_board_renderer_test; hence sanitizer-slow.
rigcal_add_test(calib_session_render_test SOURCES sim/session_render_test.cc LIBS rigcal_calib_sim
  LABELS "calib;unit;sanitizer-slow")
rigcal_add_test(calib_linear_array_calibration_test SOURCES solve/linear_array_calibration_test.cc LIBS rigcal_calib_solve rigcal_calib_sim LABELS "calib;unit")
rigcal_add_test(calib_mrcal_interop_test SOURCES detect/mrcal_interop_test.cc LIBS rigcal_test_checkerboard rigcal_calib_detect LABELS "calib;integration")
target_compile_definitions(calib_mrcal_interop_test PRIVATE RIGCAL_DETECT_EXE="$<TARGET_FILE:rigcal-detect>")
add_dependencies(calib_mrcal_interop_test rigcal-detect)
rigcal_add_test(calib_board_size_count_test SOURCES detect/board_size_count_test.cc LIBS rigcal_test_checkerboard rigcal_calib_detect LABELS "calib;unit")
rigcal_add_test(calib_board_locator_test COST 30 SOURCES detect/board_locator_test.cc LIBS rigcal_calib_detect rigcal_calib_sim LABELS "calib;unit"
  SANITIZER_SKIP BoardLocator.GridWithinAboutAPixelOfTheTruthAtEverySquareSize)
# Under the sanitizers two views of each class (turns 0 and 90, front and back) instead of four:
# every class's code paths with half the renders and detections (each class's rays, the rest of
# its cost, are set up either way).
rigcal_add_test(calib_board_detector_hard_corpus_test SANITIZER_OPTIMIZED COST 120 SOURCES detect/board_detector_hard_corpus_test.cc
  LIBS rigcal_calib_detect rigcal_calib_sim LABELS "calib;unit" TIMEOUT 600
  SANITIZER_ENV RIGCAL_CORPUS_VIEWS_PER_CLASS=2)
rigcal_add_test(calib_live_estimate_test SOURCES guidance/live_estimate_test.cc LIBS rigcal_calib_guidance LABELS "calib;unit")
rigcal_add_test(calib_predicted_covariance_test SOURCES guidance/predicted_covariance_test.cc LIBS rigcal_calib_guidance LABELS "calib;unit")
# 10 seeds x ~30 live updates: 15 s in a release build, 5 min under the sanitizers, hence slow; the
# suggestions themselves run under the sanitizers in calib_live_estimate_test.
rigcal_add_test(calib_next_pose_test SOURCES guidance/next_pose_test.cc LIBS rigcal_calib_guidance LABELS "calib;slow" TIMEOUT 900)
rigcal_add_test(calib_report_test SOURCES pipeline/report_test.cc LIBS rigcal_calib_pipeline nlohmann_json::nlohmann_json LABELS "calib;unit")
rigcal_add_test(calib_plot_test SOURCES pipeline/plot_test.cc LIBS rigcal_calib_pipeline LABELS "calib;unit")
# The report in headless Chromium (Debian's chromium): its scripts run without an error and draw
# every plot. Not "calib": the sanitizer pass would run a browser it does not instrument.
find_program(RIGCAL_CHROMIUM chromium PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT RIGCAL_CHROMIUM)
  message(FATAL_ERROR "chromium not found: install the Debian package 'chromium' (or run scripts/install-deps)")
endif()
rigcal_add_test(report_browser_test SOURCES pipeline/report_browser_test.cc LIBS rigcal_calib_pipeline opencv_imgcodecs
  LABELS "browser;integration" TIMEOUT 120)
target_compile_definitions(report_browser_test PRIVATE RIGCAL_CHROMIUM="${RIGCAL_CHROMIUM}")
rigcal_add_test(calib_camera_matching_test SOURCES pipeline/camera_matching_test.cc LIBS rigcal_calib_pipeline LABELS "calib;unit")
# The measurement component: triangulation against an independent ray tracer and its covariance
# against Monte-Carlo scatter (the 40 calibrations are left to the release build: the same code
# paths run under the sanitizers in the other cases).
rigcal_add_test(calib_triangulation_test SANITIZER_OPTIMIZED SOURCES measure/triangulation_test.cc LIBS rigcal::calib LABELS "calib;unit"
  SANITIZER_SKIP Triangulation.CalibrationScatterMatchesTheReportedSigma)
# Under the sanitizers the exact and in-sample cases run the acceptance test's code; the three
# fresh calibrations and the one without glass repeat it for their figures (45 s under ASan).
rigcal_add_test(calib_validation_3d_test SANITIZER_OPTIMIZED SOURCES measure/validation_3d_test.cc LIBS rigcal::calib LABELS "calib;unit"
  SANITIZER_SKIP Validation3d.FreshDataMeasureAsTheCovariancePredicts Validation3d.IgnoringTheGlassFailsTheAcceptanceTest)
rigcal_add_test(calib_rigcal_triangulate_test SOURCES measure/rigcal_triangulate_test.cc LIBS rigcal::calib LABELS "calib;integration")
target_compile_definitions(calib_rigcal_triangulate_test PRIVATE RIGCAL_TRIANGULATE_EXE="$<TARGET_FILE:rigcal-triangulate>")
add_dependencies(calib_rigcal_triangulate_test rigcal-triangulate)
rigcal_add_test(calib_uncertainty_map_test SANITIZER_OPTIMIZED SOURCES measure/uncertainty_map_test.cc LIBS rigcal::calib LABELS "calib;unit")
# The Python module from Debian's python3 (calib/python), against an independent pinhole projection.
if(TARGET rigcal_python)
  add_test(NAME calib_python_module_test COMMAND ${RIGCAL_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/python/rigcal_module_test.py)
  set_tests_properties(calib_python_module_test PROPERTIES LABELS "python;integration" TIMEOUT 120
    ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python")
endif()
