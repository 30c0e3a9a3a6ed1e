// Coverage and readiness from hand-made set analyses whose corner positions put a known number
// of corners into known heat-map cells.

#include "rigcal/app/coverage.h"

#include <gtest/gtest.h>

namespace {

using rigcal::app::CoverageThresholds;
using rigcal::app::FrameAnalysis;
using rigcal::app::SetAnalysis;

// A found view of `camera` with one corner at the centre of each listed cell of an 8 x 6 grid
// over a 800 x 600 image (cells are 100 px square).
FrameAnalysis view(const std::string& camera, const std::vector<std::pair<int, int>>& cells, double tilt) {
  FrameAnalysis f;
  f.camera = camera;
  f.found = true;
  f.image_size = cv::Size(800, 600);
  f.tilt_deg = tilt;
  for (auto [cx, cy] : cells) f.corners.emplace_back(cx * 100.0f + 50.0f, cy * 100.0f + 50.0f);
  return f;
}

SetAnalysis set(int id, const std::string& kind, std::vector<FrameAnalysis> frames) {
  SetAnalysis s;
  s.id = id;
  s.kind = kind;
  s.frames = std::move(frames);
  return s;
}

std::vector<std::pair<int, int>> all_cells_in_rows(int y0, int y1) {
  std::vector<std::pair<int, int>> cells;
  for (int y = y0; y < y1; ++y) {
    for (int x = 0; x < 8; ++x) cells.emplace_back(x, y);
  }
  return cells;
}

TEST(Coverage, CountsCornersPerCellAndViewsPerKind) {
  std::map<int, SetAnalysis> sets;
  sets[1] = set(1, "intrinsic", {view("a", {{0, 0}, {0, 0}, {7, 5}}, 10)});
  sets[2] = set(2, "global", {view("a", {{0, 0}}, 30), view("b", {{3, 3}}, 5)});
  FrameAnalysis missed = view("b", {{1, 1}}, 0);
  missed.found = false;  // not found: must not count
  sets[3] = set(3, "global", {view("a", {{1, 0}}, 20), missed});
  const auto cov = rigcal::app::compute_coverage({"a", "b"}, sets, CoverageThresholds{});
  ASSERT_EQ(cov.cameras.size(), 2u);
  const auto& a = cov.cameras[0];
  EXPECT_EQ(a.heat.at<int>(0, 0), 3);
  EXPECT_EQ(a.heat.at<int>(5, 7), 1);
  EXPECT_EQ(a.heat.at<int>(0, 1), 1);
  EXPECT_EQ(a.intrinsic_views, 1);
  EXPECT_EQ(a.global_views, 2);
  EXPECT_DOUBLE_EQ(a.intrinsic_cell_fraction, 2.0 / 48.0);
  EXPECT_DOUBLE_EQ(a.tilt_min_deg, 10);
  EXPECT_DOUBLE_EQ(a.tilt_max_deg, 30);
  EXPECT_EQ(cv::countNonZero(cov.cameras[1].heat), 1);
  EXPECT_EQ(cov.complete_global_sets, 1);  // set 3: b did not find the board
  EXPECT_FALSE(cov.ready);
}

TEST(Coverage, ReadyExactlyWhenEveryThresholdIsMet) {
  CoverageThresholds t;
  t.min_intrinsic_views = 2;
  t.min_global_sets = 1;
  std::map<int, SetAnalysis> sets;
  // Intrinsic views reaching rows 0..2 and 3..4: 40 of 48 cells (83 %), tilts 0 and 25 deg.
  sets[1] = set(1, "intrinsic", {view("a", all_cells_in_rows(0, 3), 0)});
  sets[2] = set(2, "intrinsic", {view("a", all_cells_in_rows(3, 5), 25)});
  sets[3] = set(3, "global", {view("a", {{4, 4}}, 12)});
  auto cov = rigcal::app::compute_coverage({"a"}, sets, t);
  EXPECT_TRUE(cov.cameras[0].ready) << (cov.cameras[0].missing.empty() ? "" : cov.cameras[0].missing[0]);
  EXPECT_TRUE(cov.ready);

  t.min_cell_fraction = 0.9;  // 83 % is now too little
  cov = rigcal::app::compute_coverage({"a"}, sets, t);
  EXPECT_FALSE(cov.cameras[0].ready);
  ASSERT_EQ(cov.cameras[0].missing.size(), 1u);
  EXPECT_NE(cov.cameras[0].missing[0].find("83%"), std::string::npos) << cov.cameras[0].missing[0];

  t.min_cell_fraction = 0.6;
  t.min_tilt_range_deg = 30;  // span is 25
  cov = rigcal::app::compute_coverage({"a"}, sets, t);
  EXPECT_FALSE(cov.cameras[0].ready);

  t.min_tilt_range_deg = 20;
  t.min_global_sets = 2;
  cov = rigcal::app::compute_coverage({"a"}, sets, t);
  EXPECT_TRUE(cov.cameras[0].ready);
  EXPECT_FALSE(cov.ready);
}

}  // namespace
