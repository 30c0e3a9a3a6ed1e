#include "rigcal/calib/measure/observation_table.h"

// Read without a helper thread: an observation file is read once, front to back. The header
// truncates long file names in its error messages on purpose (strncpy into a fixed buffer), which
// GCC's middle end reports in our translation unit.
#define CSV_IO_NO_THREAD
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wstringop-truncation"
#include <libfccp/csv.h>
#pragma GCC diagnostic pop

#include <charconv>
#include <cmath>
#include <map>

namespace rigcal {

namespace {

std::string shortest(double v) {
  char buf[32];
  const auto result = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, result.ptr);
}

}  // namespace

std::vector<ObservedPoint> read_observations(const std::string& path, const MeasurementRig& rig) {
  std::vector<ObservedPoint> points;
  try {
    io::CSVReader<4, io::trim_chars<' ', '\t'>, io::double_quote_escape<',', '"'>> in(path);
    in.read_header(io::ignore_no_column, "point", "camera", "u", "v");
    std::map<std::string, std::size_t> index;
    std::string point, camera;
    double u = 0, v = 0;
    while (in.read_row(point, camera, u, v)) {
      const std::string where = path + ":" + std::to_string(in.get_file_line()) + ": ";
      if (point.empty()) throw MeasurementError(where + "the point name is empty");
      const int k = rig.camera_index(camera);
      if (k < 0) {
        std::string names;
        for (const MeasurementCamera& c : rig.cameras) names += (names.empty() ? "" : ", ") + c.name;
        throw MeasurementError(where + "camera '" + camera + "' is not in the calibration (it has " + names +
                               ")");
      }
      if (!std::isfinite(u) || !std::isfinite(v))
        throw MeasurementError(where + "u and v must be finite pixels");
      const auto [it, inserted] = index.emplace(point, points.size());
      if (inserted) points.push_back({point, static_cast<int>(in.get_file_line()), {}});
      points[it->second].observations.push_back({k, Eigen::Vector2d(u, v)});
    }
  } catch (const io::error::base& e) {
    throw MeasurementError(path + ": " + e.what());
  }
  return points;
}

std::string points_csv(const std::vector<ObservedPoint>& points,
                       const std::vector<TriangulatedPoint>& results, bool full_covariance) {
  std::string out = "point,x_mm,y_mm,z_mm,sigma_x_mm,sigma_y_mm,sigma_z_mm,rms_px,cameras";
  if (full_covariance) out += ",cov_xx_mm2,cov_xy_mm2,cov_xz_mm2,cov_yy_mm2,cov_yz_mm2,cov_zz_mm2";
  out += "\n";
  for (std::size_t i = 0; i < points.size(); ++i) {
    const TriangulatedPoint& p = results[i];
    const Eigen::Matrix3d C = p.covariance();
    std::string row = points[i].name;
    if (row.find_first_of(",\"\n") != std::string::npos) {
      std::string quoted = "\"";
      for (char c : row) quoted += c == '"' ? std::string("\"\"") : std::string(1, c);
      row = quoted + "\"";
    }
    for (int a = 0; a < 3; ++a) row += "," + shortest(p.X_mm(a));
    for (int a = 0; a < 3; ++a) row += "," + shortest(std::sqrt(std::max(0.0, C(a, a))));
    row += "," + shortest(p.rms_px) + "," + std::to_string(p.cameras);
    if (full_covariance) {
      for (const auto& [r, c] : {std::pair{0, 0}, {0, 1}, {0, 2}, {1, 1}, {1, 2}, {2, 2}})
        row += "," + shortest(C(r, c));
    }
    out += row + "\n";
  }
  return out;
}

}  // namespace rigcal
