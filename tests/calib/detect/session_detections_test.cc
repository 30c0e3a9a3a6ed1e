// A session's detections from the detector and from a corners.vnl: the same frames, the same
// corners, and every way a corners.vnl can break the session or the rig-wide numbering refused by
// file and line.

#include "rigcal/calib/detect/session_detections.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "rigcal/calib/detect/corners_vnl.h"
#include "rigcal/calib/detect/rig_detector_options.h"
#include "rigcal/calib/formats/format_error.h"
#include "rigcal/calib/sim/sim_session.h"
#include "support/scratch_dir.h"
#include "support/sim_test_rig.h"

namespace rigcal {
namespace {

namespace fs = std::filesystem;

// One rendered session (front and back camera, 2 global sets, 1 intrinsic set each) for the suite.
class SessionDetections : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scratch_ = new test::ScratchDir("session-detections");
    dir_ = new fs::path(scratch_->path());
    rig_ = new RigConfig(test::sim_test_rig({Side::kFront, Side::kBack}));
    save_rig_config((*dir_ / "rig.yaml").string(), *rig_);
    SimSessionOptions o;
    o.rig_path = (*dir_ / "rig.yaml").string();
    o.out_dir = session();
    o.global_sets = 2;
    o.intrinsic_sets = 1;
    o.seed = 5;
    render_session(o);
    std::vector<std::string> warnings;
    detected_ = new std::vector<SessionFrame>(list_session_frames(session(), *rig_, &warnings));
    detect_session_frames(detected_, *rig_, nullptr);
  }
  static void TearDownTestSuite() {
    delete dir_;
    delete scratch_;
    delete rig_;
    delete detected_;
  }
  static std::string session() { return (*dir_ / "session").string(); }

  // The detections as corners.vnl entries, session-relative names, in frame order.
  static std::vector<VnlEntry> entries() {
    std::vector<VnlEntry> out;
    for (const SessionFrame& f : *detected_) {
      VnlEntry e;
      e.filename = f.file;
      e.corners = f.detection.corners;
      e.levels.assign(e.corners.size(), 0);
      out.push_back(e);
    }
    return out;
  }

  // Writes the entries and reads them into the session's frames; the FormatError's text, or "".
  static std::string read(const std::vector<VnlEntry>& e, std::vector<SessionFrame>* frames = nullptr,
                          int* line = nullptr) {
    const std::string path = (*dir_ / "corners.vnl").string();
    write_corners_vnl(path, e, rig_->board.cols, rig_->board.rows);
    std::vector<std::string> warnings;
    std::vector<SessionFrame> f = list_session_frames(session(), *rig_, &warnings);
    try {
      read_session_corners(&f, session(), *rig_, path);
    } catch (const FormatError& err) {
      if (line) *line = err.line();
      return err.what();
    }
    if (frames) *frames = f;
    return "";
  }

  // The first corners.vnl line of entry k (header, then cols*rows rows per entry with corners).
  static int first_line(const std::vector<VnlEntry>& e, size_t k) {
    int line = 2;
    for (size_t i = 0; i < k; ++i) line += e[i].corners.empty() ? 1 : static_cast<int>(e[i].corners.size());
    return line;
  }

  static size_t first_global_back() {
    for (size_t k = 0; k < detected_->size(); ++k) {
      const SessionFrame& f = (*detected_)[k];
      if (f.kind == SetKind::kGlobal && rig_->cameras[static_cast<size_t>(f.camera)].side == Side::kBack)
        return k;
    }
    throw std::logic_error("no global back view");
  }

  static inline test::ScratchDir* scratch_ = nullptr;
  static inline fs::path* dir_ = nullptr;
  static inline RigConfig* rig_ = nullptr;
  static inline std::vector<SessionFrame>* detected_ = nullptr;
};

TEST_F(SessionDetections, FramesAreNamedRelativeToTheSessionAndAllDetected) {
  ASSERT_EQ(detected_->size(), 2u * 2u + 2u);
  EXPECT_EQ((*detected_)[0].file, "sets/000001/cam1.png");
  for (const SessionFrame& f : *detected_) {
    EXPECT_TRUE(fs::exists(fs::path(session()) / f.file)) << f.file;
    EXPECT_TRUE(f.detection.found) << f.file << ": " << f.detection.reason;
  }
}

TEST_F(SessionDetections, TheDetectorsOwnCornersReadBackIdentically) {
  std::vector<SessionFrame> frames;
  ASSERT_EQ(read(entries(), &frames), "");
  ASSERT_EQ(frames.size(), detected_->size());
  for (size_t k = 0; k < frames.size(); ++k) {
    EXPECT_TRUE(frames[k].detection.found) << frames[k].file << ": " << frames[k].detection.reason;
    EXPECT_EQ(frames[k].detection.corners, (*detected_)[k].detection.corners) << frames[k].file;
  }
}

// The numbering check is the colour rule and the handedness rule of board_detector.h: the
// detector's own global views, front and back, pass it.
TEST_F(SessionDetections, DetectedGlobalViewsPassTheBoardFrameCheck) {
  for (const SessionFrame& f : *detected_) {
    if (f.kind != SetKind::kGlobal) continue;
    const cv::Mat gray = to_gray8(load_image(f.path).image, "");
    EXPECT_EQ(board_frame_numbering_problem(gray, f.detection.corners, rig_->board.cols, rig_->board.rows,
                                            rig_->cameras[static_cast<size_t>(f.camera)].side),
              "")
        << f.file;
  }
}

TEST_F(SessionDetections, AnImageNotInTheSessionIsNamedWithItsLine) {
  std::vector<VnlEntry> e = entries();
  e[2].filename = "sets/000009/cam1.png";
  int line = 0;
  const std::string what = read(e, nullptr, &line);
  EXPECT_EQ(line, first_line(e, 2)) << what;
  EXPECT_NE(what.find("corners.vnl:" + std::to_string(line) +
                      ": sets/000009/cam1.png is not an image of the session"),
            std::string::npos)
      << what;
}

