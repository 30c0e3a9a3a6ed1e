cmake_minimum_required(VERSION 3.25)
project(rigcal VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(RIGCAL_WERROR "Treat warnings in rigcal's own code as errors" OFF)
option(RIGCAL_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(RIGCAL_TSAN "Build with ThreadSanitizer (exclusive with RIGCAL_SANITIZE)" OFF)
option(RIGCAL_BUILD_APP "Build the operator GUI rigcal-app" ON)
option(RIGCAL_BUILD_TESTS "Build the GoogleTest suites" ON)
option(RIGCAL_BUILD_BENCH "Build the benchmarks" ON)

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(GNUInstallDirs)
include(RigcalDependencies)
include(RigcalWarnings)

# rigcal/version.h: the version of project() above, for every tool and file format.
configure_file(cmake/version.h.in ${PROJECT_BINARY_DIR}/generated/rigcal/version.h @ONLY)
add_library(rigcal_version INTERFACE)
target_include_directories(rigcal_version INTERFACE ${PROJECT_BINARY_DIR}/generated)

add_subdirectory(calib)
add_subdirectory(acquire)
if(RIGCAL_BUILD_APP)
  add_subdirectory(app)
endif()
if(RIGCAL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(RIGCAL_BUILD_BENCH)
  add_subdirectory(bench)
endif()

# Install rules for what is not a target (udev, systemd, sysctl, docs) and the Debian package.
include(RigcalPackage)
