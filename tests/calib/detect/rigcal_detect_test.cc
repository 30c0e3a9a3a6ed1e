// rigcal-detect end to end: per-image lines, corners.vnl, exit codes (0 all read, 2 unreadable
// input or bad arguments).

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <string>

#include "rigcal/calib/detect/corners_vnl.h"
#include "support/checkerboard_render.h"
#include "support/scratch_dir.h"

namespace rigcal {
namespace {

namespace fs = std::filesystem;

struct ToolRun {
  int code;
  std::string out;
};

ToolRun run(const std::string& args) {
  const std::string cmd = std::string(RIGCAL_DETECT_EXE) + " " + args + " 2>&1";
  FILE* p = ::popen(cmd.c_str(), "r");
  std::string out;
  char buf[4096];
  for (size_t n; (n = std::fread(buf, 1, sizeof buf, p)) > 0;) out.append(buf, n);
  const int status = ::pclose(p);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

class RigcalDetectTest : public ::testing::Test {
 protected:
  void SetUp() override {
    view_ = test::render_view(test::easy_9x6_view());
    board_ = (dir_ / "board.png").string();
    blank_ = (dir_ / "blank.png").string();
    ASSERT_TRUE(cv::imwrite(board_, test::to_mono8(view_.image)));
    ASSERT_TRUE(cv::imwrite(blank_, cv::Mat::zeros(600, 800, CV_8U)));
  }

  const test::ScratchDir scratch_{"rigcal-detect"};
  const fs::path dir_ = scratch_.path();
  test::RenderedView view_;
  std::string board_, blank_;
};

TEST_F(RigcalDetectTest, AllReadExitsZeroAndWritesCornersVnl) {
  const std::string vnl = (dir_ / "corners.vnl").string();
  const ToolRun r = run("--board 9x6 --threads 2 --out " + vnl + " " + board_ + " " + blank_);
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find(board_ + ": found"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(blank_ + ": not found: blank image"), std::string::npos) << r.out;
  const auto entries = load_corners_vnl(vnl, 9, 6);
  ASSERT_EQ(entries.size(), 2u);
  EXPECT_EQ(entries[0].filename, board_);
  ASSERT_EQ(entries[0].corners.size(), 54u);
  for (size_t k = 0; k < 54; ++k) EXPECT_LT(cv::norm(entries[0].corners[k] - view_.truth[k]), 0.1);
  EXPECT_TRUE(entries[1].corners.empty());
}

TEST_F(RigcalDetectTest, UnreadableInputExitsTwoNamingTheReason) {
  std::ofstream(dir_ / "notes.png") << "hello";
  const ToolRun r = run("--board 9x6 " + board_ + " " + (dir_ / "missing.png").string() + " " +
                        (dir_ / "notes.png").string());
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("missing.png: unreadable: missing file"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("notes.png: unreadable: not an image"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(board_ + ": found"), std::string::npos) << r.out;
}

TEST_F(RigcalDetectTest, BadArgumentsExitTwo) {
  EXPECT_EQ(run("--board 9by6 " + board_).code, 2);
  EXPECT_EQ(run("--board 9x6 --side left " + board_).code, 2);
  EXPECT_EQ(run("--board 9x6").code, 2);
  const ToolRun ambiguous = run("--board 8x6 " + board_);
  EXPECT_EQ(ambiguous.code, 2);
  EXPECT_NE(ambiguous.out.find("one odd and one even"), std::string::npos) << ambiguous.out;
  EXPECT_EQ(run("--board 8x6 --intrinsic " + board_).code, 0);  // read fine, no 8x6 board in it
  // --session takes the board, sides and set kinds from the rig, as rigcal-run does.
  EXPECT_EQ(run("--session " + dir_.string() + " --board 9x6").code, 2);
  EXPECT_EQ(run("--session " + dir_.string() + " --max-tilt 30").code, 2);
  EXPECT_EQ(run("--config rig.yaml " + board_).code, 2);
  const ToolRun not_session = run("--session " + dir_.string());
  EXPECT_EQ(not_session.code, 2);
  EXPECT_NE(not_session.out.find("session.yaml"), std::string::npos) << not_session.out;
}

TEST_F(RigcalDetectTest, CacheServesTheRerun) {
  const std::string cache = (dir_ / "cache").string();
  const ToolRun first = run("--board 9x6 --cache " + cache + " " + board_);
  const ToolRun second = run("--board 9x6 --cache " + cache + " " + board_);
  EXPECT_EQ(first.code, 0);
  EXPECT_EQ(second.code, 0);
  EXPECT_EQ(first.out.find("cached"), std::string::npos) << first.out;
  EXPECT_NE(second.out.find("found (cached "), std::string::npos) << second.out;
}

}  // namespace
}  // namespace rigcal
