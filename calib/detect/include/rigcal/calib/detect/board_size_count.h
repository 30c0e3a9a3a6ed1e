#pragma once
// How many inner corners the board in an image has, for naming a rig file that describes another
// board ("the images show a 9x6 board; the rig file says 14x13") after one set's images instead of
// the whole session's.
//
// OpenCV's sector-based detector with CALIB_CB_LARGER finds a board larger than the pattern it is
// asked for and says its size (findChessboardCornersSB's meta output is columns x rows); it runs
// on the board locator's largest lattice of X-junctions (board_locator.h), rescaled to squares of
// about 24 px, or on the frame reduced to 1280 px when there is none. It can take in a row of the
// surround beside a thin margin, so the count (and one corner less each way) is confirmed by
// locating that grid on the frame (locate_board_grid). Only for images that failed with the rig
// file's size.

#include <opencv2/core.hpp>
#include <optional>

namespace rigcal {

// The board's inner corners (width >= height), or nothing when no board can be counted. gray is
// CV_8UC1.
std::optional<cv::Size> count_board_corners(const cv::Mat& gray);

}  // namespace rigcal
