# The simulator: rig generator, board pose sampler, board renderer, sessions with truth, the
# detection corpus (rigcal-sim).
rigcal_calib_component(sim
  SOURCES
    src/board_pose_sampler.cc
    src/board_renderer.cc
    src/detection_corpus.cc
    src/rig_generator.cc
    src/sim_scenario.cc
    src/sim_session.cc
  PUBLIC_DEPS rigcal_calib_geometry rigcal_calib_formats opencv_imgproc opencv_imgcodecs
  PRIVATE_DEPS TBB::tbb)
