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
    src/report_data.cc
    src/view_residuals.cc
  PUBLIC_DEPS rigcal_calib_detect rigcal_calib_solve rigcal_calib_measure rigcal_calib_formats opencv_imgproc opencv_imgcodecs
  PRIVATE_DEPS TBB::tbb nlohmann_json::nlohmann_json)

# The report's scripts (src/report_scripts.h), compiled in: Chart.js as Debian's libjs-chart.js
# installs it, and ours. rigcal-run then writes a page that runs offline with no file beside it,
# and needs neither file at run time.
find_file(RIGCAL_CHART_JS chart.min.js PATHS /usr/share/javascript/chart.js NO_DEFAULT_PATH)
if(NOT RIGCAL_CHART_JS)
  message(FATAL_ERROR "chart.min.js not found: install the Debian package 'libjs-chart.js' (or run scripts/install-deps)")
endif()
rigcal_embed_text(rigcal_calib_pipeline kChartJs ${RIGCAL_CHART_JS} FORBIDDEN "</script")
rigcal_embed_text(rigcal_calib_pipeline kReportJs ${CMAKE_CURRENT_SOURCE_DIR}/report/report.js FORBIDDEN "</script")
