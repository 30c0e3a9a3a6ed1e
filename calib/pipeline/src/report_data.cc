#include "report_data.h"

#include <cmath>

#include "rigcal/calib/formats/camera_centre.h"

namespace rigcal {

namespace {

using nlohmann::json;

// Decimals enough for what a plot or its hover text shows, and a page a third of the size of
// one with every double's 17 digits.
double rounded(double x, int decimals) {
  const double scale = std::pow(10.0, decimals);
  return std::round(x * scale) / scale;
}

json point_json(const Eigen::Vector3d& p) { return {rounded(p(0), 3), rounded(p(1), 3), rounded(p(2), 3)}; }

// NaN (nothing there) is written null, which JSON has and nlohmann writes for it.
json values_json(const std::vector<double>& values, int decimals) {
  json out = json::array();
  for (const double v : values) out.push_back(std::isfinite(v) ? json(rounded(v, decimals)) : json());
  return out;
}

}  // namespace

json cameras_json(const CalibrationResult& calibration) {
  json out = json::array();
  for (const CameraCalibration& c : calibration.cameras) {
    // R maps master into camera coordinates: its rows are the camera's axes in the master frame.
    out.push_back({{"name", c.name},
                   {"side", to_string(c.side)},
                   {"width", c.width},
                   {"height", c.height},
                   {"centre", point_json(camera_centre_mm(c))},
                   {"axes",
                    {point_json(c.R.row(0).transpose()), point_json(c.R.row(1).transpose()),
                     point_json(c.R.row(2).transpose())}}});
  }
  return out;
}

json sets_json(const CalibrationResult& calibration, int board_cols, int board_rows, double square_mm) {
  const double w = (board_cols - 1) * square_mm, h = (board_rows - 1) * square_mm;
  const Eigen::Vector3d corners[4] = {{0, 0, 0}, {w, 0, 0}, {w, h, 0}, {0, h, 0}};
  json out = json::array();
  for (const SetResult& s : calibration.sets) {
    json outline = json::array();
    for (const Eigen::Vector3d& q : corners) outline.push_back(point_json(s.board_R * q + s.board_t_mm));
    out.push_back({{"id", s.id}, {"rms", rounded(s.rms_px, 5)}, {"count", s.count}, {"outline", outline}});
  }
  return out;
}

json observations_json(const std::vector<ResidualSample>& samples, std::size_t cameras) {
  json out = json::array();
  for (std::size_t k = 0; k < cameras; ++k) {
    json set = json::array(), corner = json::array(), u = json::array(), v = json::array();
    json before_du = json::array(), before_dv = json::array(), du = json::array(), dv = json::array();
    json outliers = json::array();
    for (const ResidualSample& s : samples) {
      if (s.camera != static_cast<int>(k)) continue;
      if (s.outlier) outliers.push_back(set.size());
      set.push_back(s.set_id);
      corner.push_back(s.corner);
      u.push_back(rounded(s.pixel(0), 2));
      v.push_back(rounded(s.pixel(1), 2));
      before_du.push_back(rounded(s.before(0), 4));
      before_dv.push_back(rounded(s.before(1), 4));
      du.push_back(rounded(s.after(0), 5));
      dv.push_back(rounded(s.after(1), 5));
    }
    out.push_back({{"set", set},
                   {"corner", corner},
                   {"u", u},
                   {"v", v},
                   {"before_du", before_du},
                   {"before_dv", before_dv},
                   {"du", du},
                   {"dv", dv},
                   {"outliers", outliers}});
  }
  return out;
}

json heatmap_json(const Eigen::MatrixXd& values, double x0, double x1, double y0, double y1,
                  const std::string& title, const std::string& x_label, const std::string& y_label,
                  const std::string& unit, bool y_down) {
  json rows = json::array();
  for (Eigen::Index r = 0; r < values.rows(); ++r) {
    std::vector<double> row(values.cols());
    for (Eigen::Index c = 0; c < values.cols(); ++c) row[c] = values(r, c);
    rows.push_back(values_json(row, 5));
  }
  return {{"kind", "heatmap"}, {"title", title},   {"x_label", x_label}, {"y_label", y_label},
          {"unit", unit},      {"y_down", y_down}, {"x0", x0},           {"x1", x1},
          {"y0", y0},          {"y1", y1},         {"values", rows}};
}

json lines_json(const std::vector<LineSeries>& series, const std::string& title, const std::string& x_label,
                const std::string& y_label) {
  json lines = json::array();
  for (const LineSeries& l : series) {
    lines.push_back(
        {{"name", l.name}, {"x", values_json(l.x, 4)}, {"y", values_json(l.y, 6)}, {"dashed", l.dashed}});
  }
  return {{"kind", "lines"}, {"title", title}, {"x_label", x_label}, {"y_label", y_label}, {"series", lines}};
}

json ratios_json(const std::vector<std::string>& labels, const std::vector<RatioSeries>& series,
                 double band_lo, double band_hi, const std::string& title, const std::string& y_label) {
  json out = json::array();
  for (const RatioSeries& r : series) out.push_back({{"name", r.name}, {"values", values_json(r.values, 4)}});
  return {{"kind", "ratios"}, {"title", title}, {"y_label", y_label},
          {"labels", labels}, {"series", out},  {"band", {rounded(band_lo, 4), rounded(band_hi, 4)}}};
}

std::string script_json(const json& data) {
  // A path that is not UTF-8 (Linux allows it) has its bad bytes replaced rather than failing the report.
  const std::string text = data.dump(-1, ' ', false, json::error_handler_t::replace);
  std::string out;
  out.reserve(text.size() + text.size() / 64);
  for (const char c : text) {
    if (c == '<') {
      out += "\\u003c";
    } else {
      out += c;
    }
  }
  return out;
}

}  // namespace rigcal
