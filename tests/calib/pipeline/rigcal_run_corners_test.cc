// rigcal-run --corners: detections from a corners.vnl instead of the detector. Our own
// rigcal-detect --session file gives the identical calibration.yaml; OpenCV's
// findChessboardCornersSB corners give the same calibration within 1 sigma; mrgingham's (mrcal's
// detector, Debian package mrgingham) on a square 10x10 board give the same intrinsics within
// 1 sigma. Bad rows exit 2 naming file and line.

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <string>

#include "rigcal/calib/detect/corners_vnl.h"
#include "rigcal/calib/detect/session_detections.h"
#include "rigcal/calib/formats/atomic_file.h"
#include "rigcal/calib/formats/calibration_file.h"
#include "rigcal/calib/sim/sim_session.h"
#include "rigcal/calib/solve/rig_calibration.h"
#include "rigcal/calib/solve/zhang_calibration.h"
#include "support/scratch_dir.h"
#include "support/sim_test_rig.h"

namespace rigcal {
namespace {

namespace fs = std::filesystem;

struct ToolRun {
  int code;
  std::string out;
};

ToolRun run(const std::string& cmd) {
  FILE* p = ::popen((cmd + " 2>&1").c_str(), "r");
  std::string out;
  char buf[4096];
  for (size_t n; (n = std::fread(buf, 1, sizeof buf, p)) > 0;) out.append(buf, n);
  const int status = ::pclose(p);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

std::string render(const fs::path& dir, const RigConfig& rig, int global_sets, int intrinsic_sets) {
  save_rig_config((dir / "rig.yaml").string(), rig);
  SimSessionOptions o;
  o.rig_path = (dir / "rig.yaml").string();
  o.out_dir = (dir / "session").string();
  o.global_sets = global_sets;
  o.intrinsic_sets = intrinsic_sets;
  o.seed = 11;
  render_session(o);
  return o.out_dir;
}

// Two calibrations of the same images agree within 1 sigma: z = |a - b| / sigma of the difference
// (each sigma from its own calibration's residuals, so a less precise detector has the larger one)
// is at most 1 in the RMS over the parameters compared, and no parameter is beyond 3 sigma. (A
// bound of 1 on every z would fail two unbiased detectors most of the time: each z <= 1 holds with
// probability 0.68.)
class OneSigmaAgreement {
 public:
  void add(const std::string& what, double a, double sigma_a, double b, double sigma_b) {
    ASSERT_GT(sigma_a, 0) << what;
    ASSERT_GT(sigma_b, 0) << what;
    const double z = std::abs(a - b) / std::hypot(sigma_a, sigma_b);
    sum_z2_ += z * z;
    ++count_;
    table_ << what << ": " << a << " +- " << sigma_a << " vs " << b << " +- " << sigma_b << ", z " << z
           << "\n";
    EXPECT_LE(z, 3) << what;
  }
  void expect_agreement() const {
    ASSERT_GT(count_, 0);
    EXPECT_LE(std::sqrt(sum_z2_ / count_), 1.0) << table_.str();
    std::printf("%sRMS z %.3f over %d parameters\n", table_.str().c_str(), std::sqrt(sum_z2_ / count_),
                count_);
  }

 private:
  double sum_z2_ = 0;
  int count_ = 0;
  std::ostringstream table_;
};

// calibration.yaml without the line naming the corners file (the one line that must differ).
std::string without_corners_file(const std::string& path) {
  std::istringstream in(read_file(path));
  std::string out;
  for (std::string l; std::getline(in, l);) {
    if (l.find("corners_file:") == std::string::npos) out += l + "\n";
  }
  return out;
}

// A two-camera glass rig (front and back) rendered once for the suite, and its calibration by
// rigcal-run with rigcal's own detector.
class RunCorners : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scratch_ = new test::ScratchDir("run-corners");
    dir_ = new fs::path(scratch_->path());
    rig_ = new RigConfig(test::sim_test_rig({Side::kFront, Side::kBack}));
    session_ = new std::string(render(*dir_, *rig_, 6, 6));
    detected_ = new ToolRun(run(rigcal_run("", "detected")));
    detected_two_stage_ = new ToolRun(run(rigcal_run("", "detected-two-stage", true)));
  }
  static void TearDownTestSuite() {
    delete dir_;
    delete scratch_;
    delete rig_;
    delete session_;
    delete detected_;
    delete detected_two_stage_;
  }
  void SetUp() override {
    ASSERT_EQ(detected_->code, 0) << detected_->out;
    ASSERT_EQ(detected_two_stage_->code, 0) << detected_two_stage_->out;
  }

