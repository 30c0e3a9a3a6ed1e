# The calibration library rigcal::calib, one folder per component (docs/architecture.md): each
# component's headers live under <component>/include/rigcal/calib/<component>/ and it links every
# component whose headers it includes (checked by cmake/RigcalIncludeBoundaries.cmake). It never
# depends on acquire/ or app/.

function(rigcal_calib_component name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(rigcal_calib_${name} STATIC ${ARG_SOURCES})
  target_include_directories(rigcal_calib_${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(rigcal_calib_${name} PUBLIC ${ARG_PUBLIC_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  rigcal_target_defaults(rigcal_calib_${name})
  rigcal_declare_component(rigcal_calib_${name})
  set_property(GLOBAL APPEND PROPERTY RIGCAL_CALIB_COMPONENTS rigcal_calib_${name})
endfunction()

# In dependency order: each uses only those above it.
add_subdirectory(formats)
add_subdirectory(geometry)
add_subdirectory(measure)
add_subdirectory(solve)
add_subdirectory(detect)
add_subdirectory(sim)
add_subdirectory(experiment)
add_subdirectory(guidance)
add_subdirectory(pipeline)

add_library(rigcal_calib INTERFACE)
get_property(components GLOBAL PROPERTY RIGCAL_CALIB_COMPONENTS)
target_link_libraries(rigcal_calib INTERFACE ${components})
add_library(rigcal::calib ALIAS rigcal_calib)

# Headless tools: thin front ends over the library.
add_executable(rigcal-sim tools/rigcal_sim.cc)
target_link_libraries(rigcal-sim PRIVATE rigcal_calib_sim rigcal_calib_experiment rigcal_version CLI11::CLI11)
rigcal_target_defaults(rigcal-sim)
rigcal_declare_component(rigcal-sim)

add_executable(rigcal-detect tools/rigcal_detect.cc)
target_link_libraries(rigcal-detect PRIVATE rigcal_calib_detect rigcal_version CLI11::CLI11 TBB::tbb opencv_core)
rigcal_target_defaults(rigcal-detect)
rigcal_declare_component(rigcal-detect)

add_executable(rigcal-run tools/rigcal_run.cc)
target_link_libraries(rigcal-run PRIVATE rigcal_calib_pipeline rigcal_version CLI11::CLI11 nlohmann_json::nlohmann_json)
rigcal_target_defaults(rigcal-run)
rigcal_declare_component(rigcal-run)
add_executable(rigcal-triangulate tools/rigcal_triangulate.cc)
target_link_libraries(rigcal-triangulate PRIVATE rigcal_calib_measure rigcal_version CLI11::CLI11)
rigcal_target_defaults(rigcal-triangulate)
rigcal_declare_component(rigcal-triangulate)

# Python's interpreter is not built with the sanitizers, so it cannot load a module that is.
if(RIGCAL_BUILD_PYTHON AND NOT RIGCAL_SANITIZE AND NOT RIGCAL_TSAN)
  add_subdirectory(python)
endif()

rigcal_install_programs(rigcal-run rigcal-detect rigcal-sim rigcal-triangulate)
