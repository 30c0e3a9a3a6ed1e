// detect_board on the hard corpus (detection_corpus.h) against its exact truth: every class found
// in every view, every id on its true corner from the front and the back at 0/90/180/270 degrees,
// boards cut by each image edge included, as decoded from the files rigs write (8-bit PNG,
// paletted BMP, Mono12 PNG). The comparison with OpenCV's SB on the same images is in
// board_detector_accuracy_test.cc (slow); the timings are in board_detector_bench.
// RIGCAL_CORPUS_VIEWS_PER_CLASS (the sanitizer builds set 2) renders fewer views of each class.

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <map>

#include "rigcal/calib/detect/board_detector.h"
#include "rigcal/calib/sim/detection_corpus.h"
#include "support/corpus_case_image.h"

namespace rigcal {
namespace {

int views_per_class() {
  const char* env = std::getenv("RIGCAL_CORPUS_VIEWS_PER_CLASS");
  return env ? std::max(1, std::atoi(env)) : CorpusOptions{}.per_class;
}

const std::vector<CorpusCase>& corpus() {
  static const std::vector<CorpusCase> c = [] {
    CorpusOptions o;
    o.per_class = views_per_class();
    return render_detection_corpus(o);
  }();
  return c;
}

cv::Mat decoded(const CorpusCase& c) {
  const LoadedImage img = test::decode_case(c);
  EXPECT_TRUE(img.error.empty()) << c.name << ": " << img.error;
  return img.image;
}

// An even x even board (40x30) has no unique numbering: its ids are the truth's or the truth's
// half turn, whichever the view's own rule picked.
std::vector<cv::Point2f> truth_as_numbered(const CorpusCase& c, const BoardDetection& d) {
  if (d.orientation_unique) return c.truth;
  std::vector<cv::Point2f> turned(c.truth.rbegin(), c.truth.rend());
  return cv::norm(d.corners[0] - c.truth[0]) < cv::norm(d.corners[0] - turned[0]) ? c.truth : turned;
}

TEST(BoardDetectorHardCorpus, EveryViewFoundWithEveryIdOnItsTrueCorner) {
  ASSERT_EQ(corpus().size(), static_cast<std::size_t>(views_per_class()) * detection_corpus_classes().size());
  std::map<std::string, std::pair<double, int>> error_by_class;
  for (const CorpusCase& c : corpus()) {
    DetectorOptions o;
    o.cols = c.cols;
    o.rows = c.rows;
    o.side = c.side;
    o.need_unique_orientation = board_orientation_problem(c.cols, c.rows).empty();
    const BoardDetection d = detect_board(decoded(c), o);
    EXPECT_TRUE(d.found) << c.name << ": " << d.reason;
    if (!d.found) continue;
    ASSERT_EQ(d.corners.size(), c.truth.size());
    const std::vector<cv::Point2f> truth = truth_as_numbered(c, d);
    int displaced = 0;
    for (std::size_t id = 0; id < truth.size(); ++id) {
      const double e = cv::norm(d.corners[id] - truth[id]);
      // A wrong id is at least a square away; a glare spot on a corner can move it by a pixel
      // or two, which the solve's outlier rejection is for.
      ASSERT_LT(e, 0.5 * c.square_px) << c.name << ": id " << id << " is not on its corner (" << e << " px)";
      if (e > 1.0) ++displaced;
      error_by_class[c.cls].first += e;
    }
    error_by_class[c.cls].second += static_cast<int>(truth.size());
    EXPECT_LE(displaced, c.cls == "glare" ? 8 : 0) << c.name;  // 8 glare spots per view
    if (c.format == "png12") {
      EXPECT_EQ(d.luminance.rfind("mono16>>", 0), 0u) << c.name << ": " << d.luminance;
    }
  }
  // Every class at most 0.1 px on average (SB + CALIB_CB_ACCURACY measures 0.02-0.07 px on them).
  for (const auto& [cls, sum] : error_by_class) {
    const double mean = sum.first / sum.second;
    std::printf("%-14s mean corner error %.4f px\n", cls.c_str(), mean);
    EXPECT_LT(mean, cls == "glare" ? 0.15 : 0.1) << cls;
  }
}

// The outer ring of squares is cut by the image edge on one side: the corners are all inside, the
// refinement windows are clipped to the image, and the whole-board check is decided on the other
// sides and says which it could not decide.
TEST(BoardDetectorHardCorpus, BoardsCutByEachImageEdgeAreFoundAndSayWhatWasNotChecked) {
  int edge_views = 0, undecided = 0;
  for (const CorpusCase& c : corpus()) {
    if (c.cls.rfind("edge-", 0) != 0) continue;
    ++edge_views;
    DetectorOptions o;
    o.cols = c.cols;
    o.rows = c.rows;
    o.side = c.side;
    const cv::Mat image = decoded(c);
    const BoardDetection d = detect_board(image, o);
    ASSERT_TRUE(d.found) << c.name << ": " << d.reason;
    double nearest_edge = 1e30;
    for (std::size_t id = 0; id < c.truth.size(); ++id) {
      EXPECT_LT(cv::norm(d.corners[id] - c.truth[id]), 0.2) << c.name << " id " << id;
      const cv::Point2f p = c.truth[id];
      nearest_edge = std::min({nearest_edge, static_cast<double>(p.x), static_cast<double>(p.y),
                               image.cols - 1.0 - p.x, image.rows - 1.0 - p.y});
    }
    // The corpus puts the outermost corners 0.35 squares from the edge: the ring is cut.
    EXPECT_LT(nearest_edge, 0.5 * c.square_px) << c.name;
    // The cut side is decided from its visible part when a tilt leaves enough of it in the image.
    EXPECT_TRUE(d.note.empty() || d.note.find("undecided on 1 side") != std::string::npos)
        << c.name << ": " << d.note;
    undecided += !d.note.empty();
  }
  EXPECT_EQ(edge_views, 4 * views_per_class());  // four edge classes
  EXPECT_GE(undecided, views_per_class());
}

// A larger print cut by the image edge: with the rig file's board smaller than the print, a view
// whose extra squares lie beyond the visible sides is still refused.
TEST(BoardDetectorHardCorpus, SubGridOfALargerBoardAtTheEdgeIsRefused) {
  int checked = 0;
  for (const CorpusCase& c : corpus()) {
    if (c.cls != "edge-left" && c.cls != "edge-top") continue;
    DetectorOptions o;
    o.cols = c.cols - 2;  // 26x17 asked on a 28x17 print: two columns continue on one side at least
    o.rows = c.rows;
    o.side = c.side;
    const BoardDetection d = detect_board(decoded(c), o);
    EXPECT_FALSE(d.found) << c.name;
    ++checked;
  }
  EXPECT_EQ(checked, 2 * views_per_class());
}

}  // namespace
}  // namespace rigcal
