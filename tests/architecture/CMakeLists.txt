# The include-boundary check (cmake/check_include_boundaries.cmake): it passes on the tree's own
# graph, written at configure time, and fails on a graph with one deliberate crossing: a simulator
# source including the detector's header without linking the detector.
add_test(NAME include_boundaries_test
  COMMAND ${CMAKE_COMMAND} -DRIGCAL_BOUNDARY_GRAPH=${PROJECT_BINARY_DIR}/include-boundaries.graph
    -P ${PROJECT_SOURCE_DIR}/cmake/check_include_boundaries.cmake)
set_tests_properties(include_boundaries_test PROPERTIES LABELS "architecture;unit")

configure_file(violation/include-boundaries.graph.in ${CMAKE_CURRENT_BINARY_DIR}/violation.graph @ONLY)
add_test(NAME include_boundaries_violation_test
  COMMAND ${CMAKE_COMMAND} -DRIGCAL_BOUNDARY_GRAPH=${CMAKE_CURRENT_BINARY_DIR}/violation.graph
    -P ${PROJECT_SOURCE_DIR}/cmake/check_include_boundaries.cmake)
# It must fail, and name the file, the header, its owner and the library that does not link it.
set_tests_properties(include_boundaries_violation_test PROPERTIES LABELS "architecture;unit" WILL_FAIL TRUE)
add_test(NAME include_boundaries_violation_message_test
  COMMAND ${CMAKE_COMMAND} -DRIGCAL_BOUNDARY_GRAPH=${CMAKE_CURRENT_BINARY_DIR}/violation.graph
    -P ${PROJECT_SOURCE_DIR}/cmake/check_include_boundaries.cmake)
set_tests_properties(include_boundaries_violation_message_test PROPERTIES LABELS "architecture;unit"
  PASS_REGULAR_EXPRESSION "violation/board_renderer.cc includes \"rigcal/calib/detect/board_detector.h\", which belongs to rigcal_calib_detect; rigcal_calib_sim does not link it")
