// Ids follow the board frame whichever side of the glass the camera is on and however the board
// is turned: checked on rendered views whose truth is the projection of (i s, j s, 0).

#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <stdexcept>
#include <string>

#include "rigcal/calib/detect/board_detector.h"
#include "support/checkerboard_render.h"

namespace rigcal {
namespace {

test::ViewSpec small_view(int cols, int rows, Side side, double turn) {
  test::ViewSpec v;
  v.cols = cols;
  v.rows = rows;
  v.square = 20;
  v.size = cv::Size(1000, 800);
  v.focal_px = 1000;
  v.distance = 250 + 20.0 * std::max(cols, rows);
  v.side = side;
  v.turn_deg = turn;
  v.tilt_x_deg = 15;
  v.tilt_y_deg = -10;
  v.blur_sigma_px = 0.7;
  v.noise_sigma = 1;
  v.supersample = 4;
  return v;
}

double max_id_error(const BoardDetection& d, const test::RenderedView& r) {
  double worst = 0;
  for (size_t k = 0; k < r.truth.size(); ++k) worst = std::max(worst, cv::norm(d.corners[k] - r.truth[k]));
  return worst;
}

struct Case {
  int cols, rows;
  Side side;
  double turn;
};

class NumberingTest : public ::testing::TestWithParam<Case> {};

TEST_P(NumberingTest, EveryIdLandsOnItsPhysicalCorner) {
  const Case c = GetParam();
  const test::RenderedView r = test::render_view(small_view(c.cols, c.rows, c.side, c.turn));
  DetectorOptions o;
  o.cols = c.cols;
  o.rows = c.rows;
  o.side = c.side;
  const BoardDetection d = detect_board(test::to_mono8(r.image), o);
  ASSERT_TRUE(d.found) << d.reason;
  ASSERT_EQ(d.corners.size(), r.truth.size());
  EXPECT_TRUE(d.orientation_unique);
  // Neighbouring corners are ~40 px apart: a wrong id would be off by that much.
  EXPECT_LT(max_id_error(d, r), 0.3);
}

std::string case_name(const ::testing::TestParamInfo<Case>& info) {
  const Case& c = info.param;
  return std::to_string(c.cols) + "x" + std::to_string(c.rows) + "_" + to_string(c.side) + "_" +
         std::to_string(static_cast<int>(c.turn));
}

INSTANTIATE_TEST_SUITE_P(FrontAndBackAtQuarterTurns, NumberingTest,
                         ::testing::Values(Case{9, 6, Side::kFront, 0}, Case{9, 6, Side::kFront, 90},
                                           Case{9, 6, Side::kFront, 180}, Case{9, 6, Side::kFront, 270},
                                           Case{9, 6, Side::kBack, 0}, Case{9, 6, Side::kBack, 90},
                                           Case{9, 6, Side::kBack, 180}, Case{9, 6, Side::kBack, 270},
                                           Case{6, 9, Side::kFront, 90}, Case{6, 9, Side::kBack, 180},
                                           Case{14, 13, Side::kFront, 0}, Case{14, 13, Side::kFront, 90},
                                           Case{14, 13, Side::kBack, 180}, Case{14, 13, Side::kBack, 270}),
                         case_name);

TEST(Numbering, WrongSideDeclaredGivesTheMirroredIds) {
  // A back view declared front must not silently agree with the truth: the side is what fixes
  // the mirror.
  const test::RenderedView r = test::render_view(small_view(9, 6, Side::kBack, 0));
  DetectorOptions o;
  o.cols = 9;
  o.rows = 6;
  o.side = Side::kFront;
  const BoardDetection d = detect_board(test::to_mono8(r.image), o);
  ASSERT_FALSE(d.corners.empty()) << d.reason;
  EXPECT_GT(max_id_error(d, r), 10.0);
}

TEST(Numbering, IdIsRowMajorAlongCols) {
  EXPECT_EQ(corner_id(0, 0, 9), 0);
  EXPECT_EQ(corner_id(8, 0, 9), 8);
  EXPECT_EQ(corner_id(0, 1, 9), 9);
  EXPECT_EQ(corner_id(8, 5, 9), 53);
}

TEST(Numbering, ColourRuleSquareZeroIsBlackAndNeighboursAlternate) {
  EXPECT_TRUE(square_is_black(0, 0));
  EXPECT_TRUE(square_is_black(-1, -1));
  EXPECT_FALSE(square_is_black(-1, 0));
  EXPECT_FALSE(square_is_black(0, -1));
  for (int a = -1; a < 8; ++a)
    for (int b = -1; b < 5; ++b) {
      EXPECT_NE(square_is_black(a, b), square_is_black(a + 1, b));
      EXPECT_NE(square_is_black(a, b), square_is_black(a, b + 1));
    }
}

TEST(Numbering, HalfTurnChangesCornerColoursExactlyForOddTimesEvenBoards) {
  // A half turn maps square (a, b) to (cols-2-a, rows-2-b); the colours can tell the two apart
  // exactly when that flips the colour, which is the rule board_orientation_problem encodes.
  for (int cols = 2; cols <= 15; ++cols)
    for (int rows = 2; rows <= 15; ++rows) {
      const bool flips = square_is_black(-1, -1) != square_is_black(cols - 1, rows - 1);
      EXPECT_EQ(flips, board_orientation_problem(cols, rows).empty()) << cols << "x" << rows;
    }
}

TEST(Numbering, AmbiguousBoardsAreRefusedForGlobalSetsNamingTheFix) {
  for (auto [cols, rows] : {std::pair{8, 6}, std::pair{7, 5}, std::pair{9, 9}}) {
    DetectorOptions o;
    o.cols = cols;
    o.rows = rows;
    o.need_unique_orientation = true;
    try {
      validate_detector_options(o);
      ADD_FAILURE() << cols << "x" << rows << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("one odd and one even"), std::string::npos) << e.what();
    }
    o.need_unique_orientation = false;
    EXPECT_NO_THROW(validate_detector_options(o));
  }
  DetectorOptions tiny;
  tiny.cols = 1;
  tiny.rows = 6;
  EXPECT_THROW(validate_detector_options(tiny), std::invalid_argument);
}

TEST(Numbering, AmbiguousBoardInAnIntrinsicSetIsConsistentWithinTheView) {
  // 8x6 seen from the front turned by 180 degrees: ids are the truth's or its half turn, never
  // a mixture, and the detection says the orientation is not unique.
  for (double turn : {0.0, 180.0}) {
    const test::RenderedView r = test::render_view(small_view(8, 6, Side::kFront, turn));
    DetectorOptions o;
    o.cols = 8;
    o.rows = 6;
    o.need_unique_orientation = false;
    const BoardDetection d = detect_board(test::to_mono8(r.image), o);
    ASSERT_TRUE(d.found) << d.reason;
    EXPECT_FALSE(d.orientation_unique);
    double direct = 0, turned = 0;
    for (int j = 0; j < 6; ++j)
      for (int i = 0; i < 8; ++i) {
        const cv::Point2f p = d.corners[static_cast<size_t>(corner_id(i, j, 8))];
        direct = std::max(direct, cv::norm(p - r.truth[static_cast<size_t>(corner_id(i, j, 8))]));
        turned = std::max(turned, cv::norm(p - r.truth[static_cast<size_t>(corner_id(7 - i, 5 - j, 8))]));
      }
    EXPECT_LT(std::min(direct, turned), 0.3) << "turn " << turn;
  }
}

}  // namespace
}  // namespace rigcal
