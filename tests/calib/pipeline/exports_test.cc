#include "rigcal/calib/pipeline/exports.h"

#include <gtest/gtest.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <opencv2/core.hpp>
#include <opencv2/core/eigen.hpp>
#include <sstream>

#include "rigcal/calib/geometry/camera_model.h"
#include "rigcal/calib/geometry/pose.h"
#include "support/scratch_dir.h"

namespace rigcal {
namespace {

CameraCalibration make_camera(const std::string& name, Side side, const Eigen::Vector3d& rot,
                              const Eigen::Vector3d& t) {
  CameraCalibration c;
  c.name = name;
  c.side = side;
  c.width = 2592;
  c.height = 2048;
  c.K << 2604.3, 0, 1290.1, 0, 2603.7, 1019.8, 0, 0, 1;
  c.dist = {-0.13, 0.14, 0.0004, -0.0003, 0};
  c.R = angle_axis_to_rotation(rot);
  c.t_mm = t;
  return c;
}

CalibrationResult make_rig() {
  CalibrationResult r;
  r.master = "cam1";
  r.inputs.rigcal_version = "test";
  r.cameras.push_back(make_camera("cam1", Side::kFront, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()));
  r.cameras.push_back(make_camera("cam2", Side::kFront, {0.09, 0.74, 0.04}, {-249.0, 1.1, 93.0}));
  r.cameras.push_back(make_camera("cam3", Side::kBack, {0.15, 3.0, 0.23}, {-4.3, -81.8, 766.4}));
  return r;
}

Eigen::MatrixXd read_matrix(const cv::FileStorage& fs, const std::string& key) {
  cv::Mat m;
  fs[key] >> m;
  Eigen::MatrixXd e;
  cv::cv2eigen(m, e);
  return e;
}

TEST(Exports, OpenCvStereoPairMapsFirstCameraIntoSecond) {
  const CalibrationResult rig = make_rig();
  const CameraCalibration& a = rig.cameras[1];
  const CameraCalibration& b = rig.cameras[2];
  cv::FileStorage fs(opencv_stereo_yaml(a, b), cv::FileStorage::READ | cv::FileStorage::MEMORY);
  const Eigen::Matrix3d R = read_matrix(fs, "R");
  const Eigen::Vector3d T = read_matrix(fs, "T");
  // A point in master coordinates, seen by both cameras: the pair's R, T must map a's view to b's.
  const Eigen::Vector3d X_master(12, -30, 350);
  const Eigen::Vector3d Xa = a.R * X_master + a.t_mm;
  const Eigen::Vector3d Xb = b.R * X_master + b.t_mm;
  EXPECT_LT((R * Xa + T - Xb).norm(), 1e-9);
  EXPECT_LT((read_matrix(fs, "M1") - a.K).norm(), 1e-12);
  EXPECT_LT((read_matrix(fs, "M2") - b.K).norm(), 1e-12);
  EXPECT_EQ(read_matrix(fs, "D2").size(), 5);
}

TEST(Exports, OpenCvCameraFileRoundTripsThroughFileStorage) {
  const CalibrationResult rig = make_rig();
  const CameraCalibration& c = rig.cameras[2];
  cv::FileStorage fs(opencv_camera_yaml(c, rig.master), cv::FileStorage::READ | cv::FileStorage::MEMORY);
  EXPECT_EQ(static_cast<int>(fs["image_width"]), c.width);
  EXPECT_EQ(static_cast<int>(fs["image_height"]), c.height);
  EXPECT_LT((read_matrix(fs, "camera_matrix") - c.K).norm(), 1e-12);
  EXPECT_LT((read_matrix(fs, "R") - c.R).norm(), 1e-12);
  EXPECT_LT((read_matrix(fs, "T") - c.t_mm).norm(), 1e-12);
}

TEST(Exports, KalibrChainComposesToEveryCameraPose) {
  const CalibrationResult rig = make_rig();
  std::vector<std::string> dropped;
  const YAML::Node chain = YAML::Load(kalibr_camchain_yaml(rig, &dropped));
  EXPECT_TRUE(dropped.empty());
  Pose master_to_cam;  // identity: cam0 is the master here
  for (size_t n = 1; n < rig.cameras.size(); ++n) {
    const YAML::Node T = chain["cam" + std::to_string(n)]["T_cn_cnm1"];
    ASSERT_TRUE(T.IsSequence()) << "cam" << n;
    Pose step;
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) step.R(r, c) = T[r][c].as<double>();
      step.t(r) = T[r][3].as<double>() * 1000.0;
    }
    master_to_cam = step * master_to_cam;
    EXPECT_LT((master_to_cam.R - rig.cameras[n].R).norm(), 1e-9);
    EXPECT_LT((master_to_cam.t - rig.cameras[n].t_mm).norm(), 1e-6);
  }
  const YAML::Node intr = chain["cam1"]["intrinsics"];
  EXPECT_DOUBLE_EQ(intr[0].as<double>(), rig.cameras[1].K(0, 0));
  EXPECT_EQ(chain["cam1"]["distortion_coeffs"].size(), 4u);
}

