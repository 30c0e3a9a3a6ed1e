# Measuring with a calibrated rig: a calibration.yaml as cameras that project and triangulate, the
# point's covariance from pixel noise and from the calibration's own, rays through a glass plate,
# and the 3D acceptance test of the board's triangulated corners (docs/measurement.md).
rigcal_calib_component(measure
  SOURCES
    src/measurement_rig.cc
    src/observation_table.cc
    src/triangulation.cc
    src/uncertainty_map.cc
    src/validation_3d.cc
  PUBLIC_DEPS rigcal_calib_geometry rigcal_calib_formats Eigen3::Eigen Ceres::ceres
  PRIVATE_DEPS TBB::tbb)
