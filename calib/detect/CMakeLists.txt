# Board corner detection, numbering in the board frame, quality, the corner cache, mrcal's
# corners.vnl, the rig's detector options and a session's detections.
rigcal_calib_component(detect
  SOURCES
    src/board_detector.cc
    src/board_locator.cc
    src/board_size_count.cc
    src/corner_cache.cc
    src/corners_vnl.cc
    src/rig_detector_options.cc
    src/session_detections.cc
  PUBLIC_DEPS rigcal_calib_geometry rigcal_calib_formats opencv_core opencv_imgproc opencv_calib3d opencv_imgcodecs
  PRIVATE_DEPS TBB::tbb nlohmann_json::nlohmann_json)
