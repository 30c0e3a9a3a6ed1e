# Board corner detection, numbering in the board frame, quality, the corner cache, mrcal's
# corners.vnl, the rig's detector options, a session's detections and the PNG decoder they read
# images with.
rigcal_calib_component(detect
  SOURCES
    src/board_detector.cc
    src/board_locator.cc
    src/board_size_count.cc
    src/corner_cache.cc
    src/corners_vnl.cc
    src/png_decoder.cc
    src/rig_detector_options.cc
    src/session_detections.cc
  PUBLIC_DEPS rigcal_calib_geometry rigcal_calib_formats opencv_core opencv_imgproc opencv_calib3d opencv_imgcodecs
  PRIVATE_DEPS TBB::tbb nlohmann_json::nlohmann_json PkgConfig::LIBDEFLATE)
# GCC's -fsplit-paths (on at -O3) turns the last select of the branch-free Paeth predictor back
# into a branch, mispredicted on image data: the Paeth rows then take twice the time.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set_source_files_properties(src/png_decoder.cc PROPERTIES COMPILE_OPTIONS -fno-split-paths)
endif()
