# From a captured session to calibration.yaml, the report and the exports (rigcal-run); the
# comparison of two calibrations.
rigcal_calib_component(pipeline
  SOURCES
    src/calibration_comparison.cc
    src/calibration_difference.cc
    src/calibration_pipeline.cc
    src/camera_matching.cc
    src/exports.cc
    src/measurement_from_solution.cc
    src/plot.cc
    src/report.cc
    src/view_residuals.cc
  PUBLIC_DEPS rigcal_calib_detect rigcal_calib_solve rigcal_calib_measure rigcal_calib_formats opencv_imgproc opencv_imgcodecs
  PRIVATE_DEPS TBB::tbb)
