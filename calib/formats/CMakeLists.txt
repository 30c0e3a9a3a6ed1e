# File formats: the rig file, the session directory, calibration.yaml; atomic writes, the YAML
# reader's errors with file:line:key, and the text helpers the messages share.
rigcal_calib_component(formats
  SOURCES
    src/atomic_file.cc
    src/calibration_file.cc
    src/format_error.cc
    src/rig_config.cc
    src/session.cc
    src/session_writer.cc
    src/sha256.cc
    src/yaml_io.cc
  PUBLIC_DEPS Eigen3::Eigen opencv_core opencv_imgcodecs yaml-cpp
  PRIVATE_DEPS OpenSSL::Crypto rigcal_version)