TEST(Exports, KalibrReportsWhatRadtanCannotCarry) {
  CalibrationResult rig = make_rig();
  rig.cameras[1].dist[4] = 0.02;
  rig.cameras[2].K(0, 1) = 0.5;
  std::vector<std::string> dropped;
  kalibr_camchain_yaml(rig, &dropped);
  ASSERT_EQ(dropped.size(), 2u);
  EXPECT_NE(dropped[0].find("cam2"), std::string::npos);
  EXPECT_NE(dropped[0].find("k3"), std::string::npos);
  EXPECT_NE(dropped[1].find("cam3"), std::string::npos);
  EXPECT_NE(dropped[1].find("skew"), std::string::npos);
}

// The files on disk read back with the other tools' own readers, every number exact: OpenCV's
// FileStorage (which knows the format by the file's first line) and a YAML reader for Kalibr's.
TEST(Exports, WrittenFilesReadBackExactlyWithTheirReaders) {
  const CalibrationResult rig = make_rig();
  const test::ScratchDir scratch("exports");
  std::vector<std::string> warnings;
  write_exports(rig, scratch.str(), &warnings);
  for (const CameraCalibration& c : rig.cameras) {
    cv::FileStorage fs((scratch.path() / "opencv" / (c.name + ".yaml")).string(), cv::FileStorage::READ);
    ASSERT_TRUE(fs.isOpened()) << c.name;
    EXPECT_EQ(static_cast<std::string>(fs["camera_name"]), c.name);
    EXPECT_EQ(static_cast<int>(fs["image_width"]), c.width);
    EXPECT_EQ(read_matrix(fs, "camera_matrix"), Eigen::MatrixXd(c.K)) << c.name;
    const Eigen::MatrixXd D = read_matrix(fs, "distortion_coefficients");
    ASSERT_EQ(D.rows(), 1);
    ASSERT_EQ(D.cols(), 5);
    for (int k = 0; k < 5; ++k) EXPECT_EQ(D(0, k), c.dist[static_cast<std::size_t>(k)]) << c.name << " " << k;
    EXPECT_EQ(read_matrix(fs, "R"), Eigen::MatrixXd(c.R)) << c.name;
    EXPECT_EQ(read_matrix(fs, "T"), Eigen::MatrixXd(c.t_mm)) << c.name;
  }
  cv::FileStorage pair((scratch.path() / "opencv" / "stereo_cam2_cam3.yaml").string(), cv::FileStorage::READ);
  ASSERT_TRUE(pair.isOpened());
  cv::Size size;
  pair["image_size"] >> size;
  EXPECT_EQ(size, cv::Size(rig.cameras[1].width, rig.cameras[1].height));
  EXPECT_EQ(read_matrix(pair, "M2"), Eigen::MatrixXd(rig.cameras[2].K));

  const YAML::Node chain = YAML::LoadFile((scratch.path() / "kalibr" / "camchain.yaml").string());
  for (std::size_t n = 0; n < rig.cameras.size(); ++n) {
    const CameraCalibration& c = rig.cameras[n];
    const YAML::Node cam = chain["cam" + std::to_string(n)];
    ASSERT_TRUE(cam.IsMap()) << n;
    const double intrinsics[] = {c.K(0, 0), c.K(1, 1), c.K(0, 2), c.K(1, 2)};
    for (int k = 0; k < 4; ++k) EXPECT_EQ(cam["intrinsics"][k].as<double>(), intrinsics[k]) << n << " " << k;
    for (int k = 0; k < 4; ++k) {
      EXPECT_EQ(cam["distortion_coeffs"][k].as<double>(), c.dist[static_cast<std::size_t>(k)])
          << n << " " << k;
    }
    EXPECT_EQ(cam["resolution"][0].as<int>(), c.width);
    EXPECT_EQ(cam["resolution"][1].as<int>(), c.height);
    EXPECT_EQ(cam["rostopic"].as<std::string>(), "/" + c.name + "/image_raw");
  }
}