  // The joint solve by default: its problem is built in a canonical order (sort_observations),
  // so a run from a corners file gives the same bits as a detecting run.
  static std::string rigcal_run(const std::string& corners, const std::string& out, bool two_stage = false) {
    return std::string(RIGCAL_RUN_EXE) + " " + *session_ + (corners.empty() ? "" : " --corners " + corners) +
           " --out " + (*dir_ / out).string() + (two_stage ? " --two-stage" : "") +
           " --no-report --no-exports";
  }
  static std::string calibration(const std::string& out) {
    return (*dir_ / out / "calibration.yaml").string();
  }

  static inline test::ScratchDir* scratch_ = nullptr;
  static inline fs::path* dir_ = nullptr;
  static inline RigConfig* rig_ = nullptr;
  static inline std::string* session_ = nullptr;
  static inline ToolRun* detected_ = nullptr;
  static inline ToolRun* detected_two_stage_ = nullptr;
};

TEST_F(RunCorners, OwnDetectionsRoundTripToTheIdenticalCalibration) {
  const std::string vnl = (*dir_ / "own.vnl").string();
  const ToolRun d = run(std::string(RIGCAL_DETECT_EXE) + " --session " + *session_ + " --out " + vnl);
  ASSERT_EQ(d.code, 0) << d.out;
  EXPECT_NE(d.out.find("sets/000001/cam1.png: found"), std::string::npos) << d.out;
  const ToolRun r = run(rigcal_run(vnl, "own"));
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_EQ(without_corners_file(calibration("own")), without_corners_file(calibration("detected")));
  EXPECT_EQ(load_calibration(calibration("own")).inputs.corners_file,
            fs::absolute(vnl).lexically_normal().string());
  EXPECT_EQ(load_calibration(calibration("detected")).inputs.corners_file, "");
}

// The default solve runs on one thread, so repeated runs give the same bytes however many threads
// detect (the session's frames reach the problem in whatever order the workers finish).
TEST_F(RunCorners, RepeatedRunsGiveTheSameBytes) {
  for (const char* threads : {"1", "3"}) {
    const std::string out = std::string("again-") + threads;
    const ToolRun r = run(rigcal_run("", out) + " --threads " + threads);
    ASSERT_EQ(r.code, 0) << r.out;
    EXPECT_EQ(read_file(calibration(out)), read_file(calibration("detected"))) << "--threads " << threads;
  }
}

// The grid orderings findChessboardCornersSB may return, mapped to the board frame's ids by the
// rule every view must follow (board_frame_numbering_problem): exactly one fits.
std::vector<cv::Point2f> in_board_frame(const cv::Mat& gray, const std::vector<cv::Point2f>& grid, int cols,
                                        int rows, Side side, std::string* why) {
  std::vector<std::vector<cv::Point2f>> fitting;
  for (int flip = 0; flip < 4; ++flip) {
    std::vector<cv::Point2f> c(grid.size());
    for (int j = 0; j < rows; ++j) {
      for (int i = 0; i < cols; ++i) {
        const int si = (flip & 1) ? cols - 1 - i : i, sj = (flip & 2) ? rows - 1 - j : j;
        c[static_cast<size_t>(corner_id(i, j, cols))] = grid[static_cast<size_t>(corner_id(si, sj, cols))];
      }
    }
    if (board_frame_numbering_problem(gray, c, cols, rows, side).empty()) fitting.push_back(c);
  }
  if (fitting.size() != 1) *why = std::to_string(fitting.size()) + " orderings fit the board frame";
  return fitting.size() == 1 ? fitting[0] : std::vector<cv::Point2f>{};
}

TEST_F(RunCorners, OpenCvCornersGiveTheSameCalibrationWithinOneSigma) {
  const int cols = rig_->board.cols, rows = rig_->board.rows;
  std::vector<std::string> warnings;
  std::vector<VnlEntry> entries;
  for (const SessionFrame& f : list_session_frames(*session_, *rig_, &warnings)) {
    const cv::Mat gray = to_gray8(load_image(f.path).image, "");
    std::vector<cv::Point2f> grid;
    ASSERT_TRUE(cv::findChessboardCornersSB(gray, cv::Size(cols, rows), grid, cv::CALIB_CB_NORMALIZE_IMAGE))
        << f.file;
    // SB's own positions, even with CALIB_CB_ACCURACY (5x the time), are 0.04-0.12 px RMS off on
    // these 22 px squares, biased enough to move f by 0.5 % (docs/detection.md, "Interop");
    // OpenCV's saddle refinement takes them to the corners.
    cv::cornerSubPix(gray, grid, cv::Size(5, 5), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 1e-3));
    // An intrinsic set turns the print towards its camera, which then sees it as a front camera.
    const Side side =
        f.kind == SetKind::kGlobal ? rig_->cameras[static_cast<size_t>(f.camera)].side : Side::kFront;
    std::string why;
    VnlEntry e;
    e.filename = f.file;
    e.corners = in_board_frame(gray, grid, cols, rows, side, &why);
    ASSERT_FALSE(e.corners.empty()) << f.file << ": " << why;
    e.levels.assign(e.corners.size(), 0);
    entries.push_back(e);
  }
  const std::string vnl = (*dir_ / "opencv.vnl").string();
  write_corners_vnl(vnl, entries, cols, rows);
  // The detector comparison runs the two-stage solve, on which its 1 sigma rule was set: the joint
  // solve's 1 sigma are about half as large, and there SB's corner bias (docs/detection.md) shows
  // as an RMS z of 1.08.
  const ToolRun r = run(rigcal_run(vnl, "opencv", true));
  ASSERT_EQ(r.code, 0) << r.out;

