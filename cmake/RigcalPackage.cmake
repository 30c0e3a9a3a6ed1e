# What `cmake --install` puts besides the tools (each module installs its own), and the Debian
# package built from it by CPack (scripts/package; docs/install.md).
#
# udev, systemd, sysctl and modprobe read only their directories under /usr/lib (never
# /usr/local): install with --prefix /usr, as the package does, for them to take effect.

set(CMAKE_INSTALL_DEFAULT_DIRECTORY_PERMISSIONS
  OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE WORLD_READ WORLD_EXECUTE)

install(FILES udev/70-rigcal-basler-usb.rules DESTINATION lib/udev/rules.d)
install(FILES udev/rigcal-usbfs.conf DESTINATION lib/modprobe.d)
install(FILES config/rigcal-acquire.service DESTINATION lib/systemd/system)
install(FILES config/sysctl.d/60-rigcal-gige.conf DESTINATION lib/sysctl.d)

set(RIGCAL_DOC_DIR ${CMAKE_INSTALL_DATAROOTDIR}/doc/rigcal)
install(FILES README.md DESTINATION ${RIGCAL_DOC_DIR})
# docs/man/ is the man pages' source (RigcalManPages.cmake), installed as the pages themselves.
install(DIRECTORY docs/ DESTINATION ${RIGCAL_DOC_DIR}/docs PATTERN man EXCLUDE)
install(FILES config/paper-rig.yaml config/opaque-stereo.yaml config/linear-array.yaml
  DESTINATION ${RIGCAL_DOC_DIR}/examples)

# Debian's changelog (native package: the version is project()'s) and copyright file.
set(RIGCAL_DEBIAN_DIR ${PROJECT_BINARY_DIR}/debian)
configure_file(cmake/debian/changelog.in ${RIGCAL_DEBIAN_DIR}/changelog @ONLY)
execute_process(COMMAND gzip -9n -c ${RIGCAL_DEBIAN_DIR}/changelog
  OUTPUT_FILE ${RIGCAL_DEBIAN_DIR}/changelog.gz RESULT_VARIABLE gzip_status)
if(NOT gzip_status EQUAL 0)
  message(FATAL_ERROR "gzip ${RIGCAL_DEBIAN_DIR}/changelog failed: install the Debian package 'gzip'")
endif()
install(FILES ${RIGCAL_DEBIAN_DIR}/changelog.gz cmake/debian/copyright DESTINATION ${RIGCAL_DOC_DIR})

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME rigcal)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_STRIP_FILES ON)
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "calibrates camera rigs around a glass checkerboard, acquires their images")
# The extended description: CPack indents each line and turns the empty one into " .".
set(CPACK_DEBIAN_PACKAGE_DESCRIPTION "rigcal calibrates a rig of cameras on both sides of a transparent glass
checkerboard, modelling the refraction of the far-side cameras' rays, and
acquires the synchronized images from Basler GigE Vision and USB3 Vision
cameras through Aravis.

The package holds the calibration tools (rigcal-run, rigcal-detect,
rigcal-sim, rigcal-triangulate), the acquisition daemon rigcal-acquire with its
systemd unit, its client rigcal-ctl, the operator GUI rigcal-app, the set-up
checker rigcal-doctor, each with its man page, the udev rule and the sysctl
settings for the cameras. It creates the system user and group rigcal.")
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_MAINTAINER "rigcal maintainers <rigcal@example.invalid>")
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
# adduser: the postinst creates the user and group rigcal. python3 and python3-numpy: the Python
# module rigcal (calib/python) is for Debian's python3 and hands out numpy arrays; it links no
# libpython, so dpkg-shlibdeps cannot find that dependency.
if(TARGET rigcal_python)
  set(CPACK_DEBIAN_PACKAGE_DEPENDS "adduser, python3 (>= 3.11), python3 (<< 3.12), python3-numpy")
else()
  set(CPACK_DEBIAN_PACKAGE_DEPENDS adduser)
endif()
# The maintainer scripts: user, group, sessions directory, udev, sysctl, systemd (cmake/debian/).
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA
  ${PROJECT_SOURCE_DIR}/cmake/debian/postinst ${PROJECT_SOURCE_DIR}/cmake/debian/prerm
  ${PROJECT_SOURCE_DIR}/cmake/debian/postrm)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
include(CPack)