TEST(Exports, MrcalRefusesSkew) {
  CameraCalibration c = make_rig().cameras[0];
  c.K(0, 1) = 0.3;
  std::string why;
  EXPECT_TRUE(mrcal_cameramodel(c, &why).empty());
  EXPECT_NE(why.find("skew"), std::string::npos);
}

// mrcal itself (Debian's python3-mrcal, run by Debian's /usr/bin/python3) reads our .cameramodel and must
// project a point exactly as our camera model does: an independent check of the lens-model and extrinsics
// conventions.
TEST(Exports, MrcalProjectsLikeOurModel) {
  if (std::system("/usr/bin/python3 -c 'import mrcal' 2>/dev/null") != 0) {
    GTEST_SKIP() << "python3-mrcal is not installed (scripts/install-deps installs it)";
  }
  const CameraCalibration cam = make_rig().cameras[1];
  std::string why;
  const std::string model = mrcal_cameramodel(cam, &why);
  ASSERT_FALSE(model.empty()) << why;
  const test::ScratchDir scratch("mrcal-export");
  const std::filesystem::path dir = scratch.path();
  const auto model_path = dir / "cam.cameramodel";
  std::ofstream(model_path) << model;
  // A point in master coordinates (metres for mrcal), transformed by mrcal's extrinsics.
  const Eigen::Vector3d X_master_mm(40, -25, 420);
  std::ostringstream script;
  script << std::setprecision(17) << "import mrcal, numpy as np\n"
         << "m = mrcal.cameramodel('" << model_path.string() << "')\n"
         << "p = np.array([" << X_master_mm(0) / 1000 << "," << X_master_mm(1) / 1000 << ","
         << X_master_mm(2) / 1000 << "])\n"
         << "pc = mrcal.transform_point_rt(m.extrinsics_rt_fromref(), p)\n"
         << "q = mrcal.project(pc, *m.intrinsics())\n"
         << "print('%.9f %.9f' % (q[0], q[1]))\n";
  const auto script_path = dir / "project.py";
  std::ofstream(script_path) << script.str();
  FILE* pipe = ::popen(("/usr/bin/python3 " + script_path.string()).c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  double u = 0, v = 0;
  const int got = std::fscanf(pipe, "%lf %lf", &u, &v);
  ASSERT_EQ(::pclose(pipe), 0);
  ASSERT_EQ(got, 2);
  const CameraIntrinsics intr = CameraIntrinsics::from_K_dist(cam.K, cam.dist, cam.width, cam.height);
  Eigen::Vector2d px;
  ASSERT_TRUE(project_camera_point(intr.p.data(), Eigen::Vector3d(cam.R * X_master_mm + cam.t_mm), &px));
  EXPECT_NEAR(u, px(0), 1e-6);
  EXPECT_NEAR(v, px(1), 1e-6);
}

}  // namespace
}  // namespace rigcal
