// The localisation stage against the truth of rendered views: the junction lattice's region must
// contain the board and its square size must be the rendered one; boards cut by each image edge,
// and small far boards, must be located at all (the detector's tests check their ids).

#include "rigcal/calib/detect/board_locator.h"

#include <gtest/gtest.h>

#include "rigcal/calib/detect/board_detector.h"
#include "rigcal/calib/sim/detection_corpus.h"
#include "support/corpus_case_image.h"

namespace rigcal {
namespace {

cv::Mat decoded_gray(const CorpusCase& c) {
  const LoadedImage img = test::decode_case(c);
  EXPECT_TRUE(img.error.empty()) << c.name << ": " << img.error;
  return to_gray8(img.image, "");
}

TEST(BoardLocator, RegionContainsTheBoardAndMeasuresItsSquares) {
  CorpusOptions o;
  o.per_class = 2;
  o.classes = {"squares-8px", "squares-12px", "squares-21px", "board-40x30", "clutter", "dark"};
  for (const CorpusCase& c : render_detection_corpus(o)) {
    const cv::Mat gray = decoded_gray(c);
    const std::vector<BoardRegion> regions = find_board_regions(gray, c.cols * c.rows / 2);
    ASSERT_FALSE(regions.empty()) << c.name;
    const BoardRegion& r = regions.front();
    for (const cv::Point2f& p : c.truth)
      ASSERT_TRUE(r.box.contains(cv::Point(cvRound(p.x), cvRound(p.y))))
          << c.name << ": corner " << p << " outside " << r.box;
    // The nominal size holds at the board's centre; tilt (up to 30 degrees) shortens one axis.
    EXPECT_GT(r.square_px, 0.75 * c.square_px) << c.name;
    EXPECT_LT(r.square_px, 1.15 * c.square_px) << c.name;
    EXPECT_GE(r.junctions, c.cols * c.rows * 3 / 4) << c.name;
  }
}

TEST(BoardLocator, NoLatticeInAFrameWithoutABoard) {
  cv::Mat noise(1200, 1920, CV_8UC1);
  cv::randu(noise, 0, 255);
  EXPECT_TRUE(find_board_regions(noise, 28 * 17 / 2).empty());
  EXPECT_TRUE(find_board_regions(cv::Mat::zeros(1200, 1920, CV_8UC1), 28 * 17 / 2).empty());
  std::vector<cv::Point2f> grid;
  std::string method;
  EXPECT_FALSE(locate_board_grid(cv::Mat::zeros(1200, 1920, CV_8UC1), cv::Size(28, 17), &grid, &method));
}

TEST(BoardLocator, GridWithinAboutAPixelOfTheTruthAtEverySquareSize) {
  CorpusOptions o;
  o.per_class = 2;
  o.classes = {"squares-8px", "squares-12px", "squares-16px", "squares-21px", "edge-left", "edge-bottom"};
  for (const CorpusCase& c : render_detection_corpus(o)) {
    std::vector<cv::Point2f> grid;
    std::string method;
    ASSERT_TRUE(locate_board_grid(decoded_gray(c), cv::Size(c.cols, c.rows), &grid, &method)) << c.name;
    ASSERT_EQ(grid.size(), c.truth.size());
    // The grid's own order is not the board's numbering: compare each point with its nearest truth.
    // Coarse means about a pixel: the refinement's windows are at least 2 px.
    for (const cv::Point2f& p : grid) {
      double best = 1e30;
      for (const cv::Point2f& q : c.truth) best = std::min(best, static_cast<double>(cv::norm(p - q)));
      EXPECT_LT(best, 1.5) << c.name << " (" << method << ")";
    }
  }
}

}  // namespace
}  // namespace rigcal
