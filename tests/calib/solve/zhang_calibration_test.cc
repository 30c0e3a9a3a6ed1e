#include "rigcal/calib/solve/zhang_calibration.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <string>
#include <vector>

namespace rigcal {
namespace {

constexpr int kWidth = 1280;
constexpr int kHeight = 960;

CameraIntrinsics truth_camera() {
  CameraIntrinsics c;
  c.p = {1100.0, 1096.0, 652.3, 471.8, 0.0, -0.21, 0.09, 0.0008, -0.0005, 0.0};
  c.width = kWidth;
  c.height = kHeight;
  return c;
}

std::vector<Eigen::Vector3d> board_points(int cols, int rows, double s) {
  std::vector<Eigen::Vector3d> pts;
  for (int j = 0; j < rows; ++j)
    for (int i = 0; i < cols; ++i) pts.emplace_back(i * s, j * s, 0.0);
  return pts;
}

// Views of a 10x8 board (25 mm) tilted up to ~40 deg at 450-650 mm; every corner inside the image.
struct Synthetic {
  std::vector<PlanarView> views;
  std::vector<Pose> poses;
};

Synthetic make_views(const CameraIntrinsics& cam, int n_views, double noise_px, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> tilt(-40.0, 40.0), roll(-30.0, 30.0), dist(450.0, 650.0),
      shift(-60.0, 60.0);
  std::normal_distribution<double> noise(0.0, 1.0);
  const auto board = board_points(10, 8, 25.0);
  const Eigen::Vector3d centre(4.5 * 25.0, 3.5 * 25.0, 0.0);
  Synthetic out;
  while (static_cast<int>(out.views.size()) < n_views) {
    const double deg = M_PI / 180.0;
    const Eigen::Matrix3d R = (Eigen::AngleAxisd(roll(rng) * deg, Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(tilt(rng) * deg, Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(tilt(rng) * deg, Eigen::Vector3d::UnitX()))
                                  .toRotationMatrix();
    const Eigen::Vector3d t = Eigen::Vector3d(shift(rng), shift(rng), dist(rng)) - R * centre;
    PlanarView view;
    bool inside = true;
    for (const auto& X : board) {
      Eigen::Vector2d px;
      if (!project_camera_point(cam.p.data(), Eigen::Vector3d(R * X + t), &px) || px(0) < 0 || px(1) < 0 ||
          px(0) > kWidth - 1 || px(1) > kHeight - 1) {
        inside = false;
        break;
      }
      view.board.push_back(X);
      view.pixels.push_back(px + noise_px * Eigen::Vector2d(noise(rng), noise(rng)));
    }
    if (!inside) continue;
    out.views.push_back(view);
    out.poses.push_back({R, t});
  }
  return out;
}

struct CvResult {
  cv::Mat K, dist;
  double rms;
};

CvResult opencv_calibrate(const std::vector<PlanarView>& views, cv::Size size, int flags) {
  std::vector<std::vector<cv::Point3f>> obj;
  std::vector<std::vector<cv::Point2f>> img;
  for (const auto& v : views) {
    std::vector<cv::Point3f> o;
    std::vector<cv::Point2f> p;
    for (size_t k = 0; k < v.board.size(); ++k) {
      o.emplace_back(static_cast<float>(v.board[k](0)), static_cast<float>(v.board[k](1)), 0.f);
      p.emplace_back(static_cast<float>(v.pixels[k](0)), static_cast<float>(v.pixels[k](1)));
    }
    obj.push_back(o);
    img.push_back(p);
  }
  CvResult r;
  r.K = cv::Mat::eye(3, 3, CV_64F);
  r.dist = cv::Mat::zeros(1, 5, CV_64F);
  std::vector<cv::Mat> rvecs, tvecs;
  r.rms = cv::calibrateCamera(obj, img, size, r.K, r.dist, rvecs, tvecs, flags,
                              cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 200, 1e-12));
  return r;
}

TEST(ZhangCalibration, RecoversTruthWithoutNoise) {
  const CameraIntrinsics truth = truth_camera();
  const Synthetic data = make_views(truth, 12, 0.0, 1);
  const ZhangResult r = calibrate_zhang(data.views, kWidth, kHeight);
  for (int k = 0; k < kNumIntrinsics; ++k) {
    EXPECT_NEAR(r.intrinsics.p[k], truth.p[k], 1e-7 * std::max(1.0, std::abs(truth.p[k])))
        << "parameter " << k;
  }
  EXPECT_LT(r.rms_px, 1e-8);
  ASSERT_EQ(r.camera_from_board.size(), data.poses.size());
  for (size_t v = 0; v < data.poses.size(); ++v) {
    EXPECT_LT(rotation_distance_deg(r.camera_from_board[v].R, data.poses[v].R), 1e-8);
    EXPECT_LT((r.camera_from_board[v].t - data.poses[v].t).norm(), 1e-6);
    EXPECT_LT(r.view_rms_px[v], 1e-8);
  }
  EXPECT_EQ(r.sigma[kSkew], 0.0);
}

TEST(ZhangCalibration, RecoversSkewWhenFreed) {
  CameraIntrinsics truth = truth_camera();
  truth.p[kSkew] = 1.7;
  const Synthetic data = make_views(truth, 12, 0.0, 2);
  ZhangOptions opt;
  opt.lens.fix_skew = false;
  const ZhangResult r = calibrate_zhang(data.views, kWidth, kHeight, opt);
  EXPECT_NEAR(r.intrinsics.p[kSkew], 1.7, 1e-6);
  EXPECT_NEAR(r.intrinsics.p[kFx], truth.p[kFx], 1e-6);
  EXPECT_NEAR(r.intrinsics.p[kCx], truth.p[kCx], 1e-6);
}

TEST(ZhangCalibration, ClosedFormIsNearTruthBeforeRefinement) {
  CameraIntrinsics truth = truth_camera();
  for (int k = kK1; k <= kK3; ++k) truth.p[k] = 0;
  truth.p[kSkew] = 2.0;
  const Synthetic data = make_views(truth, 8, 0.0, 3);
  std::vector<Eigen::Matrix3d> H;
  for (const auto& v : data.views) H.push_back(estimate_homography(v.board, v.pixels));
  const Eigen::Matrix3d K = zhang_closed_form(H, false, kWidth, kHeight);
  EXPECT_LT((K - truth.K()).norm(), 1e-6);
  for (size_t v = 0; v < H.size(); ++v) {
    const Pose p = pose_from_homography(H[v], K);
    EXPECT_LT(rotation_distance_deg(p.R, data.poses[v].R), 1e-7);
    EXPECT_LT((p.t - data.poses[v].t).norm(), 1e-5);
  }
}

// Under noise the reported 1 sigma must describe the actual scatter of the estimates.
TEST(ZhangCalibration, SigmaMatchesScatterUnderNoise) {
  const CameraIntrinsics truth = truth_camera();
  const int trials = 40;
  const std::vector<int> checked = {kFx, kFy, kCx, kCy, kK1, kK2, kP1};
  std::vector<double> sum_z2(kNumIntrinsics, 0.0);
  double sum_noise = 0;
  double sum_chi2 = 0;  // the full covariance: Mahalanobis distance over the free parameters
  int dof = 0;
  for (int t = 0; t < trials; ++t) {
    const Synthetic data = make_views(truth, 12, 0.3, 100 + t);
    const ZhangResult r = calibrate_zhang(data.views, kWidth, kHeight);
    sum_noise += r.residual_sigma_px;
    for (int k : checked) {
      const double z = (r.intrinsics.p[k] - truth.p[k]) / r.sigma[k];
      sum_z2[k] += z * z;
    }
    ASSERT_EQ(r.covariance.rows(), kNumIntrinsics);
    std::vector<int> free;
    for (int k = 0; k < kNumIntrinsics; ++k) {
      EXPECT_NEAR(std::sqrt(r.covariance(k, k)), r.sigma[k], 1e-12 * (1 + r.sigma[k]));
      if (r.covariance(k, k) > 0) free.push_back(k);
    }
    Eigen::VectorXd e(free.size());
    for (size_t i = 0; i < free.size(); ++i) e(i) = r.intrinsics.p[free[i]] - truth.p[free[i]];
    sum_chi2 += e.dot(r.covariance(free, free).ldlt().solve(e));
    dof = static_cast<int>(free.size());
  }
  EXPECT_NEAR(sum_noise / trials, 0.3, 0.01);
  EXPECT_GT(sum_chi2 / (trials * dof), 0.75);  // 40 draws of chi^2(dof): mean/dof 1 within ~0.1
  EXPECT_LT(sum_chi2 / (trials * dof), 1.3);
  for (int k : checked) {
    const double rms_z = std::sqrt(sum_z2[k] / trials);
    EXPECT_GT(rms_z, 0.65) << "parameter " << k;
    EXPECT_LT(rms_z, 1.4) << "parameter " << k;
  }
}

struct FlagCase {
  ZhangOptions options;
  int cv_flags;
};

TEST(ZhangCalibration, AgreesWithOpenCV) {
  const CameraIntrinsics truth = truth_camera();
  const Synthetic data = make_views(truth, 15, 0.25, 7);
  std::vector<FlagCase> cases(4);
  cases[0].cv_flags = 0;
  cases[1].options.lens.fix_aspect = true;
  cases[1].cv_flags = cv::CALIB_FIX_ASPECT_RATIO;
  cases[2].options.lens.fix_k3 = true;
  cases[2].cv_flags = cv::CALIB_FIX_K3;
  cases[3].options.lens.fix_tangential = true;
  cases[3].options.lens.fix_k3 = true;
  cases[3].cv_flags = cv::CALIB_ZERO_TANGENT_DIST | cv::CALIB_FIX_K3;
  for (const auto& c : cases) {
    const ZhangResult r = calibrate_zhang(data.views, kWidth, kHeight, c.options);
    const CvResult cv = opencv_calibrate(data.views, cv::Size(kWidth, kHeight), c.cv_flags);
    EXPECT_LT(std::abs(r.intrinsics.p[kFx] / cv.K.at<double>(0, 0) - 1), 1e-3) << "flags " << c.cv_flags;
    EXPECT_LT(std::abs(r.intrinsics.p[kFy] / cv.K.at<double>(1, 1) - 1), 1e-3) << "flags " << c.cv_flags;
    EXPECT_LT(std::abs(r.intrinsics.p[kCx] - cv.K.at<double>(0, 2)), 0.5) << "flags " << c.cv_flags;
    EXPECT_LT(std::abs(r.intrinsics.p[kCy] - cv.K.at<double>(1, 2)), 0.5) << "flags " << c.cv_flags;
    EXPECT_NEAR(r.rms_px, cv.rms, 1e-3) << "flags " << c.cv_flags;
    if (c.options.lens.fix_k3) {
      EXPECT_EQ(r.intrinsics.p[kK3], 0.0);
    }
    if (c.options.lens.fix_tangential) {
      EXPECT_EQ(r.intrinsics.p[kP1], 0.0);
    }
    if (c.options.lens.fix_aspect) {
      EXPECT_EQ(r.intrinsics.p[kFx], r.intrinsics.p[kFy]);
    }
  }
}

// Bouguet's left camera as shipped with OpenCV (opencv-doc): 9x6 inner corners, 30 mm squares.
TEST(ZhangCalibration, BouguetLeftCameraMatchesPublishedCalibration) {
  const std::string dir = "/usr/share/doc/opencv-doc/examples/data/";
  const cv::Size pattern(9, 6);
  std::vector<PlanarView> views;
  cv::Size image_size;
  int files = 0;
  for (int i = 1; i <= 14; ++i) {
    char name[32];
    std::snprintf(name, sizeof(name), "left%02d.jpg", i);
    const std::string path = dir + name;
    if (!std::filesystem::exists(path)) continue;
    ++files;
    const cv::Mat gray = cv::imread(path, cv::IMREAD_GRAYSCALE);
    ASSERT_FALSE(gray.empty()) << path;
    image_size = gray.size();
    std::vector<cv::Point2f> corners;
    if (!cv::findChessboardCorners(gray, pattern, corners,
                                   cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE)) {
      continue;
    }
    cv::cornerSubPix(gray, corners, cv::Size(11, 11), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 30, 0.01));
    PlanarView v;
    for (int k = 0; k < pattern.area(); ++k) {
      v.board.emplace_back((k % pattern.width) * 30.0, (k / pattern.width) * 30.0, 0.0);
      v.pixels.emplace_back(corners[k].x, corners[k].y);
    }
    views.push_back(v);
  }
  if (files == 0) GTEST_SKIP() << "Bouguet images not found in " << dir << " (install opencv-doc)";
  ASSERT_GE(views.size(), 10u);

  ZhangOptions opt;
  opt.camera = "bouguet-left";
  opt.lens.fix_aspect = true;  // as OpenCV's calibration sample, whose result we compare with
  const ZhangResult r = calibrate_zhang(views, image_size.width, image_size.height, opt);
  EXPECT_NEAR(r.intrinsics.p[kFx], 535.9, 2.0);
  EXPECT_NEAR(r.intrinsics.p[kCx], 342.3, 2.0);
  EXPECT_NEAR(r.intrinsics.p[kCy], 235.6, 2.0);
  EXPECT_LT(r.rms_px, 0.5);
  EXPECT_GT(r.sigma[kFx], 0.0);
  EXPECT_LT(r.sigma[kFx], 5.0);
  EXPECT_EQ(r.covariance(kFy, kFy), r.covariance(kFx, kFx));  // fy is fx: fully correlated
  EXPECT_EQ(r.covariance(kFx, kFy), r.covariance(kFx, kFx));
  EXPECT_EQ(r.covariance(kCx, kFy), r.covariance(kCx, kFx));

  const CvResult cv = opencv_calibrate(views, image_size, cv::CALIB_FIX_ASPECT_RATIO);
  EXPECT_LT(std::abs(r.intrinsics.p[kFx] / cv.K.at<double>(0, 0) - 1), 1e-3);
  EXPECT_LT(std::abs(r.intrinsics.p[kCx] - cv.K.at<double>(0, 2)), 0.5);
  EXPECT_LT(std::abs(r.intrinsics.p[kCy] - cv.K.at<double>(1, 2)), 0.5);
}

TEST(ZhangCalibration, RejectsFewerThanThreeViews) {
  const Synthetic data = make_views(truth_camera(), 2, 0.0, 11);
  try {
    calibrate_zhang(data.views, kWidth, kHeight, ZhangOptions{"cam7"});
    FAIL() << "expected CalibrationInputError";
  } catch (const CalibrationInputError& e) {
    EXPECT_NE(std::string(e.what()).find("cam7"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("at least 3 views"), std::string::npos) << e.what();
  }
}

TEST(ZhangCalibration, RejectsParallelViews) {
  CameraIntrinsics cam = truth_camera();
  const auto board = board_points(10, 8, 25.0);
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0.0, 0.2);
  std::vector<PlanarView> views;
  // Same 25 deg tilt in every view; only in-plane rotation and position change.
  const Eigen::Matrix3d tilt =
      Eigen::AngleAxisd(25.0 * M_PI / 180, Eigen::Vector3d::UnitX()).toRotationMatrix();
  for (int v = 0; v < 6; ++v) {
    const Eigen::Vector3d t(-100 + 10 * v, -90 + 5 * v, 550 + 20 * v);
    PlanarView view;
    for (const auto& X : board) {
      Eigen::Vector2d px;
      ASSERT_TRUE(project_camera_point(cam.p.data(), Eigen::Vector3d(tilt * X + t), &px));
      view.board.push_back(X);
      view.pixels.push_back(px + Eigen::Vector2d(noise(rng), noise(rng)));
    }
    views.push_back(view);
  }
  try {
    calibrate_zhang(views, kWidth, kHeight, ZhangOptions{"cam3"});
    FAIL() << "expected CalibrationInputError";
  } catch (const CalibrationInputError& e) {
    EXPECT_NE(std::string(e.what()).find("parallel"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("cam3"), std::string::npos) << e.what();
  }
}

TEST(ZhangCalibration, RejectsNonFiniteAndMismatchedInput) {
  Synthetic data = make_views(truth_camera(), 5, 0.0, 12);
  std::vector<PlanarView> nan_views = data.views;
  nan_views[3].pixels[17](1) = std::nan("");
  try {
    calibrate_zhang(nan_views, kWidth, kHeight);
    FAIL() << "expected CalibrationInputError";
  } catch (const CalibrationInputError& e) {
    EXPECT_NE(std::string(e.what()).find("view 3, point 17"), std::string::npos) << e.what();
  }
  std::vector<PlanarView> short_views = data.views;
  short_views[1].pixels.pop_back();
  EXPECT_THROW(calibrate_zhang(short_views, kWidth, kHeight), CalibrationInputError);
  std::vector<PlanarView> off_plane = data.views;
  off_plane[0].board[2](2) = 1.0;
  EXPECT_THROW(calibrate_zhang(off_plane, kWidth, kHeight), CalibrationInputError);
  EXPECT_THROW(calibrate_zhang(data.views, 0, kHeight), CalibrationInputError);
}

}  // namespace
}  // namespace rigcal
