#include "rigcal/calib/pipeline/exports.h"

#include <Eigen/Core>
#include <filesystem>
#include <sstream>

#include "rigcal/calib/formats/atomic_file.h"
#include "rigcal/calib/formats/yaml_writer.h"
#include "rigcal/calib/geometry/pose.h"

namespace rigcal {

namespace {

using yaml_io::emit_double;
using yaml_io::emit_doubles_flow;
using yaml_io::emit_key;
using yaml_io::emit_string;
using yaml_io::format_double;

// Pose taking camera a's coordinates into camera b's: X_b = R X_a + t.
Pose relative_pose(const CameraCalibration& a, const CameraCalibration& b) {
  const Pose from_master_a{a.R, a.t_mm};
  const Pose from_master_b{b.R, b.t_mm};
  return from_master_b * from_master_a.inverse();
}

// OpenCV's FileStorage recognises YAML by its own directive line, and reads a matrix as a mapping
// tagged !!opencv-matrix: rows, cols, the element type (d: double) and the elements row by row.
std::string opencv_document(const YAML::Emitter& out) { return "%YAML:1.0\n---\n" + yaml_io::finish(out); }

void emit_opencv_matrix(YAML::Emitter& out, const char* key, const Eigen::MatrixXd& m) {
  emit_key(out, key);
  out << YAML::SecondaryTag("opencv-matrix") << YAML::BeginMap;
  emit_key(out, "rows");
  out << m.rows();
  emit_key(out, "cols");
  out << m.cols();
  emit_key(out, "dt");
  out << "d";
  emit_key(out, "data");
  out << YAML::Flow << YAML::BeginSeq;
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    for (Eigen::Index c = 0; c < m.cols(); ++c) emit_double(out, m(r, c));
  }
  out << YAML::EndSeq << YAML::EndMap;
}

void emit_opencv_distortion(YAML::Emitter& out, const char* key, const CameraCalibration& c) {
  emit_opencv_matrix(out, key, Eigen::Map<const Eigen::Matrix<double, 1, 5>>(c.dist.data()));
}

// One camera of the Kalibr chain; `previous` is the camera before it, whose frame T_cn_cnm1 maps
// from (nullptr for the first).
void emit_kalibr_camera(YAML::Emitter& out, std::size_t n, const CameraCalibration& c,
                        const CameraCalibration* previous) {
  emit_key(out, ("cam" + std::to_string(n)).c_str());
  out << YAML::BeginMap;
  emit_key(out, "camera_model");
  out << "pinhole";
  const double intrinsics[] = {c.K(0, 0), c.K(1, 1), c.K(0, 2), c.K(1, 2)};
  emit_key(out, "intrinsics");
  emit_doubles_flow(out, intrinsics, 4);
  emit_key(out, "distortion_model");
  out << "radtan";
  emit_key(out, "distortion_coeffs");
  emit_doubles_flow(out, c.dist.data(), 4);
  emit_key(out, "resolution");
  out << YAML::Flow << YAML::BeginSeq << c.width << c.height << YAML::EndSeq;
  emit_key(out, "rostopic");
  emit_string(out, "/" + c.name + "/image_raw");
  if (previous) {
    const Pose rel = relative_pose(*previous, c);
    emit_key(out, "cam_overlaps");
    out << YAML::Flow << YAML::BeginSeq << n - 1 << YAML::EndSeq;
    emit_key(out, "T_cn_cnm1");
    out << YAML::BeginSeq;
    for (int r = 0; r < 3; ++r) {
      const double row[] = {rel.R(r, 0), rel.R(r, 1), rel.R(r, 2), rel.t(r) / 1000.0};
      emit_doubles_flow(out, row, 4);
    }
    const double last[] = {0.0, 0.0, 0.0, 1.0};
    emit_doubles_flow(out, last, 4);
    out << YAML::EndSeq;
  }
  out << YAML::EndMap;
}

}  // namespace

