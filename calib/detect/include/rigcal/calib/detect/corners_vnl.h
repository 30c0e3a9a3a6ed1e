#pragma once
// mrcal's corners.vnl (the --corners-cache of mrcal-calibrate-cameras): header "# filename x y
// level", then W*H rows per image, width index fastest (row k is corner id k of the board frame,
// W = cols, H = rows), or the single row "filename - - -" for an image without detection. level is
// mrcal's decimation level (weight 0.5^level); "-" or a negative level marks a corner to ignore.

#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace rigcal {

struct VnlEntry {
  std::string filename;
  std::vector<cv::Point2f> corners;  // cols*rows, or empty: no detection
  std::vector<int> levels;           // same size as corners; -1 = ignore this corner
  int line = 0;                      // parse_corners_vnl: the line of the entry's first row
};

// Throws std::invalid_argument when an entry has neither 0 nor cols*rows corners, or a filename
// with white space (mrcal cannot read it).
std::string corners_vnl_to_string(const std::vector<VnlEntry>& entries, int cols, int rows);
void write_corners_vnl(const std::string& path, const std::vector<VnlEntry>& entries, int cols,
                       int rows);  // atomic

// Throws FormatError naming source and line (bad number, a partial block of rows, wrong header).
std::vector<VnlEntry> parse_corners_vnl(const std::string& text, const std::string& source_name, int cols,
                                        int rows);
std::vector<VnlEntry> load_corners_vnl(const std::string& path, int cols, int rows);

}  // namespace rigcal
