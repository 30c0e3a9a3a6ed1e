#pragma once
// Finding the checkerboard's inner corners in one image, numbered in the board frame so that
// every camera of the rig, front or back, calls the same physical corner by the same id
// (docs/detection.md).
//
// Numbering and colours: rigcal/calib/geometry/board_numbering.h.
//
// Orientation. A front camera (z < 0) sees the board frame right-handed in the image (the image
// of +x turned towards the image of +y is clockwise on screen, i.e. positive in image coordinates
// with y down); a back camera sees it mirrored. The side therefore fixes the handedness, the
// grid's shape fixes which image axis is the cols direction when cols != rows, and for a board with
// one odd and one even count the colours fix the remaining half turn. Boards with odd x odd or
// even x even counts (and square ones) are ambiguous under a half turn: detect_board refuses them
// when DetectorOptions::need_unique_orientation (global sets) and accepts them for intrinsic sets,
// whose ids need only be consistent within the view.

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "rigcal/calib/formats/rig_config.h"
#include "rigcal/calib/geometry/board_numbering.h"

namespace rigcal {

// Bumped whenever a change can move a detected corner; part of the corner cache key.
inline constexpr int kBoardDetectorVersion = 4;

struct DetectorOptions {
  int cols = 0;  // inner corners along the board's x axis
  int rows = 0;  // inner corners along y
  Side side = Side::kFront;
  bool need_unique_orientation = true;  // global sets: true; intrinsic sets: false

  // Quality gates; a detection failing one has found == false, the reason says which, and the
  // corners are kept so that a viewer can still draw them.
  double max_edge_width_px = 6.0;    // estimateChessboardSharpness average edge width; larger = blurred
  double min_area_fraction = 0.005;  // board's outer-corner quadrilateral / image area
  double max_tilt_deg = 80.0;        // angle between board normal and optical axis
  double border_margin_px = 2.0;     // a corner closer to the image border means a partial board

  // Focal length in pixels for the tilt estimate; 0: estimated from the view itself (principal
  // point assumed at the image centre), falling back to the image diagonal.
  double focal_px = 0;
};

struct BoardDetection {
  bool found = false;                // all corners located, numbered and passing the quality gates
  std::string reason;                // empty when found; why not otherwise (one line, for logs and reports)
  std::vector<cv::Point2f> corners;  // cols*rows, corners[id]; empty when the board was not located
  bool orientation_unique = false;   // ids follow the board frame (false: consistent within view)
  double sharpness = 0;      // average edge width in px (estimateChessboardSharpness), lower is sharper
  double area_fraction = 0;  // board's outer-corner quadrilateral / image area
  double tilt_deg = 0;       // angle between board normal and optical axis
  std::string
      luminance;  // how the pixels became 8-bit grey: "mono8", "mono16>>4", "bayer_rggb8->gray", "bgr8->gray"
  std::string method;  // which detector path succeeded, e.g. "classic@region 726x460 x2+subpix"
  // What could not be checked on a found board, e.g. the whole-board check on sides cut by the
  // image border; empty when everything was checked.
  std::string note;
  double elapsed_ms = 0;  // wall time of detect_board
};

// Throws std::invalid_argument for counts < 2, or an ambiguous board with need_unique_orientation.
void validate_detector_options(const DetectorOptions& options);

// 8-bit grey from CV_8UC1 (Mono8, or raw Bayer when bayer_pattern is RGGB/BGGR/GRBG/GBRG),
// CV_16UC1 (Mono10/12/16 or raw Bayer 16, scaled by the highest set bit of the image's maximum),
// CV_8UC3/CV_8UC4/CV_16UC3 (BGR). how receives the luminance description. Throws
// std::invalid_argument for an unsupported type or pattern.
cv::Mat to_gray8(const cv::Mat& image, const std::string& bayer_pattern, std::string* how = nullptr);

// Never throws for image content; throws std::invalid_argument from validate_detector_options.
BoardDetection detect_board(const cv::Mat& image, const DetectorOptions& options,
                            const std::string& bayer_pattern = "");

// An image file decoded as stored (cv::IMREAD_UNCHANGED), or the reason it could not be:
// "missing file", "not an image", "truncated or corrupt image", "empty file", ...
struct LoadedImage {
  cv::Mat image;
  std::string error;  // empty on success
  std::string bytes;  // the file's content (for the corner cache key); empty on a read failure
};
LoadedImage load_image(const std::string& path);  // read_image_file, then decode_image

// The file's bytes, checked to be a complete file of a known image format (signature, PNG/JPEG
// trailer), not decoded: what the corner cache needs to answer a rerun without decoding.
LoadedImage read_image_file(const std::string& path);
// Decodes img->bytes into img->image, or sets img->error (and clears the bytes) when the decoder
// fails; does nothing when img->error is already set.
void decode_image(LoadedImage* img);

}  // namespace rigcal