std::string opencv_camera_yaml(const CameraCalibration& camera, const std::string& master) {
  YAML::Emitter out;
  out << YAML::Comment("rigcal camera " + camera.name + " (" + to_string(camera.side) +
                       "); R, T map coordinates of the master camera " + master + " into this camera's, mm");
  out << YAML::BeginMap;
  emit_key(out, "camera_name");
  emit_string(out, camera.name);
  emit_key(out, "image_width");
  out << camera.width;
  emit_key(out, "image_height");
  out << camera.height;
  emit_opencv_matrix(out, "camera_matrix", camera.K);
  emit_opencv_distortion(out, "distortion_coefficients", camera);
  emit_opencv_matrix(out, "R", camera.R);
  emit_opencv_matrix(out, "T", camera.t_mm);
  out << YAML::EndMap;
  return opencv_document(out);
}

std::string opencv_stereo_yaml(const CameraCalibration& a, const CameraCalibration& b) {
  const Pose ab = relative_pose(a, b);
  YAML::Emitter out;
  out << YAML::Comment("rigcal stereo pair " + a.name + " (1) -> " + b.name + " (2): X2 = R X1 + T, mm");
  out << YAML::BeginMap;
  emit_key(out, "image_size");
  out << YAML::Flow << YAML::BeginSeq << a.width << a.height << YAML::EndSeq;
  emit_opencv_matrix(out, "M1", a.K);
  emit_opencv_distortion(out, "D1", a);
  emit_opencv_matrix(out, "M2", b.K);
  emit_opencv_distortion(out, "D2", b);
  emit_opencv_matrix(out, "R", ab.R);
  emit_opencv_matrix(out, "T", ab.t);
  out << YAML::EndMap;
  return opencv_document(out);
}

std::string kalibr_camchain_yaml(const CalibrationResult& result, std::vector<std::string>* dropped) {
  // What the chain cannot carry, in camera order, as comments at the top (the emitter would put a
  // comment between two cameras at the end of the line before it).
  std::vector<std::string> why;
  for (const CameraCalibration& c : result.cameras) {
    if (c.dist[4] != 0)
      why.push_back("kalibr " + c.name + ": radtan has no k3, dropped k3=" + format_double(c.dist[4]));
    if (c.K(0, 1) != 0) {
      why.push_back("kalibr " + c.name + ": pinhole has no skew, dropped skew=" + format_double(c.K(0, 1)));
    }
  }
  if (dropped) dropped->insert(dropped->end(), why.begin(), why.end());
  YAML::Emitter out;
  out << YAML::Comment("Kalibr camchain written by rigcal " + result.inputs.rigcal_version +
                       "; T_cn_cnm1 in metres. The glass model is not representable here.");
  for (const std::string& w : why) out << YAML::Comment(w);
  out << YAML::BeginMap;
  for (std::size_t n = 0; n < result.cameras.size(); ++n) {
    emit_kalibr_camera(out, n, result.cameras[n], n > 0 ? &result.cameras[n - 1] : nullptr);
  }
  out << YAML::EndMap;
  return yaml_io::finish(out);
}

std::string mrcal_cameramodel(const CameraCalibration& camera, std::string* why_not) {
  if (camera.K(0, 1) != 0) {
    if (why_not)
      *why_not =
          "mrcal " + camera.name + ": lens models have no skew (skew=" + format_double(camera.K(0, 1)) + ")";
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
  out << "    'intrinsics': [ " << format_double(camera.K(0, 0)) << ", " << format_double(camera.K(1, 1))
      << ", " << format_double(camera.K(0, 2)) << ", " << format_double(camera.K(1, 2));
  for (double d : camera.dist) out << ", " << format_double(d);
  out << ",],\n\n";
  out << "    # extrinsics are rt_fromref (angle-axis, then translation in metres)\n";
  out << "    'extrinsics': [ " << format_double(r(0)) << ", " << format_double(r(1)) << ", "
      << format_double(r(2)) << ", " << format_double(t(0)) << ", " << format_double(t(1)) << ", "
      << format_double(t(2)) << ",],\n\n";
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
