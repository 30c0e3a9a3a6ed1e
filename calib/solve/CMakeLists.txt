# The estimation: Zhang's intrinsics, the rig's initialisation, the error terms (closed form and
# autodiff), the joint and two-stage rig solves with their covariance, cross-validation.
rigcal_calib_component(solve
  SOURCES
    src/camera_move_detection.cc
    src/cross_validation.cc
    src/intrinsics_initialization.cc
    src/quality_gate.cc
    src/rig_calibration.cc
    src/rig_initialization.cc
    src/closed_form_reprojection_cost.cc
    src/rig_solve_setup.cc
    src/set_pose_fit.cc
    src/view_consistency.cc
    src/view_error_field.cc
    src/zhang_calibration.cc
  PUBLIC_DEPS rigcal_calib_geometry rigcal_calib_formats Eigen3::Eigen Ceres::ceres opencv_core opencv_calib3d)
