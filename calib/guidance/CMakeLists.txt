# The operator's guidance: the live estimate after every set, the covariance predicted after
# adding a pose, the next pose to show (docs/guidance.md).
rigcal_calib_component(guidance
  SOURCES
    src/live_estimate.cc
    src/predicted_covariance.cc
  PUBLIC_DEPS rigcal_calib_solve rigcal_calib_sim)
