// Detection on rendered views in every supported pixel format, the quality gates, bad input, and
// the two real datasets Debian ships (Bouguet's stereo images, MRPT's distorted stereo pairs).

#include "rigcal/calib/detect/board_detector.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "support/checkerboard_render.h"
#include "support/scratch_dir.h"

namespace rigcal {
namespace {

namespace fs = std::filesystem;

test::ViewSpec view(double tilt = 20, double blur = 0.7) {
  test::ViewSpec v;
  v.cols = 9;
  v.rows = 6;
  v.square = 20;
  v.size = cv::Size(1000, 800);
  v.focal_px = 1000;
  v.distance = 430;
  v.tilt_x_deg = tilt;
  v.tilt_y_deg = 10;
  v.turn_deg = 30;
  v.blur_sigma_px = blur;
  v.noise_sigma = 1;
  v.supersample = 4;
  return v;
}

DetectorOptions options(int cols = 9, int rows = 6) {
  DetectorOptions o;
  o.cols = cols;
  o.rows = rows;
  return o;
}

double mean_error(const std::vector<cv::Point2f>& a, const std::vector<cv::Point2f>& b) {
  double s = 0;
  for (size_t k = 0; k < a.size(); ++k) s += cv::norm(a[k] - b[k]);
  return s / static_cast<double>(a.size());
}

TEST(BoardDetector, Mono8Mono16AndBayerGiveTheSameSubpixelCorners) {
  const test::RenderedView r = test::render_view(view());
  cv::Mat bayer12;  // a 12-bit raw Bayer frame in 16-bit words
  test::to_bayer8(r.image, "BGGR").convertTo(bayer12, CV_16U, 16);
  struct Input {
    cv::Mat image;
    std::string bayer, luminance;
  };
  const std::vector<Input> inputs = {
      {test::to_mono8(r.image), "", "mono8"},
      {test::to_mono16(r.image, 12), "", "mono16>>4"},
      {test::to_mono16(r.image, 16), "", "mono16>>8"},
      {test::to_bayer8(r.image, "RGGB"), "RGGB", "bayer_rggb8->gray"},
      {test::to_bayer8(r.image, "GBRG"), "GBRG", "bayer_gbrg8->gray"},
      {bayer12, "BGGR", "bayer_bggr16>>4->gray"},
  };
  for (const Input& in : inputs) {
    const BoardDetection d = detect_board(in.image, options(), in.bayer);
    ASSERT_TRUE(d.found) << in.luminance << ": " << d.reason;
    EXPECT_EQ(d.luminance, in.luminance);
    EXPECT_LT(mean_error(d.corners, r.truth), 0.05) << in.luminance;
    EXPECT_GT(d.elapsed_ms, 0);
  }
}

TEST(BoardDetector, ColourImagesAreReducedToGrey) {
  const test::RenderedView r = test::render_view(view());
  cv::Mat bgr;
  cv::cvtColor(test::to_mono8(r.image), bgr, cv::COLOR_GRAY2BGR);
  const BoardDetection d = detect_board(bgr, options());
  ASSERT_TRUE(d.found) << d.reason;
  EXPECT_EQ(d.luminance, "bgr8->gray");
  EXPECT_LT(mean_error(d.corners, r.truth), 0.05);
}

TEST(BoardDetector, QualityMeasuresFollowTheView) {
  const test::RenderedView flat = test::render_view(view(0));
  const test::RenderedView steep = test::render_view(view(50));
  const BoardDetection a = detect_board(test::to_mono8(flat.image), options());
  const BoardDetection b = detect_board(test::to_mono8(steep.image), options());
  ASSERT_TRUE(a.found && b.found) << a.reason << " / " << b.reason;
  // True tilt: acos(cos(tilt_x) cos(tilt_y)).
  EXPECT_NEAR(a.tilt_deg, 10.0, 2.0);
  EXPECT_NEAR(b.tilt_deg, std::acos(std::cos(50 * CV_PI / 180) * std::cos(10 * CV_PI / 180)) * 180 / CV_PI,
              2.0);
  std::vector<cv::Point2f> quad{flat.truth[0], flat.truth[8], flat.truth[53], flat.truth[45]};
  EXPECT_NEAR(a.area_fraction, cv::contourArea(quad) / (1000.0 * 800.0), 1e-3);
  EXPECT_GT(a.sharpness, 1.0);
  EXPECT_LT(a.sharpness, 4.0);
}

TEST(BoardDetector, BlurredViewIsRejectedWithTheReason) {
  const test::RenderedView r = test::render_view(view(20, 4.0));
  const BoardDetection d = detect_board(test::to_mono8(r.image), options());
  EXPECT_FALSE(d.found);
  EXPECT_NE(d.reason.find("blurred"), std::string::npos) << d.reason;
  EXPECT_GT(d.sharpness, DetectorOptions{}.max_edge_width_px);
}

TEST(BoardDetector, PartialBoardIsRejected) {
  test::ViewSpec v = view();
  v.offset_px = cv::Point2d(380, 0);  // the right-hand columns leave the image
  const test::RenderedView r = test::render_view(v);
  int outside = 0;
  for (const auto& p : r.truth) outside += p.x > 999;
  ASSERT_GT(outside, 0);
  const BoardDetection d = detect_board(test::to_mono8(r.image), options());
  EXPECT_FALSE(d.found);
  EXPECT_FALSE(d.reason.empty());
}

TEST(BoardDetector, SmallBoardIsRejectedByTheAreaGate) {
  const test::RenderedView r = test::render_view(view());
  DetectorOptions o = options();
  o.min_area_fraction = 0.5;
  const BoardDetection d = detect_board(test::to_mono8(r.image), o);
  EXPECT_FALSE(d.found);
  EXPECT_NE(d.reason.find("too small"), std::string::npos) << d.reason;
  EXPECT_EQ(d.corners.size(), 54u);  // kept so that a viewer can draw them
}

TEST(BoardDetector, WrongBoardSizeAllBlackAndNoBoardGiveReasons) {
  const test::RenderedView r = test::render_view(view());
  const BoardDetection wrong = detect_board(test::to_mono8(r.image), options(7, 6));
  EXPECT_FALSE(wrong.found);
  EXPECT_NE(wrong.reason.find("no 7x6 board found"), std::string::npos) << wrong.reason;

  const BoardDetection black = detect_board(cv::Mat::zeros(2048, 2592, CV_8U), options());
  EXPECT_FALSE(black.found);
  EXPECT_NE(black.reason.find("blank image"), std::string::npos) << black.reason;

  cv::Mat noise(800, 1000, CV_8U);
  cv::randu(noise, 0, 255);
  const BoardDetection none = detect_board(noise, options());
  EXPECT_FALSE(none.found);
  EXPECT_NE(none.reason.find("no 9x6 board found"), std::string::npos) << none.reason;

  const BoardDetection empty = detect_board(cv::Mat(), options());
  EXPECT_EQ(empty.reason, "empty image");
  const BoardDetection floats = detect_board(cv::Mat::zeros(100, 100, CV_32F), options());
  EXPECT_NE(floats.reason.find("unsupported pixel depth"), std::string::npos);
  EXPECT_NE(detect_board(test::to_mono8(r.image), options(), "RGBG").reason.find("unknown Bayer"),
            std::string::npos);
}

TEST(LoadImage, BadFilesGiveAPerImageReason) {
  const test::ScratchDir scratch("detector-load");
  const fs::path d = scratch.path();
  EXPECT_EQ(load_image((d / "nope.png").string()).error, "missing file");
  EXPECT_EQ(load_image(d.string()).error, "not a regular file");
  std::ofstream(d / "empty.png").close();
  EXPECT_EQ(load_image((d / "empty.png").string()).error, "empty file");
  std::ofstream(d / "text.png") << "this is not an image\n";
  EXPECT_EQ(load_image((d / "text.png").string()).error, "not an image (unrecognised file format)");

  const test::RenderedView r = test::render_view(view());
  const fs::path good = d / "good.png";
  ASSERT_TRUE(cv::imwrite(good.string(), test::to_mono8(r.image)));
  const LoadedImage ok = load_image(good.string());
  EXPECT_TRUE(ok.error.empty()) << ok.error;
  EXPECT_EQ(ok.image.size(), cv::Size(1000, 800));
  EXPECT_EQ(ok.bytes.size(), fs::file_size(good));

  for (const char* ext : {".png", ".jpg"}) {
    const fs::path full = d / (std::string("full") + ext), cut = d / (std::string("cut") + ext);
    ASSERT_TRUE(cv::imwrite(full.string(), test::to_mono8(r.image)));
    fs::copy_file(full, cut);
    fs::resize_file(cut, fs::file_size(full) / 2);
    const LoadedImage t = load_image(cut.string());
    EXPECT_TRUE(t.image.empty());
    EXPECT_NE(t.error.find("truncated"), std::string::npos) << ext << ": " << t.error;
  }
}

// Real images nobody here made. The packages are installed by scripts/install-deps.
std::vector<std::string> existing(const std::vector<std::string>& paths) {
  std::vector<std::string> out;
  for (const auto& p : paths)
    if (fs::exists(p)) out.push_back(p);
  return out;
}

std::vector<std::string> bouguet(const std::string& side) {
  std::vector<std::string> out;
  for (int k = 1; k <= 14; ++k) {
    if (k == 10) continue;  // the dataset has no pair 10
    char name[64];
    std::snprintf(name, sizeof name, "/usr/share/doc/opencv-doc/examples/data/%s%02d.jpg", side.c_str(), k);
    out.push_back(name);
  }
  return out;
}

TEST(RealData, BouguetAllDetectedAndEveryViewFitsZhangsModel) {
  const auto left = existing(bouguet("left")), right = existing(bouguet("right"));
  if (left.size() != 13 || right.size() != 13)
    GTEST_SKIP() << "opencv-doc's example images are not installed";
  std::vector<std::vector<cv::Point2f>> image_pts;
  std::vector<std::vector<cv::Point3f>> object_pts;
  std::vector<cv::Point3f> board;
  for (int j = 0; j < 6; ++j)
    for (int i = 0; i < 9; ++i) board.emplace_back(30.f * i, 30.f * j, 0.f);
  std::vector<BoardDetection> left_det;
  for (const auto& path : left) {
    const LoadedImage img = load_image(path);
    ASSERT_TRUE(img.error.empty()) << path;
    const BoardDetection d = detect_board(img.image, options());
    ASSERT_TRUE(d.found) << path << ": " << d.reason;
    image_pts.push_back(d.corners);
    object_pts.push_back(board);
    left_det.push_back(d);
  }
  // Same numbering in both cameras: all pairs' corners together obey one epipolar geometry (the
  // board moves between pairs, so the points are not coplanar); a half-turned or mirrored
  // numbering in one image would put its corners several pixels off their epipolar lines.
  std::vector<cv::Point2f> all_l, all_r;
  for (size_t k = 0; k < right.size(); ++k) {
    const BoardDetection d = detect_board(load_image(right[k]).image, options());
    ASSERT_TRUE(d.found) << right[k] << ": " << d.reason;
    all_l.insert(all_l.end(), left_det[k].corners.begin(), left_det[k].corners.end());
    all_r.insert(all_r.end(), d.corners.begin(), d.corners.end());
  }
  const cv::Mat F = cv::findFundamentalMat(all_l, all_r, cv::FM_8POINT);
  ASSERT_FALSE(F.empty());
  std::vector<cv::Vec3f> lines;
  cv::computeCorrespondEpilines(all_l, 1, F, lines);
  double worst = 0;
  for (size_t m = 0; m < all_r.size(); ++m)
    worst = std::max(worst, std::abs(static_cast<double>(lines[m][0] * all_r[m].x + lines[m][1] * all_r[m].y +
                                                         lines[m][2])) /
                                std::hypot(lines[m][0], lines[m][1]));
  EXPECT_LT(worst, 5.0);  // uncorrected lens distortion alone leaves ~2.5 px

  // OpenCV's published result (left_intrinsics.yml next to the images: f 535.92, c (342.28,
  // 235.57), RMS 0.39, aspect ratio fixed) comes from the classic detector refined by cornerSubPix
  // with an 11x11 half-window and a plain least-squares fit. The test first reproduces that
  // pipeline, so the reference is the published one. Its corners are not all good: in left02 the
  // window reaches past the board's outer corners and moves six of them by 1-6 px (that view's
  // RMS is 1.2 px, here and in the published file), which pulls f up by ~2.7 px. Ours fit
  // Zhang's model in every view, and give f ~ 533.2, where mrcal puts both corner sets once it
  // has rejected the outliers (calib_mrcal_interop_test) and where the replica test with known
  // truth shows our corners do not bias f (calib_board_detector_accuracy_test). So f and c are
  // held to 3 px of the published values, the RMS to below the reference's in every view.
  std::vector<std::vector<cv::Point2f>> reference_pts;
  for (const auto& path : left) {
    const cv::Mat g = cv::imread(path, cv::IMREAD_GRAYSCALE);
    std::vector<cv::Point2f> p;
    ASSERT_TRUE(cv::findChessboardCorners(g, cv::Size(9, 6), p,
                                          cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE));
    cv::cornerSubPix(g, p, cv::Size(11, 11), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 30, 0.01));
    reference_pts.push_back(p);
  }
  // Returns the overall RMS; per_view gets each view's RMS.
  auto zhang = [&](const std::vector<std::vector<cv::Point2f>>& pts, cv::Mat* K,
                   std::vector<double>* per_view) {
    *K = cv::Mat::eye(3, 3, CV_64F);
    cv::Mat dist;
    std::vector<cv::Mat> rv, tv;
    const double rms = cv::calibrateCamera(object_pts, pts, cv::Size(640, 480), *K, dist, rv, tv,
                                           cv::CALIB_FIX_ASPECT_RATIO);
    per_view->clear();
    for (size_t v = 0; v < pts.size(); ++v) {
      std::vector<cv::Point2f> projected;
      cv::projectPoints(object_pts[v], rv[v], tv[v], *K, dist, projected);
      per_view->push_back(cv::norm(projected, pts[v], cv::NORM_L2) /
                          std::sqrt(static_cast<double>(pts[v].size())));
    }
    return rms;
  };
  cv::Mat K_ref, K;
  std::vector<double> per_view_ref, per_view;
  const double rms_ref = zhang(reference_pts, &K_ref, &per_view_ref);
  EXPECT_NEAR(K_ref.at<double>(0, 0), 535.92, 0.5);
  EXPECT_NEAR(K_ref.at<double>(0, 2), 342.28, 0.5);
  EXPECT_NEAR(K_ref.at<double>(1, 2), 235.57, 0.5);
  EXPECT_GT(per_view_ref[1], 1.0);  // left02, as in the published file (1.18 px)
  const double rms = zhang(image_pts, &K, &per_view);
  EXPECT_LT(rms, 0.5);
  EXPECT_LT(rms, 0.75 * rms_ref);
  for (size_t v = 0; v < per_view.size(); ++v) EXPECT_LT(per_view[v], 0.3) << left[v];
  EXPECT_NEAR(K.at<double>(0, 0), 535.92, 3.0);
  EXPECT_NEAR(K.at<double>(1, 1), 535.92, 3.0);
  EXPECT_NEAR(K.at<double>(0, 2), 342.28, 3.0);
  EXPECT_NEAR(K.at<double>(1, 2), 235.57, 3.0);
  std::printf("Bouguet left: ours f %.2f c (%.2f, %.2f) RMS %.3f px; OpenCV's pipeline f %.2f RMS %.3f px\n",
              K.at<double>(0, 0), K.at<double>(0, 2), K.at<double>(1, 2), rms, K_ref.at<double>(0, 0),
              rms_ref);
}

// A smaller board size than the print: no view may yield a part of the 9x6 board as a 7x4 grid
// (its ids would all be wrong). On left09 the classic detector does find such a sub-grid; the
// squares continuing beyond it give it away.
TEST(RealData, SubBoardOfALargerPrintIsRefused) {
  const auto left = existing(bouguet("left"));
  if (left.size() != 13) GTEST_SKIP() << "opencv-doc's example images are not installed";
  const DetectorOptions o = options(7, 4);
  int refused_as_larger = 0;
  for (const auto& path : left) {
    const BoardDetection d = detect_board(load_image(path).image, o);
    EXPECT_FALSE(d.found) << path;
    if (d.reason.find("more inner corners than 7x4") != std::string::npos) ++refused_as_larger;
  }
  EXPECT_GE(refused_as_larger, 1);
}

TEST(RealData, MrptDistortedStereoPairsAllDetected) {
  std::vector<std::string> paths;
  for (int k = 0; k < 4; ++k)
    for (const char* side : {"left", "right"})
      paths.push_back("/usr/share/mrpt/datasets/stereo-calib/" + std::to_string(k) + "_" + side + ".jpg");
  if (existing(paths).size() != 8) GTEST_SKIP() << "mrpt-common's stereo-calib images are not installed";
  std::vector<BoardDetection> det;
  for (const auto& p : paths) {
    const LoadedImage img = load_image(p);
    ASSERT_TRUE(img.error.empty()) << p << ": " << img.error;
    det.push_back(detect_board(img.image, options()));
    EXPECT_TRUE(det.back().found) << p << ": " << det.back().reason;
    EXPECT_EQ(det.back().luminance, "bgr8->gray");
  }
  // The cameras of a pair sit side by side: the same id is on the same board row, so its
  // vertical position differs by much less than a square.
  for (size_t k = 0; k + 1 < det.size(); k += 2) {
    if (!det[k].found || !det[k + 1].found) continue;
    double dy = 0, square = cv::norm(det[k].corners[1] - det[k].corners[0]);
    for (size_t m = 0; m < det[k].corners.size(); ++m)
      dy = std::max(dy, static_cast<double>(std::abs(det[k].corners[m].y - det[k + 1].corners[m].y)));
    EXPECT_LT(dy, 0.5 * square + 40) << paths[k];
  }
}

}  // namespace
}  // namespace rigcal
