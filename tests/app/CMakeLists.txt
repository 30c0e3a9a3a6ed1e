# Operator GUI tests.
rigcal_add_test(rigcal_app_test
  SOURCES rigcal_app_test.cc
  LIBS rigcal_app_core nlohmann_json::nlohmann_json opencv_imgcodecs opencv_imgproc
  LABELS "app;integration"
  TIMEOUT 300)
# The test runs both programs.
add_dependencies(rigcal_app_test rigcal-app rigcal-acquire rigcal-sim)
rigcal_add_test(control_client_test
  SOURCES control_client_test.cc
  LIBS rigcal_app_core nlohmann_json::nlohmann_json
  LABELS "app;integration")
rigcal_add_test(coverage_test
  SOURCES coverage_test.cc
  LIBS rigcal_app_core
  LABELS "app;unit")
rigcal_add_test(guidance_test
  SOURCES guidance_test.cc
  LIBS rigcal_app_core nlohmann_json::nlohmann_json
  LABELS "app;unit")
rigcal_add_test(preview_feed_test
  SOURCES preview_feed_test.cc
  LIBS rigcal_app_core nlohmann_json::nlohmann_json
  LABELS "app;unit")
rigcal_add_test(residuals_test
  SOURCES residuals_test.cc
  LIBS rigcal_app_core
  LABELS "app;unit")
rigcal_add_test(daemon_state_test
  SOURCES daemon_state_test.cc
  LIBS rigcal_app_core nlohmann_json::nlohmann_json
  LABELS "app;unit")
