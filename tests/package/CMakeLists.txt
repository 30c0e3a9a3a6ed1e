# The Debian package (scripts/package) built from this build directory and checked from outside:
# contents, lintian, the extracted tools. Slow (lintian, a calibration): not in the sanitizer pass.
set(rigcal_tools rigcal-run rigcal-detect rigcal-sim rigcal-triangulate rigcal-acquire rigcal-ctl rigcal-doctor)
if(RIGCAL_BUILD_APP)
  list(APPEND rigcal_tools rigcal-app)
endif()
add_test(NAME debian_package_test
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/debian_package_test.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}
    ${PROJECT_VERSION} ${rigcal_tools})
set_tests_properties(debian_package_test PROPERTIES LABELS "package;integration;slow" TIMEOUT 600 COST 75)
