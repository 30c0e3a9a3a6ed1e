#pragma once
// The checkerboard's corner numbering and square colours: the rules the detector numbers by, the
// simulator renders by and the print must follow (docs/detection.md).
//
// Numbering. Inner corner (i, j), i in [0, cols), j in [0, rows), sits at (i s, j s, 0) on the
// print; its id is j*cols + i and BoardDetection::corners[id] is its image position.
//
// Colours. Square (a, b) is the square
// [a s, (a+1) s] x [b s, (b+1) s] of the print, a in [-1, cols-1], b in [-1, rows-1], so the board
// has (cols+1) x (rows+1) squares. Square (a, b) is BLACK when a + b is even: the square whose
// corner is inner corner (0, 0) and that extends towards +x, +y (square (0, 0)) is black, and so is
// the outer corner square (-1, -1) beyond it.

#include <string>

namespace rigcal {

inline int corner_id(int i, int j, int cols) { return j * cols + i; }
inline bool square_is_black(int a, int b) { return ((a + b) % 2 + 2) % 2 == 0; }

// Empty for a board whose orientation the colours fix (one odd, one even count); otherwise the
// error to show, naming the fix.
std::string board_orientation_problem(int cols, int rows);

}  // namespace rigcal
