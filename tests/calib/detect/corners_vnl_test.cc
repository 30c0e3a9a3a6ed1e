// mrcal's corners.vnl: what we write mrcal can read (layout checked line by line against the
// format mrcal-calibrate-cameras documents), and what mrcal writes we read.

#include "rigcal/calib/detect/corners_vnl.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <sstream>
#include <stdexcept>

#include "rigcal/calib/formats/format_error.h"
#include "support/scratch_dir.h"

namespace rigcal {
namespace {

std::vector<std::string> lines_of(const std::string& s) {
  std::vector<std::string> out;
  std::istringstream in(s);
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

VnlEntry grid_entry(const std::string& name, int cols, int rows, float offset) {
  VnlEntry e;
  e.filename = name;
  for (int j = 0; j < rows; ++j)
    for (int i = 0; i < cols; ++i) {
      e.corners.emplace_back(offset + 10.f * i + 0.125f, offset + 20.f * j + 0.5f);
      e.levels.push_back(0);
    }
  return e;
}

TEST(CornersVnl, WritesHeaderThenWidthFastestRowsAndDashesForMisses) {
  VnlEntry miss;
  miss.filename = "frame1-cam0.png";
  const std::string text = corners_vnl_to_string({grid_entry("frame0-cam0.png", 3, 2, 100), miss}, 3, 2);
  const auto l = lines_of(text);
  ASSERT_EQ(l.size(), 1u + 6u + 1u);
  EXPECT_EQ(l[0], "# filename x y level");
  EXPECT_EQ(l[1], "frame0-cam0.png 100.12500 100.50000 0");
  EXPECT_EQ(l[2], "frame0-cam0.png 110.12500 100.50000 0");  // i (width) runs fastest
  EXPECT_EQ(l[4], "frame0-cam0.png 100.12500 120.50000 0");
  EXPECT_EQ(l[7], "frame1-cam0.png - - -");
}

TEST(CornersVnl, RoundTrips) {
  VnlEntry miss;
  miss.filename = "b.png";
  VnlEntry a = grid_entry("a.png", 9, 6, 3.25f);
  a.levels[5] = -1;  // an ignored corner survives as such
  a.levels[7] = 2;
  const std::vector<VnlEntry> in{a, miss, grid_entry("c.png", 9, 6, 700)};
  const auto out = parse_corners_vnl(corners_vnl_to_string(in, 9, 6), "mem", 9, 6);
  ASSERT_EQ(out.size(), 3u);
  EXPECT_TRUE(out[1].corners.empty());
  for (size_t e : {size_t{0}, size_t{2}}) {
    ASSERT_EQ(out[e].corners.size(), 54u);
    EXPECT_EQ(out[e].filename, in[e].filename);
    for (size_t k = 0; k < 54; ++k) {
      EXPECT_EQ(out[e].levels[k], in[e].levels[k]);
      if (in[e].levels[k] >= 0) {
        EXPECT_NEAR(cv::norm(out[e].corners[k] - in[e].corners[k]), 0, 1e-4);
      }
    }
  }
  const test::ScratchDir scratch("corners-vnl");
  const std::string path = (scratch.path() / "corners.vnl").string();
  write_corners_vnl(path, in, 9, 6);
  EXPECT_EQ(load_corners_vnl(path, 9, 6).size(), 3u);
}

TEST(CornersVnl, ReadsMrcalStyleFilesWithCommentsAndNoLevelColumn) {
  // vnlog: lines starting "##" or "#!" are comments, never the legend (mrgingham's first line is one).
  const std::string commented =
      "#! /usr/bin/vnl-filter\n"
      "## generated with mrgingham --gridn 2 f*.jpg\n"
      "# filename x y level\n"
      "f0.jpg 1 2 0\nf0.jpg 3 4 1\nf0.jpg 5 6 0\nf0.jpg 7 8 2\n"
      "f1.jpg - -\n";  // mrgingham's row for an image without a detection
  const auto m = parse_corners_vnl(commented, "x.vnl", 2, 2);
  ASSERT_EQ(m.size(), 2u);
  EXPECT_EQ(m[0].levels, (std::vector<int>{0, 1, 0, 2}));
  EXPECT_EQ(m[0].line, 4);
  EXPECT_TRUE(m[1].corners.empty());
  EXPECT_EQ(m[1].line, 8);
  EXPECT_THROW(parse_corners_vnl("## only a comment\nf 1 2 0\n", "x.vnl", 1, 1), FormatError);  // no legend
  const std::string ok =
      "# filename x y\n"
      "f0.jpg 1 2\nf0.jpg 3 4\nf0.jpg 5 6\nf0.jpg 7 8\n"
      "# a comment\n"
      "f1.jpg - -\n";
  const auto e = parse_corners_vnl(ok, "x.vnl", 2, 2);
  ASSERT_EQ(e.size(), 2u);
  EXPECT_EQ(e[0].corners[3], cv::Point2f(7, 8));
  EXPECT_EQ(e[0].levels, (std::vector<int>{0, 0, 0, 0}));
  EXPECT_TRUE(e[1].corners.empty());
}

// A file rigcal writes gives back the very floats it was written from, small coordinates included.
TEST(CornersVnl, CoordinatesReadBackExactly) {
  VnlEntry e;
  e.filename = "a.png";
  for (float v : {0.000123f, 0.1f, 1.f / 3, 63.99999f, 100.123451f, 127.77777f, 1023.5f, 2591.9999f}) {
    e.corners.emplace_back(v, std::nextafter(v, 0.f));
  }
  const auto out = parse_corners_vnl(corners_vnl_to_string({e}, 8, 1), "mem", 8, 1);
  ASSERT_EQ(out.size(), 1u);
  for (size_t k = 0; k < e.corners.size(); ++k) {
    EXPECT_EQ(out[0].corners[k].x, e.corners[k].x) << k;
    EXPECT_EQ(out[0].corners[k].y, e.corners[k].y) << k;
  }
}

TEST(CornersVnl, ErrorsNameTheLine) {
  auto line_of = [](const std::string& text) {
    try {
      parse_corners_vnl(text, "c.vnl", 2, 2);
    } catch (const FormatError& e) {
      EXPECT_EQ(e.file(), "c.vnl");
      return e.line();
    }
    return -1;
  };
  EXPECT_EQ(line_of("f 1 2 0\n"), 1);  // no legend
  EXPECT_EQ(line_of("# filename x y level\nf 1 2 0\nf 1 2\n"), 3);
  EXPECT_EQ(line_of("# filename x y level\nf 1 2 0\nf 1 zz 0\nf 1 2 0\nf 1 2 0\n"), 3);
  EXPECT_EQ(line_of("# filename x y level\nf 1 2 0\nf 1 2 0\ng - - -\n"), 2);  // a partial block
  EXPECT_EQ(line_of("# file x y\n"), 1);
}

TEST(CornersVnl, RefusesWhatMrcalCouldNotRead) {
  VnlEntry spaced = grid_entry("my frame.png", 2, 2, 0);
  EXPECT_THROW(corners_vnl_to_string({spaced}, 2, 2), std::invalid_argument);
  EXPECT_THROW(corners_vnl_to_string({grid_entry("a.png", 2, 2, 0)}, 3, 2), std::invalid_argument);
}

}  // namespace
}  // namespace rigcal