  const CalibrationResult ours = load_calibration(calibration("detected-two-stage"));
  const CalibrationResult theirs = load_calibration(calibration("opencv"));
  ASSERT_EQ(theirs.cameras.size(), ours.cameras.size());
  const char* names[] = {"fx", "fy", "cx", "cy"};
  OneSigmaAgreement agreement;
  for (size_t k = 0; k < ours.cameras.size(); ++k) {
    const CameraCalibration &a = ours.cameras[k], &b = theirs.cameras[k];
    const double values_a[] = {a.K(0, 0), a.K(1, 1), a.K(0, 2), a.K(1, 2)};
    const double values_b[] = {b.K(0, 0), b.K(1, 1), b.K(0, 2), b.K(1, 2)};
    for (size_t p = 0; p < 4; ++p) {
      agreement.add(a.name + " " + names[p], values_a[p], a.sigma.intrinsics[p], values_b[p],
                    b.sigma.intrinsics[p]);
    }
    if (a.name == ours.master) continue;
    for (int c = 0; c < 3; ++c) {
      agreement.add(a.name + " t_mm[" + std::to_string(c) + "]", a.t_mm(c), a.sigma.t_mm(c), b.t_mm(c),
                    b.sigma.t_mm(c));
    }
  }
  agreement.add("n", ours.refractive_index.value, ours.refractive_index.sigma, theirs.refractive_index.value,
                theirs.refractive_index.sigma);
  agreement.expect_agreement();
}

