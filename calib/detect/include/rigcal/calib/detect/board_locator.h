#pragma once
// Coarse localisation of a checkerboard's inner-corner grid at any scale (docs/detection.md,
// "Localisation"): where the board is and how large its squares are is estimated first, from the
// image's X-junctions, and OpenCV's detectors then run on the board's region rescaled so that its
// squares have the size they work best at. Neither detector finds squares much below 16 px, and
// both slow down with the image's area, so a fixed reduction of the whole frame either loses small
// far boards or costs seconds on large frames.

#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace rigcal {

// A place where the image has a regular lattice of X-junctions: the checkerboard's inner corners
// are X-junctions (two dark and two bright quadrants), spaced by a square.
struct BoardRegion {
  cv::Rect box;          // full-resolution pixels, with a margin of about 1.5 squares
  double square_px = 0;  // median spacing of neighbouring junctions, full-resolution pixels
  int junctions = 0;     // junctions in the lattice
};

// Regions in decreasing number of junctions, at most max_regions, each with at least
// min_junctions junctions. gray is CV_8UC1.
std::vector<BoardRegion> find_board_regions(const cv::Mat& gray, int min_junctions, int max_regions = 2);

// The grid of pattern.width x pattern.height inner corners in the detector's order (row by row,
// pattern.width per row), to about a pixel; false when no stage finds it. method names the stage
// that did and its image size, e.g. "classic@648x512" or "classic@region 411x305 x2".
bool locate_board_grid(const cv::Mat& gray, cv::Size pattern, std::vector<cv::Point2f>* grid,
                       std::string* method);

}  // namespace rigcal
