# The Python module `rigcal` (pybind11) over calib/measure, built into BUILD/python/ and installed
# for Debian's python3. Debian's own interpreter, not whatever python3 comes first on PATH: the
# module is for the python3 the Debian package depends on (and its numpy).
find_program(RIGCAL_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH REQUIRED)
set(PYTHON_EXECUTABLE ${RIGCAL_PYTHON3})
find_package(pybind11 CONFIG REQUIRED)
# NO_EXTRAS: no link-time optimisation, which would recompile the binding and what it inlines at
# link time for nothing that matters in a thin binding.
pybind11_add_module(rigcal_python MODULE NO_EXTRAS rigcal_module.cc)
set_target_properties(rigcal_python PROPERTIES OUTPUT_NAME rigcal LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python)
target_link_libraries(rigcal_python PRIVATE rigcal_calib_measure)
rigcal_target_defaults(rigcal_python)
rigcal_declare_component(rigcal_python)
# A shared module links the static libraries it uses: they must be position-independent.
set_target_properties(rigcal_calib_measure rigcal_calib_geometry rigcal_calib_formats PROPERTIES
  POSITION_INDEPENDENT_CODE ON)
install(TARGETS rigcal_python LIBRARY DESTINATION lib/python3/dist-packages)
