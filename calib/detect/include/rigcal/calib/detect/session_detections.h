#pragma once
// The board detections of every frame of a captured session, the step between reading a session
// and calibrating it: either run the detector (rig_detector_options, parallel, through the corner
// cache), as rigcal-run and rigcal-detect --session do, or take them from a corners.vnl written by
// another detector (rigcal-run --corners, docs/detection.md "Interop").

#include <functional>
#include <string>
#include <vector>

#include "rigcal/calib/detect/board_detector.h"
#include "rigcal/calib/detect/corner_cache.h"
#include "rigcal/calib/formats/rig_config.h"
#include "rigcal/calib/formats/session.h"

namespace rigcal {

struct SessionFrame {
  int set_id = 0;
  SetKind kind = SetKind::kGlobal;
  int camera = 0;    // index into rig.cameras
  std::string file;  // relative to the session directory: sets/000001/cam1.png
  std::string path;  // as opened
  std::string bayer_pattern;
  BoardDetection detection;  // found == false until detected or read
  bool readable = true;
};

// Every frame of every visible set, in set order. A frame whose image file does not exist is left
// out with a warning. Throws FormatError for a session without sets, a set.yaml that does not
// parse or a frame of a camera the rig does not have.
std::vector<SessionFrame> list_session_frames(const std::string& session_dir, const RigConfig& rig,
                                              std::vector<std::string>* warnings);

// Detects every frame with rig_detector_options, in parallel in the current TBB arena; cache may
// be null. progress (optional) is called, serialised, after each frame.
void detect_session_frames(std::vector<SessionFrame>* frames, const RigConfig& rig, const CornerCache* cache,
                           const std::function<void(int done, int total)>& progress = {});

// Takes the detections from a corners.vnl whose rows name the frames by their path relative to
// the session (SessionFrame::file) and number the corners in the board frame, width index fastest.
// A frame the file does not name, or names with "- - -", has no board; a view with a corner marked
// "-" is not used (a view is used whole). The views of global sets are checked against the board
// frame: the handedness of the grid against the camera's side, and the colours of its squares in
// the image (which fix the half turn of a board with one odd and one even count). Throws
// FormatError naming the file and line for a row naming an image not in the session, an image
// named twice, a block with the wrong number of rows, or a global view numbered otherwise than
// the board frame.
void read_session_corners(std::vector<SessionFrame>* frames, const std::string& session_dir,
                          const RigConfig& rig, const std::string& vnl_path);

// Empty when the corners of a view of a rig camera on `side` run as the board frame's ids
// demand, otherwise why not (one line). gray is the view's 8-bit image; the corners are the whole
// cols x rows grid, corners[j*cols + i].
std::string board_frame_numbering_problem(const cv::Mat& gray, const std::vector<cv::Point2f>& corners,
                                          int cols, int rows, Side side);

}  // namespace rigcal
