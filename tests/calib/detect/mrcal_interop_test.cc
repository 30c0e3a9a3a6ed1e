// Our corners.vnl handed to mrcal-calibrate-cameras (Debian package mrcal). On rendered views of a
// known pinhole camera mrcal reads it and recovers the true intrinsics, so the file layout and the
// corner order are the ones mrcal expects. On Bouguet's real images mrcal is the independent
// referee between our corners and OpenCV's published pipeline.

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <string>

#include "rigcal/calib/detect/corners_vnl.h"
#include "support/checkerboard_render.h"
#include "support/scratch_dir.h"

namespace rigcal {
namespace {

namespace fs = std::filesystem;

int shell(const std::string& cmd, std::string* out) {
  FILE* p = ::popen((cmd + " 2>&1").c_str(), "r");
  char buf[4096];
  for (size_t n; (n = std::fread(buf, 1, sizeof buf, p)) > 0;) out->append(buf, n);
  const int status = ::pclose(p);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// The model file is Python-literal text: 'intrinsics': [ fx, fy, cx, cy, ...],
bool read_mrcal_intrinsics(const fs::path& model_path, double* fx, double* fy, double* cx, double* cy) {
  std::ifstream model(model_path);
  std::stringstream text;
  text << model.rdbuf();
  const std::string s = text.str();
  const size_t at = s.find("'intrinsics':");
  if (at == std::string::npos) return false;
  std::string list = s.substr(s.find('[', at) + 1);
  for (char& c : list)
    if (c == ',') c = ' ';
  std::istringstream values(list);
  return static_cast<bool>(values >> *fx >> *fy >> *cx >> *cy);
}

TEST(MrcalInterop, MrcalCalibratesOurCornersToTheTrueIntrinsics) {
  const char* mrcal = "/usr/bin/mrcal-calibrate-cameras";
  if (!fs::exists(mrcal)) GTEST_SKIP() << "mrcal is not installed (Debian package mrcal)";
  const test::ScratchDir scratch("mrcal-interop");
  const fs::path dir = scratch.path();
  const double poses[][3] = {{0, 20, 10},  {30, -25, 15}, {60, 10, -30},  {90, -15, -20},
                             {120, 30, 5}, {150, -5, 35}, {200, 25, -25}, {250, -30, 10}};
  std::string files;
  for (int k = 0; k < 8; ++k) {
    test::ViewSpec v;
    v.cols = 9;
    v.rows = 6;
    v.square = 20;
    v.size = cv::Size(1000, 800);
    v.focal_px = 1000;  // principal point at the centre: (499.5, 399.5)
    v.distance = 450;
    v.turn_deg = poses[k][0];
    v.tilt_x_deg = poses[k][1];
    v.tilt_y_deg = poses[k][2];
    v.offset_px = cv::Point2d(40 * (k % 3) - 40, 30 * (k % 2) - 15);
    v.blur_sigma_px = 0.7;
    v.noise_sigma = 1;
    v.supersample = 4;
    const std::string name = "frame" + std::to_string(k) + "-cam0.png";
    ASSERT_TRUE(cv::imwrite((dir / name).string(), test::to_mono8(test::render_view(v).image)));
    files += " " + name;
  }
  std::string out;
  const std::string cd = "cd '" + dir.string() + "' && ";
  ASSERT_EQ(shell(cd + RIGCAL_DETECT_EXE + " --board 9x6 --out corners.vnl" + files, &out), 0) << out;
  out.clear();
  ASSERT_EQ(shell(cd + mrcal +
                      " --corners-cache corners.vnl --lensmodel LENSMODEL_PINHOLE --focal 1000"
                      " --object-spacing 0.02 --object-width-n 9 --object-height-n 6"
                      " --imagersize 1000 800 --outdir . 'frame*-cam0.png'",
                  &out),
            0)
      << out;
  double fx = 0, fy = 0, cx = 0, cy = 0;
  ASSERT_TRUE(read_mrcal_intrinsics(dir / "camera-0.cameramodel", &fx, &fy, &cx, &cy));
  EXPECT_NEAR(fx, 1000.0, 1.0);
  EXPECT_NEAR(fy, 1000.0, 1.0);
  EXPECT_NEAR(cx, 499.5, 1.0);
  EXPECT_NEAR(cy, 399.5, 1.0);
}

// OpenCV's published calibration of Bouguet's left camera (f = 535.9, left_intrinsics.yml) is a
// plain least-squares fit of corners refined by cornerSubPix with an 11x11 half-window; ours give
// f ~ 533. mrcal fits both corner sets with the same model (LENSMODEL_OPENCV5) and its own outlier
// rejection. Given OpenCV's corners it throws some out (the window reaches past the board's outer
// corners in left02, moving them by up to 6 px) and lands within a pixel of our corners'
// intrinsics; given ours it finds nothing to throw out.
TEST(MrcalInterop, MrcalOnOpenCVsOwnBouguetCornersAgreesWithOurs) {
  const char* mrcal = "/usr/bin/mrcal-calibrate-cameras";
  if (!fs::exists(mrcal)) GTEST_SKIP() << "mrcal is not installed (Debian package mrcal)";
  const fs::path data = "/usr/share/doc/opencv-doc/examples/data";
  std::vector<std::string> names;
  for (int k = 1; k <= 14; ++k)
    if (k != 10) names.push_back((k < 10 ? "left0" : "left") + std::to_string(k) + ".jpg");
  for (const auto& n : names)
    if (!fs::exists(data / n)) GTEST_SKIP() << "opencv-doc's example images are not installed";
  const test::ScratchDir scratch("mrcal-bouguet");
  const fs::path dir = scratch.path();
  std::string files;
  std::vector<VnlEntry> reference;
  for (const auto& n : names) {
    fs::create_symlink(data / n, dir / n);
    files += " " + n;
    const cv::Mat g = cv::imread((data / n).string(), cv::IMREAD_GRAYSCALE);
    std::vector<cv::Point2f> p;
    ASSERT_TRUE(cv::findChessboardCorners(g, cv::Size(9, 6), p,
                                          cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE))
        << n;
    cv::cornerSubPix(g, p, cv::Size(11, 11), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 30, 0.01));
    reference.push_back({n, p, std::vector<int>(p.size(), 0)});
  }
  write_corners_vnl((dir / "reference.vnl").string(), reference, 9, 6);
  std::string out;
  const std::string cd = "cd '" + dir.string() + "' && ";
  ASSERT_EQ(shell(cd + RIGCAL_DETECT_EXE + " --board 9x6 --out ours.vnl" + files, &out), 0) << out;

  struct Fit {
    double fx = 0, fy = 0, cx = 0, cy = 0;
    int outliers = -1;
  };
  auto calibrate = [&](const std::string& vnl, Fit* fit) {
    const fs::path outdir = dir / (vnl + ".out");
    fs::create_directories(outdir);
    std::string log;
    ASSERT_EQ(shell(cd + mrcal + " --corners-cache " + vnl +
                        " --lensmodel LENSMODEL_OPENCV5 --focal 535 --object-spacing 0.03"
                        " --object-width-n 9 --object-height-n 6 --imagersize 640 480 --outdir '" +
                        outdir.string() + "' 'left*.jpg'",
                    &log),
              0)
        << log;
    ASSERT_TRUE(
        read_mrcal_intrinsics(outdir / "camera-0.cameramodel", &fit->fx, &fit->fy, &fit->cx, &fit->cy));
    const size_t at = log.find("Noutliers: ");
    ASSERT_NE(at, std::string::npos) << log;
    fit->outliers = std::stoi(log.substr(at + 11));
    std::printf("mrcal on %s: f (%.2f, %.2f) c (%.2f, %.2f), %d outliers of 702\n", vnl.c_str(), fit->fx,
                fit->fy, fit->cx, fit->cy, fit->outliers);
  };
  Fit ours, theirs;
  calibrate("ours.vnl", &ours);
  calibrate("reference.vnl", &theirs);
  EXPECT_LT(ours.outliers, theirs.outliers);
  EXPECT_LE(ours.outliers, 3);
  EXPECT_NEAR(ours.fx, theirs.fx, 1.0);
  EXPECT_NEAR(ours.fy, theirs.fy, 1.0);
  EXPECT_NEAR(ours.cx, theirs.cx, 1.0);
  EXPECT_NEAR(ours.cy, theirs.cy, 1.0);
}

}  // namespace
}  // namespace rigcal
