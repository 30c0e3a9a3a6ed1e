# One GoogleTest executable per tested concept, named after it, registered with ctest.
# Labels: "unit" (fast, no processes or network: `ctest -L unit`), "integration" (processes,
# sockets, emulators), "slow", "sanitizer-slow" (fast in a release build, minutes under the
# sanitizers; scripts/test's `-LE slow` leaves out both there); plus the module (calib, acquire,
# app, package) so the sanitizer build can pick the calib and acquire suites.
# SANITIZER_SKIP names test cases (Suite.Case, gtest patterns) left out of the sanitizer builds
# only: Monte-Carlo repetitions and full-size renders whose code paths other cases of the same
# suite run once, which the sanitizers check just as well at a fraction of the time.
# COST: the test's seconds on two cores. ctest starts the costliest tests first, from the times of
# earlier runs in the build directory; a clean clone (CI) has none and would start the long ones
# late, in the order they are declared. COST seeds it for the long ones.
# SANITIZER_ENV: VAR=value settings of the sanitizer builds only, for tests that read their size from
# the environment (RIGCAL_SOAK_SETS, RIGCAL_CORPUS_VIEWS_PER_CLASS).
# In the ASan+UBSan build a test's own file compiles at -O0 (not under TSan, whose threaded tests
# then run twice as long): the sanitizers check it as well, the code under test keeps the build's
# -O1, and the file compiles in 60 % of the time (the gtest, Eigen and OpenCV headers are most of
# the sanitizer build). SANITIZER_OPTIMIZED keeps -O1 for a test whose own file does the heavy
# work (renders, Monte-Carlo rigs from tests/support): at -O0 those run up to 5 times longer than
# they save in compiling.
function(rigcal_add_test name)
  cmake_parse_arguments(ARG "SANITIZER_OPTIMIZED" "TIMEOUT;COST" "SOURCES;LIBS;LABELS;SANITIZER_SKIP;SANITIZER_ENV"
                        ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main GTest::gmock Threads::Threads)
  target_compile_definitions(${name} PRIVATE
    RIGCAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}" RIGCAL_BINARY_DIR="${PROJECT_BINARY_DIR}")
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  rigcal_target_defaults(${name})
  # A test is one file (with at most a support file beside it): nothing to gain from a unity build.
  set_target_properties(${name} PROPERTIES UNITY_BUILD OFF)
  add_test(NAME ${name} COMMAND ${name})
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 300)
  endif()
  set_tests_properties(${name} PROPERTIES LABELS "${ARG_LABELS}" TIMEOUT ${ARG_TIMEOUT})
  if(ARG_COST)
    set_tests_properties(${name} PROPERTIES COST ${ARG_COST})
  endif()
  if(RIGCAL_SANITIZE OR RIGCAL_TSAN)
    if(RIGCAL_SANITIZE AND NOT ARG_SANITIZER_OPTIMIZED)
      target_compile_options(${name} PRIVATE -O0)
    endif()
    set(env ${ARG_SANITIZER_ENV})
    if(ARG_SANITIZER_SKIP)
      list(JOIN ARG_SANITIZER_SKIP ":" skipped)
      list(APPEND env "GTEST_FILTER=-${skipped}")
    endif()
    if(env)
      set_tests_properties(${name} PROPERTIES ENVIRONMENT "${env}")
    endif()
  endif()
  # The sanitizer pass runs the calib and acquire suites without the slow ones: sanitizer_tests
  # builds just those, not every test executable.
  if(("calib" IN_LIST ARG_LABELS OR "acquire" IN_LIST ARG_LABELS) AND NOT "slow" IN_LIST ARG_LABELS
     AND NOT "sanitizer-slow" IN_LIST ARG_LABELS)
    set_property(GLOBAL APPEND PROPERTY RIGCAL_SANITIZER_TESTS ${name})
  endif()
endfunction()

# The detector tests' rendered checkerboards (support/checkerboard_render.h), compiled once rather
# than in each of the seven executables that draw them. In the ASan build the library keeps the
# build's -O1 (test files compile at -O0 there): rendering is the heavy work SANITIZER_OPTIMIZED is for.
add_library(rigcal_test_checkerboard STATIC support/checkerboard_render.cc)
target_include_directories(rigcal_test_checkerboard PUBLIC ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(rigcal_test_checkerboard PUBLIC rigcal_calib_formats opencv_core PRIVATE opencv_imgproc)
rigcal_target_defaults(rigcal_test_checkerboard)

add_subdirectory(architecture)
add_subdirectory(calib)
add_subdirectory(acquire)
add_subdirectory(system)
add_subdirectory(package)
if(RIGCAL_BUILD_APP)
  add_subdirectory(app)
endif()

get_property(sanitizer_tests GLOBAL PROPERTY RIGCAL_SANITIZER_TESTS)
add_custom_target(sanitizer_tests DEPENDS ${sanitizer_tests})