TEST_F(RunCorners, BadRowsExitTwoNamingTheFileAndLine) {
  const std::string vnl = (*dir_ / "bad.vnl").string();
  const int n = rig_->board.cols * rig_->board.rows;
  VnlEntry e;
  e.filename = "sets/000001/cam9.png";
  e.corners.assign(static_cast<size_t>(n), cv::Point2f(1, 1));
  write_corners_vnl(vnl, {e}, rig_->board.cols, rig_->board.rows);
  ToolRun r = run(rigcal_run(vnl, "bad"));
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find(vnl + ":2: sets/000001/cam9.png is not an image of the session"), std::string::npos)
      << r.out;
  EXPECT_FALSE(fs::exists(calibration("bad")));

  std::ofstream(vnl) << "# filename x y level\nsets/000001/cam1.png 1 2 0\n";
  r = run(rigcal_run(vnl, "bad"));
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find(vnl + ":2:"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("has 1 rows, a 14x13 board needs 182"), std::string::npos) << r.out;

  r = run(rigcal_run((*dir_ / "missing.vnl").string(), "bad"));
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("missing.vnl: cannot read"), std::string::npos) << r.out;
}

// mrgingham finds N x N grids only: a square board's orientation is ambiguous, so its corners serve
// intrinsic sets only. On a rendered 10 x 10 board the intrinsics from its corners, through the
// --corners reader and the same Zhang calibration rigcal-run runs, agree with ours within 1 sigma.
TEST(MrginghamCorners, GiveTheSameIntrinsicsWithinOneSigma) {
  if (!fs::exists("/usr/bin/mrgingham"))
    GTEST_SKIP() << "mrgingham (Debian package mrgingham) is not installed";
  const test::ScratchDir scratch("run-corners-mrgingham");
  const fs::path dir = scratch.path();
  RigConfig rig = test::sim_test_rig({Side::kFront});
  rig.board.cols = rig.board.rows = 10;
  const std::string session = render(dir, rig, 0, 10);
  const std::string vnl = (dir / "mrgingham.vnl").string();
  const ToolRun m = run("cd " + session + " && mrgingham --gridn 10 'sets/*/cam1.png' > " + vnl);
  ASSERT_EQ(m.code, 0) << m.out;

  std::vector<std::string> warnings;
  std::vector<SessionFrame> ours = list_session_frames(session, rig, &warnings);
  std::vector<SessionFrame> theirs = ours;
  detect_session_frames(&ours, rig, nullptr);
  read_session_corners(&theirs, session, rig, vnl);
  RigBoard board;
  board.cols = board.rows = 10;
  board.square_mm = rig.board.square_mm;
  auto zhang = [&](const std::vector<SessionFrame>& frames) {
    std::vector<PlanarView> views;
    for (const SessionFrame& f : frames) {
      EXPECT_TRUE(f.detection.found) << f.file << ": " << f.detection.reason;
      if (!f.detection.found) continue;
      PlanarView v;
      for (int id = 0; id < board.num_corners(); ++id) {
        v.board.push_back(board.corner(id));
        v.pixels.emplace_back(f.detection.corners[static_cast<size_t>(id)].x,
                              f.detection.corners[static_cast<size_t>(id)].y);
      }
      views.push_back(v);
    }
    return calibrate_zhang(views, rig.cameras[0].width, rig.cameras[0].height);
  };
  const ZhangResult a = zhang(ours), b = zhang(theirs);
  const char* names[] = {"fx", "fy", "cx", "cy", "skew", "k1", "k2", "p1", "p2", "k3"};
  OneSigmaAgreement agreement;
  for (size_t p : {kFx, kFy, kCx, kCy, kK1, kK2, kP1, kP2, kK3}) {
    agreement.add(names[p], a.intrinsics.p[p], a.sigma[p], b.intrinsics.p[p], b.sigma[p]);
  }
  agreement.expect_agreement();
  std::printf("corner noise: rigcal %.4f px, mrgingham %.4f px (Zhang RMS)\n", a.rms_px, b.rms_px);
}

}  // namespace
}  // namespace rigcal
