// Accuracy against exact truth. On rendered 2592x2048 views rigcal's mean corner error must be no
// worse than findChessboardCornersSB with CALIB_CB_ACCURACY on the same images (labelled slow: SB
// with CALIB_CB_ACCURACY takes seconds per frame at this size). On the hard corpus rigcal must find
// the board wherever SB (EXHAUSTIVE | ACCURACY, full resolution) does, with a mean error no worse
// than SB's in every class. On a replica of Bouguet's left camera, Zhang on our corners must give
// back the intrinsics the replica was rendered with.

#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "rigcal/calib/detect/board_detector.h"
#include "rigcal/calib/geometry/pose.h"
#include "rigcal/calib/sim/board_renderer.h"
#include "rigcal/calib/sim/detection_corpus.h"
#include "support/checkerboard_render.h"
#include "support/corpus_case_image.h"

namespace rigcal {
namespace {

TEST(BoardDetectorAccuracy, NoWorseThanSectorBasedDetectorWithAccuracyFlag) {
  struct View {
    Side side;
    double turn, tilt_x, tilt_y, blur, noise;
  };
  const std::vector<View> views = {{Side::kFront, 0, 25, 10, 0.8, 2},
                                   {Side::kBack, 90, -35, 20, 1.2, 2},
                                   {Side::kFront, 200, 10, -45, 1.8, 4}};
  double ours_total = 0, sb_total = 0;
  for (const View& w : views) {
    test::ViewSpec v;
    v.cols = 14;
    v.rows = 13;
    v.square = 20;
    v.size = cv::Size(2592, 2048);
    v.focal_px = 2600;
    v.distance = 650;
    v.side = w.side;
    v.turn_deg = w.turn;
    v.tilt_x_deg = w.tilt_x;
    v.tilt_y_deg = w.tilt_y;
    v.blur_sigma_px = w.blur;
    v.noise_sigma = w.noise;
    v.supersample = 8;
    const test::RenderedView r = test::render_view(v);
    const cv::Mat img = test::to_mono8(r.image);
    DetectorOptions o;
    o.cols = 14;
    o.rows = 13;
    o.side = w.side;
    const BoardDetection d = detect_board(img, o);
    ASSERT_TRUE(d.found) << d.reason;
    double ours = 0;
    for (size_t k = 0; k < r.truth.size(); ++k) ours += cv::norm(d.corners[k] - r.truth[k]);
    ours /= static_cast<double>(r.truth.size());
    std::vector<cv::Point2f> sb;
    ASSERT_TRUE(cv::findChessboardCornersSB(img, cv::Size(14, 13), sb,
                                            cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_ACCURACY));
    const double theirs = test::mean_nearest_error(sb, r.truth);
    RecordProperty("view_" + std::to_string(&w - views.data()),
                   "ours " + std::to_string(ours) + " px, SB+ACCURACY " + std::to_string(theirs) + " px");
    std::printf("view %td: mean corner error ours %.4f px, SB+ACCURACY %.4f px\n", &w - views.data(), ours,
                theirs);
    EXPECT_LE(ours, theirs * 1.25) << "view " << (&w - views.data());
    ours_total += ours;
    sb_total += theirs;
  }
  EXPECT_LE(ours_total, sb_total);
}

TEST(BoardDetectorAccuracy, HardCorpusFoundWhereverSectorBasedDetectorFindsItAndNoLessAccurate) {
  struct Tally {
    int views = 0, ours = 0, sb = 0, both = 0;
    double ours_error = 0, sb_error = 0;  // summed over the corners of views both found
    int corners = 0;
  };
  std::map<std::string, Tally> by_class;
  for (const CorpusCase& c : render_detection_corpus(CorpusOptions{})) {
    const LoadedImage img = test::decode_case(c);
    ASSERT_TRUE(img.error.empty()) << c.name;
    const cv::Mat gray = to_gray8(img.image, "");
    DetectorOptions o;
    o.cols = c.cols;
    o.rows = c.rows;
    o.side = c.side;
    o.need_unique_orientation = board_orientation_problem(c.cols, c.rows).empty();
    const BoardDetection d = detect_board(img.image, o);
    std::vector<cv::Point2f> sb;
    const bool sb_found = cv::findChessboardCornersSB(gray, cv::Size(c.cols, c.rows), sb,
                                                      cv::CALIB_CB_EXHAUSTIVE | cv::CALIB_CB_ACCURACY);
    Tally& t = by_class[c.cls];
    ++t.views;
    t.ours += d.found;
    t.sb += sb_found;
    if (sb_found) {
      EXPECT_TRUE(d.found) << c.name << ": SB finds the board, we do not (" << d.reason << ")";
    }
    if (d.found && sb_found) {
      ++t.both;
      // Both matched to the nearest true corner (ids are checked in board_detector_hard_corpus_test).
      t.ours_error += test::mean_nearest_error(d.corners, c.truth) * static_cast<double>(c.truth.size());
      t.sb_error += test::mean_nearest_error(sb, c.truth) * static_cast<double>(c.truth.size());
      t.corners += static_cast<int>(c.truth.size());
    }
  }
  std::printf("%-14s %6s %6s %6s %10s %10s\n", "class", "views", "ours", "SB", "ours px", "SB px");
  for (const auto& [cls, t] : by_class) {
    const double ours = t.corners ? t.ours_error / t.corners : 0,
                 theirs = t.corners ? t.sb_error / t.corners : 0;
    std::printf("%-14s %6d %6d %6d %10.4f %10.4f\n", cls.c_str(), t.views, t.ours, t.sb, ours, theirs);
    RecordProperty(cls, "found ours " + std::to_string(t.ours) + " SB " + std::to_string(t.sb) +
                            ", mean error ours " + std::to_string(ours) + " SB " + std::to_string(theirs));
    EXPECT_LE(ours, theirs) << cls;
  }
}

// The replica takes OpenCV's published calibration of Bouguet's left camera (left_intrinsics.yml
// beside the images: K, distortion and the 13 board poses) as the truth and renders its 13 views
// with the simulator's renderer: 640x480, 9x6 corners on 25 mm squares, blur sigma 1 px (edge
// width ~3.1 px; the real images measure 2.5-3.2), noise, JPEG quality 80. So it asks whether
// our corners can recover that camera's f: if the real camera had f = 535.9 we would measure it.
// OpenCV's own pipeline (classic detector, cornerSubPix with an 11x11 half-window) runs beside
// ours on the same frames for scale.
TEST(BoardDetectorAccuracy, BouguetReplicaGivesBackTheIntrinsicsItWasRenderedWith) {
  const std::string yml = "/usr/share/doc/opencv-doc/examples/data/left_intrinsics.yml";
  if (!std::filesystem::exists(yml)) GTEST_SKIP() << "opencv-doc's example data is not installed";
  cv::FileStorage fs(yml, cv::FileStorage::READ);
  cv::Mat K, dist, extrinsics;
  fs["camera_matrix"] >> K;
  fs["distortion_coefficients"] >> dist;
  fs["extrinsic_parameters"] >> extrinsics;  // per view: rvec, tvec in metres (25 mm squares)
  ASSERT_EQ(extrinsics.rows, 13);
  ASSERT_EQ(extrinsics.cols, 6);
  const Eigen::Matrix3d K_e = (Eigen::Matrix3d() << K.at<double>(0, 0), K.at<double>(0, 1),
                               K.at<double>(0, 2), 0, K.at<double>(1, 1), K.at<double>(1, 2), 0, 0, 1)
                                  .finished();
  const CameraIntrinsics truth = CameraIntrinsics::from_K_dist(
      K_e,
      {dist.at<double>(0), dist.at<double>(1), dist.at<double>(2), dist.at<double>(3), dist.at<double>(4)},
      640, 480);
  const PixelRays rays(truth);
  BoardAppearance board;
  board.cols = 9;
  board.rows = 6;
  board.square_mm = 25;
  board.margin_mm = 25;
  board.black_dn = 25;  // the real images: black ~25, white ~240
  board.white_dn = 240;
  board.background_dn = 100;
  SensorOptions sensor;
  sensor.blur_sigma_px = 1.0;
  sensor.read_noise_dn = 1.0;

  std::vector<cv::Point3f> object;
  for (int j = 0; j < 6; ++j)
    for (int i = 0; i < 9; ++i) object.emplace_back(25.f * i, 25.f * j, 0.f);
  std::vector<std::vector<cv::Point3f>> objects;
  std::vector<std::vector<cv::Point2f>> ours, reference;
  double ours_error = 0, reference_error = 0;
  for (int v = 0; v < extrinsics.rows; ++v) {
    const cv::Vec3d rvec(extrinsics.at<double>(v, 0), extrinsics.at<double>(v, 1),
                         extrinsics.at<double>(v, 2));
    const cv::Vec3d tvec = 1000.0 * cv::Vec3d(extrinsics.at<double>(v, 3), extrinsics.at<double>(v, 4),
                                              extrinsics.at<double>(v, 5));
    Pose camera_from_board;
    camera_from_board.R = angle_axis_to_rotation(Eigen::Vector3d(rvec[0], rvec[1], rvec[2]));
    camera_from_board.t = Eigen::Vector3d(tvec[0], tvec[1], tvec[2]);
    std::vector<uchar> jpeg;
    ASSERT_TRUE(cv::imencode(".jpg", render_board(rays, camera_from_board, board, sensor, 7 + v), jpeg,
                             {cv::IMWRITE_JPEG_QUALITY, 80}));
    const cv::Mat image = cv::imdecode(jpeg, cv::IMREAD_GRAYSCALE);
    std::vector<cv::Point2f> true_corners;
    cv::projectPoints(object, rvec, tvec, K, dist, true_corners);

    DetectorOptions o;
    o.cols = 9;
    o.rows = 6;
    const BoardDetection d = detect_board(image, o);
    ASSERT_TRUE(d.found) << "view " << v << ": " << d.reason;
    std::vector<cv::Point2f> theirs;
    ASSERT_TRUE(cv::findChessboardCorners(image, cv::Size(9, 6), theirs,
                                          cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE))
        << "view " << v;
    cv::cornerSubPix(image, theirs, cv::Size(11, 11), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 30, 0.01));
    // Our ids follow the board frame the replica was rendered in; OpenCV's start at either end.
    double worst = 0;
    for (size_t k = 0; k < true_corners.size(); ++k) {
      worst = std::max(worst, static_cast<double>(cv::norm(d.corners[k] - true_corners[k])));
      ours_error += cv::norm(d.corners[k] - true_corners[k]);
    }
    EXPECT_LT(worst, 0.2) << "view " << v;
    reference_error += test::mean_nearest_error(theirs, true_corners) * static_cast<double>(theirs.size());
    ours.push_back(d.corners);
    reference.push_back(theirs);
    objects.push_back(object);
  }
  auto zhang = [&](const std::vector<std::vector<cv::Point2f>>& corners, double* rms) {
    cv::Mat K_fit = cv::Mat::eye(3, 3, CV_64F), dist_fit;
    std::vector<cv::Mat> r, t;
    *rms = cv::calibrateCamera(objects, corners, cv::Size(640, 480), K_fit, dist_fit, r, t,
                               cv::CALIB_FIX_ASPECT_RATIO);
    return K_fit;
  };
  double rms = 0, rms_reference = 0;
  const cv::Mat K_ours = zhang(ours, &rms), K_reference = zhang(reference, &rms_reference);
  const double n = 13.0 * 54.0;
  std::printf("replica truth f %.2f c (%.2f, %.2f)\n", K.at<double>(0, 0), K.at<double>(0, 2),
              K.at<double>(1, 2));
  std::printf("ours:   mean corner error %.4f px, f %.2f c (%.2f, %.2f), RMS %.3f px\n", ours_error / n,
              K_ours.at<double>(0, 0), K_ours.at<double>(0, 2), K_ours.at<double>(1, 2), rms);
  std::printf("OpenCV: mean corner error %.4f px, f %.2f c (%.2f, %.2f), RMS %.3f px\n", reference_error / n,
              K_reference.at<double>(0, 0), K_reference.at<double>(0, 2), K_reference.at<double>(1, 2),
              rms_reference);
  EXPECT_LE(ours_error, reference_error);
  EXPECT_NEAR(K_ours.at<double>(0, 0), K.at<double>(0, 0), 0.5);
  EXPECT_NEAR(K_ours.at<double>(0, 2), K.at<double>(0, 2), 0.5);
  EXPECT_NEAR(K_ours.at<double>(1, 2), K.at<double>(1, 2), 0.5);
}

}  // namespace
}  // namespace rigcal
