#include "rigcal/calib/pipeline/exports.h"

#include <filesystem>
#include <iomanip>
#include <opencv2/core/eigen.hpp>
#include <sstream>

#include "rigcal/calib/formats/atomic_file.h"
#include "rigcal/calib/geometry/pose.h"

namespace rigcal {

namespace {

cv::Mat to_cv(const Eigen::MatrixXd& m) {
  cv::Mat out;
  cv::eigen2cv(m, out);
  return out;
}

cv::Mat dist_row(const CameraCalibration& c) {
  return (cv::Mat_<double>(1, 5) << c.dist[0], c.dist[1], c.dist[2], c.dist[3], c.dist[4]);
}

// Pose taking camera a's coordinates into camera b's: X_b = R X_a + t.
Pose relative_pose(const CameraCalibration& a, const CameraCalibration& b) {
  const Pose from_master_a{a.R, a.t_mm};
  const Pose from_master_b{b.R, b.t_mm};
  return from_master_b * from_master_a.inverse();
}

std::string num(double v) {
  std::ostringstream s;
  s << std::setprecision(17) << v;
  return s.str();
}

}  // namespace

std::string opencv_camera_yaml(const CameraCalibration& camera, const std::string& master) {
  cv::FileStorage fs(".yaml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
  fs.writeComment("rigcal camera " + camera.name + " (" + to_string(camera.side) +
                  "); R, T map coordinates of the master camera " + master + " into this camera's, mm");
  fs << "camera_name" << camera.name;
  fs << "image_width" << camera.width << "image_height" << camera.height;
  fs << "camera_matrix" << to_cv(camera.K);
  fs << "distortion_coefficients" << dist_row(camera);
  fs << "R" << to_cv(camera.R) << "T" << to_cv(camera.t_mm);
  return fs.releaseAndGetString();
}

std::string opencv_stereo_yaml(const CameraCalibration& a, const CameraCalibration& b) {
  const Pose ab = relative_pose(a, b);
  cv::FileStorage fs(".yaml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
  fs.writeComment("rigcal stereo pair " + a.name + " (1) -> " + b.name + " (2): X2 = R X1 + T, mm");
  fs << "image_size" << cv::Size(a.width, a.height);
  fs << "M1" << to_cv(a.K) << "D1" << dist_row(a);
  fs << "M2" << to_cv(b.K) << "D2" << dist_row(b);
  fs << "R" << to_cv(ab.R) << "T" << to_cv(ab.t);
  return fs.releaseAndGetString();
}

std::string kalibr_camchain_yaml(const CalibrationResult& result, std::vector<std::string>* dropped) {
  std::ostringstream out;
  out << "# Kalibr camchain written by rigcal " << result.inputs.rigcal_version
      << "; T_cn_cnm1 in metres. The glass model is not representable here.\n";
  for (size_t n = 0; n < result.cameras.size(); ++n) {
    const CameraCalibration& c = result.cameras[n];
    if (c.dist[4] != 0) {
      const std::string why = "kalibr " + c.name + ": radtan has no k3, dropped k3=" + num(c.dist[4]);
      if (dropped) dropped->push_back(why);
      out << "# " << why << "\n";
    }
    if (c.K(0, 1) != 0) {
      const std::string why = "kalibr " + c.name + ": pinhole has no skew, dropped skew=" + num(c.K(0, 1));
      if (dropped) dropped->push_back(why);
      out << "# " << why << "\n";
    }
    out << "cam" << n << ":\n";
    out << "  camera_model: pinhole\n";
    out << "  intrinsics: [" << num(c.K(0, 0)) << ", " << num(c.K(1, 1)) << ", " << num(c.K(0, 2)) << ", "
        << num(c.K(1, 2)) << "]\n";
    out << "  distortion_model: radtan\n";
    out << "  distortion_coeffs: [" << num(c.dist[0]) << ", " << num(c.dist[1]) << ", " << num(c.dist[2])
        << ", " << num(c.dist[3]) << "]\n";
    out << "  resolution: [" << c.width << ", " << c.height << "]\n";
    out << "  rostopic: /" << c.name << "/image_raw\n";
    if (n > 0) {
      const Pose rel = relative_pose(result.cameras[n - 1], c);
      out << "  cam_overlaps: [" << n - 1 << "]\n";
      out << "  T_cn_cnm1:\n";
      for (int r = 0; r < 3; ++r) {
        out << "  - [" << num(rel.R(r, 0)) << ", " << num(rel.R(r, 1)) << ", " << num(rel.R(r, 2)) << ", "
            << num(rel.t(r) / 1000.0) << "]\n";
      }
      out << "  - [0.0, 0.0, 0.0, 1.0]\n";
    }
  }
  return out.str();
}

std::string mrcal_cameramodel(const CameraCalibration& camera, std::string* why_not) {
  if (camera.K(0, 1) != 0) {
    if (why_not) *why_not = "mrcal " + camera.name + ": lens models have no skew (skew=" + num(camera.K(0, 1)) + ")";
    return {};
  }
  const Eigen::Vector3d r = rotation_to_angle_axis(camera.R);
  const Eigen::Vector3d t = camera.t_mm / 1000.0;
  std::ostringstream out;
  out << "# mrcal camera model written by rigcal for camera " << camera.name << " (" << to_string(camera.side)
      << ").\n# The glass model is not representable here; extrinsics are relative to the master camera.\n";
  out << "{\n";
  out << "    'lensmodel':  'LENSMODEL_OPENCV5',\n\n";
  out << "    # intrinsics are fx,fy,cx,cy,k1,k2,p1,p2,k3\n";
  out << "    'intrinsics': [ " << num(camera.K(0, 0)) << ", " << num(camera.K(1, 1)) << ", " << num(camera.K(0, 2))
      << ", " << num(camera.K(1, 2));
  for (double d : camera.dist) out << ", " << num(d);
  out << ",],\n\n";
  out << "    # extrinsics are rt_fromref (angle-axis, then translation in metres)\n";
  out << "    'extrinsics': [ " << num(r(0)) << ", " << num(r(1)) << ", " << num(r(2)) << ", " << num(t(0)) << ", "
      << num(t(1)) << ", " << num(t(2)) << ",],\n\n";
  out << "    'imagersize': [ " << camera.width << ", " << camera.height << ",],\n";
  out << "}\n";
  return out.str();
}

std::vector<std::string> write_exports(const CalibrationResult& result, const std::string& dir,
                                       std::vector<std::string>* warnings) {
  namespace fs = std::filesystem;
  std::vector<std::string> written;
  auto put = [&](const fs::path& path, const std::string& content) {
    fs::create_directories(path.parent_path());
    write_file_atomically(path.string(), content);
    written.push_back(path.string());
  };
  const fs::path root(dir);
  for (const CameraCalibration& c : result.cameras) {
    put(root / "opencv" / (c.name + ".yaml"), opencv_camera_yaml(c, result.master));
  }
  for (size_t a = 0; a < result.cameras.size(); ++a) {
    for (size_t b = a + 1; b < result.cameras.size(); ++b) {
      const CameraCalibration& ca = result.cameras[a];
      const CameraCalibration& cb = result.cameras[b];
      put(root / "opencv" / ("stereo_" + ca.name + "_" + cb.name + ".yaml"), opencv_stereo_yaml(ca, cb));
    }
  }
  put(root / "kalibr" / "camchain.yaml", kalibr_camchain_yaml(result, warnings));
  for (const CameraCalibration& c : result.cameras) {
    std::string why_not;
    const std::string model = mrcal_cameramodel(c, &why_not);
    if (model.empty()) {
      if (warnings) warnings->push_back(why_not);
      continue;
    }
    put(root / "mrcal" / (c.name + ".cameramodel"), model);
  }
  return written;
}

}  // namespace rigcal
