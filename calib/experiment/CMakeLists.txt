# The paper's synthetic experiment (section 4.1): Monte Carlo trials of the rig solve
# (rigcal-sim experiment).
rigcal_calib_component(experiment
  SOURCES
    src/experiment.cc
  PUBLIC_DEPS rigcal_calib_solve rigcal_calib_sim nlohmann_json::nlohmann_json
  PRIVATE_DEPS TBB::tbb)
