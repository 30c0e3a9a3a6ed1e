# Geometry: poses, the camera model, Snell's law and the exact refractive projection, the lens
# model's switches, the board's corner numbering.
rigcal_calib_component(geometry
  SOURCES
    src/board_numbering.cc
    src/camera_model.cc
    src/lens_model.cc
    src/pose.cc
    src/refractive_projection.cc
  PUBLIC_DEPS rigcal_calib_formats Eigen3::Eigen Ceres::ceres)