TEST_F(SessionDetections, AnImageNamedTwiceIsRefused) {
  std::vector<VnlEntry> e = entries();
  e.push_back(e[1]);
  int line = 0;
  const std::string what = read(e, nullptr, &line);
  EXPECT_EQ(line, first_line(e, e.size() - 1)) << what;
  EXPECT_NE(what.find("is named again (first at line " + std::to_string(first_line(e, 1)) + ")"),
            std::string::npos)
      << what;
}

TEST_F(SessionDetections, AWrongNumberOfPointsIsNamedWithItsLine) {
  const std::vector<VnlEntry> e = entries();
  std::string text = corners_vnl_to_string(e, rig_->board.cols, rig_->board.rows);
  // Drop the last row of the second entry.
  const int drop = first_line(e, 2) - 1;
  std::istringstream in(text);
  std::string out;
  int n = 0;
  for (std::string l; std::getline(in, l);) {
    if (++n != drop) out += l + "\n";
  }
  const std::string path = (*dir_ / "short.vnl").string();
  std::ofstream(path) << out;
  std::vector<std::string> warnings;
  std::vector<SessionFrame> frames = list_session_frames(session(), *rig_, &warnings);
  try {
    read_session_corners(&frames, session(), *rig_, path);
    ADD_FAILURE() << "a block of 181 rows was read";
  } catch (const FormatError& err) {
    EXPECT_EQ(err.line(), first_line(e, 1));
    EXPECT_NE(std::string(err.what()).find("has 181 rows, a 14x13 board needs 182"), std::string::npos)
        << err.what();
  }
}

// A global view numbered mirrored (width index reversed) or from the opposite corner (a half turn)
// breaks the rig-wide numbering; both are named by the row.
TEST_F(SessionDetections, AGlobalViewNumberedMirroredOrTurnedIsRefused) {
  const int cols = rig_->board.cols, rows = rig_->board.rows;
  const size_t k = first_global_back();
  for (const bool half_turn : {false, true}) {
    std::vector<VnlEntry> e = entries();
    const std::vector<cv::Point2f> c = e[k].corners;
    for (int j = 0; j < rows; ++j) {
      for (int i = 0; i < cols; ++i) {
        const int from =
            half_turn ? corner_id(cols - 1 - i, rows - 1 - j, cols) : corner_id(cols - 1 - i, j, cols);
        e[k].corners[static_cast<size_t>(corner_id(i, j, cols))] = c[static_cast<size_t>(from)];
      }
    }
    int line = 0;
    const std::string what = read(e, nullptr, &line);
    EXPECT_EQ(line, first_line(e, k)) << what;
    EXPECT_NE(what.find(e[k].filename + " (camera cam2, back, global set"), std::string::npos) << what;
    EXPECT_NE(what.find(half_turn ? "half turn" : "mirrored"), std::string::npos) << what;
  }
}

// An intrinsic view needs ids consistent within the view only: any numbering of the grid is used.
TEST_F(SessionDetections, AnIntrinsicViewMayBeNumberedFromAnyCorner) {
  std::vector<VnlEntry> e = entries();
  size_t k = 0;
  while ((*detected_)[k].kind != SetKind::kIntrinsic) ++k;
  std::reverse(e[k].corners.begin(), e[k].corners.end());
  std::vector<SessionFrame> frames;
  ASSERT_EQ(read(e, &frames), "");
  EXPECT_TRUE(frames[k].detection.found);
  EXPECT_EQ(frames[k].detection.corners, e[k].corners);
}

TEST_F(SessionDetections, MissesAndPartialViewsAreNotUsedAndUnnamedFramesHaveNoBoard) {
  std::vector<VnlEntry> e = entries();
  e[0].corners.clear();
  e[0].levels.clear();
  e[1].levels[7] = -1;
  e.pop_back();
  std::vector<SessionFrame> frames;
  ASSERT_EQ(read(e, &frames), "");
  EXPECT_FALSE(frames[0].detection.found);
  EXPECT_NE(frames[0].detection.reason.find("no detection in"), std::string::npos)
      << frames[0].detection.reason;
  EXPECT_FALSE(frames[1].detection.found);
  EXPECT_NE(frames[1].detection.reason.find("1 of 182 corners marked '-'"), std::string::npos)
      << frames[1].detection.reason;
  EXPECT_FALSE(frames.back().detection.found);
  EXPECT_NE(frames.back().detection.reason.find("not in"), std::string::npos)
      << frames.back().detection.reason;
  for (size_t k = 2; k + 1 < frames.size(); ++k) EXPECT_TRUE(frames[k].detection.found) << frames[k].file;
}

TEST(RigDetectorOptions, TheSetKindDecidesTheOrientationDemandTheRigTheRest) {
  const RigConfig rig = test::sim_test_rig({Side::kFront, Side::kBack});
  const DetectorOptions g = rig_detector_options(rig, 1, SetKind::kGlobal);
  EXPECT_EQ(g.cols, 14);
  EXPECT_EQ(g.rows, 13);
  EXPECT_EQ(g.side, Side::kBack);
  EXPECT_TRUE(g.need_unique_orientation);
  const DetectorOptions i = rig_detector_options(rig, 0, SetKind::kIntrinsic);
  EXPECT_EQ(i.side, Side::kFront);
  EXPECT_FALSE(i.need_unique_orientation);
  EXPECT_EQ(rig_detector_options(rig, -1, SetKind::kGlobal).side, Side::kFront);
}

}  // namespace
}  // namespace rigcal
