#pragma once
// A corpus of hard detection cases with exact truth, rendered by the simulator's renderer
// (board_renderer.h): what real rigs show and our session renders do not. Small far boards
// (squares of 8 to 21 px), large boards (28x17, 40x30 inner corners), boards whose outer ring of
// squares is cut by each image edge, dark and low-contrast frames, strong vignetting, a cluttered
// studio, strong barrel distortion, defocus and motion blur near the sharpness gate, glare on the
// glass for back views; 1920x1200 and 2592x2048 frames, stored as the rigs store them (8-bit PNG,
// 8-bit paletted BMP, Mono12 in 16-bit PNG). Every class has front and back views turned by
// 0/90/180/270 degrees, so that ids can be checked from both sides of the glass.
//
// The corpus is generated, not shipped: the same options give the same bytes (docs/detection.md,
// "Hard corpus").

#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "rigcal/calib/formats/rig_config.h"

namespace rigcal {

struct CorpusCase {
  std::string cls;     // the class, e.g. "squares-12px"
  std::string name;    // unique: "<class>/<index>"
  std::string format;  // "png8", "bmp8" or "png12": how file_bytes is encoded
  std::string file_bytes;
  int cols = 0;  // inner corners
  int rows = 0;
  Side side = Side::kFront;
  cv::Size size;
  std::vector<cv::Point2f> truth;  // truth[id], id = j * cols + i in the board frame
  double square_px = 0;            // the nominal size of a square at the board's centre
};

struct CorpusOptions {
  int per_class = 4;  // views per class: turns 0/90/180/270, front and back alternating
  std::uint64_t seed = 1;
  std::vector<std::string> classes;  // empty: every class
};

// The class names in a fixed order.
std::vector<std::string> detection_corpus_classes();

// Throws std::invalid_argument for an unknown class name or per_class < 1.
std::vector<CorpusCase> render_detection_corpus(const CorpusOptions& options);

}  // namespace rigcal
