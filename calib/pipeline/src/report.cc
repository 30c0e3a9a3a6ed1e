#include "rigcal/calib/pipeline/report.h"

#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <utility>

#include "report_data.h"
#include "report_scripts.h"
#include "rigcal/calib/formats/atomic_file.h"
#include "rigcal/calib/formats/camera_centre.h"
#include "rigcal/calib/formats/fixed_decimals.h"
#include "rigcal/calib/formats/string_join.h"
#include "rigcal/calib/geometry/pose.h"
#include "rigcal/calib/pipeline/plot.h"
#include "view_residuals.h"

namespace rigcal {

namespace {

using nlohmann::json;

std::string html_escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '&':
        out += "&amp;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(q * (v.size() - 1) + 0.5))];
}

// "x, y, z" with d decimals.
std::string vec3(const Eigen::Vector3d& x, int d) {
  return fixed_decimals(x(0), d) + ", " + fixed_decimals(x(1), d) + ", " + fixed_decimals(x(2), d);
}

// `s` with every character but [A-Za-z0-9._-] percent-encoded: camera names as rigcal accepts them
// ([a-z0-9_-]) stay as they are.
std::string percent_encoded(const std::string& s) {
  static const char* const kHex = "0123456789ABCDEF";
  std::string out;
  for (const char c : s) {
    if ((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' || c == '_' ||
        c == '-') {
      out += c;
    } else {
      const auto u = static_cast<unsigned char>(c);
      out += '%';
      out += kHex[u >> 4];
      out += kHex[u & 15];
    }
  }
  return out;
}

// The file of one of a camera's plots, a plain file name whatever the camera's name holds.
std::string plot_file(const std::string& camera, const char* kind) {
  return percent_encoded(camera) + kind + ".png";
}

// The link from the report's directory to a file, relative (a session's report links its
// session's images, and the two move together), each part percent-encoded.
std::string file_href(const std::filesystem::path& file, const std::filesystem::path& report_dir) {
  namespace fs = std::filesystem;
  const fs::path relative =
      fs::absolute(file).lexically_normal().lexically_relative(fs::absolute(report_dir).lexically_normal());
  std::string href;
  for (const fs::path& part : relative) href += (href.empty() ? "" : "/") + percent_encoded(part.string());
  return href;
}

// The report's plots: each a PNG beside the page, which is what shows where scripts are off, and
// one or more specs in the page's data, from which report.js draws interactive plots over it.
class PlotWriter {
 public:
  explicit PlotWriter(std::filesystem::path dir) : dir_(std::move(dir)) {}

  // Saves each of `images` as its file, side by side in one container of the page, which the
  // plots of `specs` replace, side by side, when scripts run.
  void write(std::ostream& html, const std::vector<std::pair<std::string, cv::Mat>>& images,
             const std::vector<json>& specs) {
    int width = 0, height = 0;
    std::string ids, imgs;
    for (const auto& [file, image] : images) {
      const std::filesystem::path path = dir_ / file;
      if (!cv::imwrite(path.string(), image)) throw std::runtime_error("cannot write " + path.string());
      width += image.cols;
      height = std::max(height, image.rows);
      imgs += "<img src=\"" + percent_encoded(file) + "\">";
    }
    for (const json& spec : specs) {
      ids += (ids.empty() ? "" : " ") + std::to_string(specs_.size());
      specs_.push_back(spec);
    }
    html << "<div class=\"plot\" data-plot=\"" << ids << "\" style=\"width:" << width
         << "px;height:" << height << "px\">" << imgs << "</div>";
  }
  void write(std::ostream& html, const std::string& file, const cv::Mat& image, const json& spec) {
    write(html, {{file, image}}, {spec});
  }

  const json& specs() const { return specs_; }

 private:
  std::filesystem::path dir_;
  json specs_ = json::array();
};

// rigcal-run --validate (cross_validation.h, docs/method.md "Validation").
void write_validation(std::ostream& html, const CrossValidation& v, const CalibrationResult& cal,
                      PlotWriter& plots) {
  // Under the right model spread_ratio^2 ~ chi2(dof) / dof: the ratio's 1 sigma is about 1/sqrt(2 dof).
  const double sd = v.spread_dof > 0 ? 1 / std::sqrt(2.0 * v.spread_dof) : 0;
  html << "<h2>Validation on held-out sets (" << v.folds << " folds)</h2>\n"
       << "<p>The global sets were split into " << v.folds
       << " interleaved folds (each camera's intrinsic sets "
       << "too when the intrinsics are estimated) and the rig fitted " << v.folds << " more times, each time "
       << "without one fold. <b>Held-out RMS</b>: the corners of each fold's sets at the rig fitted without "
          "them "
       << "(their board poses fitted with that rig fixed), against the full fit's RMS; well above 1, the "
          "model "
       << "does not predict views it has not seen. <b>Pose spread</b>: the jackknife 1&sigma; of the "
       << v.folds
       << " fold estimates of the camera's pose (their scatter times (K&minus;1)/&radic;K, since each fold "
          "holds "
       << "(K&minus;1)/K of the data and the folds share most of it) against the full fit's 1&sigma;, over "
          "the 6 "
       << "pose parameters. With the right model it is 1 &plusmn; " << fixed_decimals(sd, 2) << " ("
       << v.spread_dof
       << " degrees of freedom); far above 1, the model misses something (glass not flat, board not flat, "
       << "refractive index wrong) and the reported 1&sigma; is too small.</p>\n";
  html << "<table><tr><th class=l>camera</th><th>in-sample RMS px</th><th>held-out RMS px</th><th>ratio</th>"
       << "<th>pose spread / 1&sigma;</th><th>t spread [mm]</th><th>t 1&sigma; [mm]</th><th>rotation spread "
          "[deg]"
       << "</th><th>rotation 1&sigma; [deg]</th></tr>\n";
  std::vector<std::string> labels;
  RatioSeries held{"held-out / in-sample RMS", {}}, spread{"pose spread / 1 sigma", {}};
  for (std::size_t k = 0; k < v.cameras.size() && k < cal.cameras.size(); ++k) {
    const CameraValidation& c = v.cameras[k];
    const double ratio = c.in_sample.rms_px > 0 ? c.held_out.rms_px / c.in_sample.rms_px : 0;
    const bool master = c.spread_ratio == 0;
    const bool far = !master && std::abs(c.spread_ratio - 1) > 3 * sd;
    html << "<tr><td class=l>" << html_escape(cal.cameras[k].name) << "</td><td>"
         << fixed_decimals(c.in_sample.rms_px, 4) << "</td><td>" << fixed_decimals(c.held_out.rms_px, 4)
         << "</td><td>" << fixed_decimals(ratio, 3) << "</td><td" << (far ? " class=bad" : "") << ">"
         << (master ? "master" : fixed_decimals(c.spread_ratio, 3)) << "</td><td>"
         << (master ? "" : vec3(c.t_spread_mm, 4)) << "</td><td>" << (master ? "" : vec3(c.t_sigma_mm, 4))
         << "</td><td>" << (master ? "" : vec3(c.rotation_spread_deg, 5)) << "</td><td>"
         << (master ? "" : vec3(c.rotation_sigma_deg, 5)) << "</td></tr>\n";
    labels.push_back(cal.cameras[k].name);
    held.values.push_back(ratio);
    spread.values.push_back(master ? std::nan("") : c.spread_ratio);
  }
  html << "<tr><th class=l>all</th><th>" << fixed_decimals(v.in_sample.rms_px, 4) << "</th><th>"
       << fixed_decimals(v.held_out.rms_px, 4) << "</th><th>"
       << fixed_decimals(v.in_sample.rms_px > 0 ? v.held_out.rms_px / v.in_sample.rms_px : 0, 3)
       << "</th><th colspan=5></th></tr></table>\n";
  const char* const title = "Validation (band: 1 +- 2 sd)";
  plots.write(html, "validation.png",
              plot_ratios(labels, {held, spread}, 1 - 2 * sd, 1 + 2 * sd, title, "ratio"),
              ratios_json(labels, {held, spread}, 1 - 2 * sd, 1 + 2 * sd, title, "ratio"));
  html << "\n";
}

std::string error_cells(const ErrorFigures& e) {
  const bool far = e.predicted_rms > 0 && e.rms > 2 * e.predicted_rms;
  return "<td" + std::string(far ? " class=bad" : "") + ">" + fixed_decimals(e.rms, 4) + "</td><td>" +
         fixed_decimals(e.max, 4) + "</td><td>" + fixed_decimals(e.predicted_rms, 4) + "</td>";
}

// The 3D acceptance test (validation_3d.h, docs/measurement.md).
void write_validation_3d(std::ostream& html, const Validation3dResult& v, PlotWriter& plots) {
  html << "<h2>3D acceptance test</h2>\n"
       << "<p>Each pair of cameras that saw a global set triangulates the board's corners (a back camera "
          "through the board's glass), and the result is compared with the board's nominal geometry. "
          "<b>Length error</b>: measured minus nominal distance of every corner pair on a row, a column or "
          "a diagonal, from one square to the whole board (VDI/VDE 2634-1). <b>Shape error</b>: the "
          "corners' distances to the rigid best fit of the nominal board (the paper's position error). "
          "<b>Predicted</b>: the RMS the rig's own uncertainty (pixel noise and the calibration's "
          "covariance) predicts for the same figure; a measured RMS far above it (red: over 2&times;) "
          "says the model misses something the 1&sigma; does not cover. The sets are those of the "
          "calibration itself, so this is a consistency check; rigcal-run --validate adds held-out "
          "figures.</p>\n";
  html << "<table><tr><th class=l>cameras</th><th>sets</th><th>lengths</th><th>length RMS [mm]</th>"
       << "<th>length max [mm]</th><th>predicted RMS [mm]</th><th>shape RMS [mm]</th><th>shape max [mm]</th>"
       << "<th>predicted RMS [mm]</th></tr>\n";
  const auto row = [&](const std::string& name, const Validation3dFigures& f, bool head) {
    const char* cell = head ? "th" : "td";
    html << "<tr><" << cell << " class=l>" << html_escape(name) << "</" << cell << "><td>" << f.sets
         << "</td><td>" << f.lengths << "</td>" << error_cells(f.length_error_mm)
         << error_cells(f.shape_error_mm) << "</tr>\n";
  };
  for (const Validation3dPair& p : v.figures.pairs) row(p.a + " + " + p.b, p.figures, false);
  row("all pairs", v.figures.all, true);
  if (v.figures.held_out) row("held-out sets", *v.figures.held_out, true);
  html << "</table>\n";
  std::vector<LineSeries> lines = {{"length error RMS, all pairs", v.all.nominal_mm, v.all.rms_mm, false},
                                   {"predicted", v.all.nominal_mm, v.all.predicted_rms_mm, true}};
  const char* const title = "Length error against nominal length";
  plots.write(html, "length_error.png", plot_lines(lines, title, "nominal length [mm]", "RMS error [mm]"),
              lines_json(lines, title, "nominal length [mm]", "RMS error [mm]"));
  html << "\n";
}

// Where the rig's uncertainty puts a measurement (uncertainty_map.h).
void write_uncertainty_maps(std::ostream& html, const ReportInput& input, PlotWriter& plots) {
  if (input.pair_maps.empty() && input.projection_maps.empty()) return;
  html
      << "<h2>Uncertainty where you measure</h2>\n"
      << "<p><b>Per pair of cameras</b>: the predicted 3D 1&sigma; (mm, the square root of the covariance's "
         "trace) of a point the pair triangulates, from the pixel noise of the residuals and the "
         "calibration's "
         "own uncertainty, on three planes through the volume the board swept: the plane of the board's "
         "central pose and two parallel to it, offset along its normal (in air: the board is gone when the "
         "rig measures). White: a camera of the pair does not see it. <b>Per camera</b>: the 1&sigma; of the "
         "projection (px, the larger axis) of points at the board's distance, from the calibration's "
         "covariance of the camera's intrinsics and pose alone: large at the edges the views did not cover. "
         "Both are relative to the master camera's frame.</p>\n";
  for (const ReportInput::PairMaps& m : input.pair_maps) {
    std::vector<cv::Mat> panels;
    std::vector<json> specs;
    for (std::size_t p = 0; p < m.planes.size(); ++p) {
      const PlaneMap& plane = m.planes[p];
      char title[96];
      std::snprintf(title, sizeof title, "%s + %s, plane %+.0f mm", m.a.c_str(), m.b.c_str(),
                    m.offsets_mm[p]);
      panels.push_back(plot_heatmap(plane.sigma_mm, plane.x0, plane.x1, plane.y0, plane.y1, title, "x [mm]",
                                    "y [mm]", "mm", false));
      specs.push_back(heatmap_json(plane.sigma_mm, plane.x0, plane.x1, plane.y0, plane.y1, title, "x [mm]",
                                   "y [mm]", "mm", false));
    }
    if (panels.empty()) continue;
    cv::Mat row;
    cv::hconcat(panels, row);
    plots.write(html, {{plot_file(m.a + "_" + m.b, "_sigma3d"), row}}, specs);
    html << "\n";
  }
  for (std::size_t k = 0; k < input.projection_maps.size() && k < input.calibration.cameras.size(); ++k) {
    const Eigen::MatrixXd& map = input.projection_maps[k];
    if (map.size() == 0) continue;
    const CameraCalibration& c = input.calibration.cameras[k];
    char title[96];
    std::snprintf(title, sizeof title, "%s projection 1 sigma at %.0f mm", c.name.c_str(),
                  k < input.projection_distance_mm.size() ? input.projection_distance_mm[k] : 0.0);
    plots.write(html, plot_file(c.name, "_projection_sigma"),
                plot_heatmap(map, 0, c.width, 0, c.height, title, "u [px]", "v [px]", "px", true),
                heatmap_json(map, 0, c.width, 0, c.height, title, "u [px]", "v [px]", "px", true));
    html << "\n";
  }
}

// rigcal-run --compare (calibration_difference.h, docs/method.md "Comparing calibrations").
void write_comparison(std::ostream& html, const CalibrationDifference& d, const std::string& path,
                      PlotWriter& plots) {
  html
      << "<h2>Beside " << html_escape(path) << "</h2>\n"
      << "<p>This calibration minus that one, per camera: the differences of the rotation vector and the "
      << "translation components with the 1&sigma; of each difference, &radic;(&sigma;<sub>a</sub>&sup2; + "
      << "&sigma;<sub>b</sub>&sup2;) from both files (the two estimates taken as independent, as two "
         "sessions "
      << "are). &chi;&sup2; sums the squared normalised differences; it averages its degrees of freedom when "
      << "both 1&sigma; are right and the rig did not move. Overall &chi;&sup2; " << fixed_decimals(d.chi2, 1)
      << " for " << d.dof << " degrees of freedom (&chi;&sup2;/dof "
      << fixed_decimals(d.dof > 0 ? d.chi2 / d.dof : 0, 2) << ").</p>\n";
  html << "<table><tr><th class=l>camera</th><th>rotation diff [deg]</th><th>1&sigma; [deg]</th><th>angle "
          "[deg]"
       << "</th><th>t diff [mm]</th><th>1&sigma; [mm]</th><th>|t diff| [mm]</th><th>&chi;&sup2; / "
          "dof</th></tr>\n";
  std::vector<std::string> labels;
  RatioSeries z{"sqrt(chi2 / dof)", {}};
  for (const CameraDifference& c : d.cameras) {
    if (c.dof == 0) continue;  // the master
    const double r = c.chi2 / c.dof;
    html << "<tr><td class=l>" << html_escape(c.name) << "</td><td>" << vec3(c.rotation_deg, 5) << "</td><td>"
         << vec3(c.rotation_sigma_deg, 5) << "</td><td>" << fixed_decimals(c.angle_deg, 5) << "</td><td>"
         << vec3(c.t_mm, 4) << "</td><td>" << vec3(c.t_sigma_mm, 4) << "</td><td>"
         << fixed_decimals(c.distance_mm, 4) << "</td><td" << (r > 3 ? " class=bad" : "") << ">"
         << fixed_decimals(c.chi2, 1) << " / " << c.dof << "</td></tr>\n";
    labels.push_back(c.name);
    z.values.push_back(std::sqrt(r));
  }
  if (d.index_sigma > 0) {
    html << "<tr><td class=l>n</td><td colspan=6>" << fixed_decimals(d.index, 6) << " &plusmn; "
         << fixed_decimals(d.index_sigma, 6) << "</td><td>"
         << fixed_decimals(std::pow(d.index / d.index_sigma, 2), 1) << " / 1</td></tr>\n";
  }
  html << "</table>\n";
  const char* const title = "Difference / its 1 sigma (RMS over the 6 components)";
  plots.write(html, "comparison.png", plot_ratios(labels, {z}, 0, 1.5, title, "ratio"),
              ratios_json(labels, {z}, 0, 1.5, title, "ratio"));
  html << "\n";
}

// The style, and report.js: it runs once the page is parsed, after Chart.js at its end.
void write_head(std::ostream& html) {
  html << "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>rigcal report</title>\n"
       << "<style>body{font-family:sans-serif;margin:2em;max-width:1400px}table{border-collapse:collapse;"
          "margin:1em 0}"
       << "td,th{border:1px solid #bbb;padding:3px 8px;text-align:right}th{background:#eee}"
       << "td.l,th.l{text-align:left}.bad{color:#b00}.ok{color:#070}"
       << ".plot{display:inline-block;position:relative;vertical-align:top;margin:4px;border:1px solid #ddd}"
       << ".plot img{display:block;float:left}.plot button{margin:2px}</style>\n"
       << "<script>" << kReportJs << "</script>\n</head><body>\n";
}

// The session, the master and the quality gate's verdict.
void write_summary(std::ostream& html, const CalibrationResult& cal, const std::string& quality_verdict) {
  html << "<h1>rigcal calibration report</h1>\n";
  html << "<p>Session <code>" << html_escape(cal.inputs.session) << "</code>, " << cal.inputs.set_ids.size()
       << " global sets, rigcal " << html_escape(cal.inputs.rigcal_version) << ". Master camera <b>"
       << html_escape(cal.master) << "</b>.</p>\n";
  const bool passed = quality_verdict == "passed";
  html << "<p>Quality gate: <b class=\"" << (passed ? "ok" : "bad") << "\">" << html_escape(quality_verdict)
       << "</b></p>\n";
}

void write_glass(std::ostream& html, const CalibrationResult& cal) {
  html << "<h2>Glass</h2>\n<table><tr><th class=l>parameter</th><th>value</th><th>1&sigma;</th><th class=l>"
       << "estimated</th></tr>\n";
  html << "<tr><td class=l>refractive index n</td><td>" << fixed_decimals(cal.refractive_index.value, 6)
       << "</td><td>" << fixed_decimals(cal.refractive_index.sigma, 6) << "</td><td class=l>"
       << (cal.refractive_index.estimated ? "yes" : "no") << "</td></tr>\n";
  html << "<tr><td class=l>thickness d [mm]</td><td>" << fixed_decimals(cal.thickness_mm.value, 4)
       << "</td><td>" << fixed_decimals(cal.thickness_mm.sigma, 4) << "</td><td class=l>"
       << (cal.thickness_mm.estimated ? "yes" : "no") << "</td></tr></table>\n";
}

// Eqs 15-16 per camera and over all.
void write_residuals(std::ostream& html, const CalibrationResult& cal) {
  html << "<h2>Residuals (eqs 15&ndash;16)</h2>\n<table><tr><th class=l>camera</th><th "
          "class=l>side</th><th>RMS px"
       << "</th><th>mean px</th><th>std px</th><th>corners</th><th>outliers</th><th>intrinsic RMS "
          "px</th></tr>\n";
  for (const CameraCalibration& c : cal.cameras) {
    html << "<tr><td class=l>" << html_escape(c.name) << "</td><td class=l>" << to_string(c.side)
         << "</td><td>" << fixed_decimals(c.residuals.rms_px, 4) << "</td><td>"
         << fixed_decimals(c.residuals.mean_px, 4) << "</td><td>" << fixed_decimals(c.residuals.std_px, 4)
         << "</td><td>" << c.residuals.count << "</td><td>" << c.residuals.outliers << "</td><td>"
         << fixed_decimals(c.intrinsic_rms_px, 4) << "</td></tr>\n";
  }
  html << "<tr><th class=l>all</th><th></th><th>" << fixed_decimals(cal.residuals.rms_px, 4) << "</th><th>"
       << fixed_decimals(cal.residuals.mean_px, 4) << "</th><th>" << fixed_decimals(cal.residuals.std_px, 4)
       << "</th><th>" << cal.residuals.count << "</th><th>" << cal.residuals.outliers
       << "</th><th></th></tr></table>\n";
}

// Every camera's pose relative to the master and intrinsics with their 1 sigma, what that 1 sigma
// covers (docs/method.md section 5), and the largest correlations.
void write_cameras(std::ostream& html, const CalibrationResult& cal, bool sigma_includes_intrinsics) {
  html
      << "<h2>Cameras relative to the master, with 1&sigma;</h2>\n<table><tr><th class=l>camera</th>"
      << "<th>rotation vector [deg]</th><th>&sigma; [deg]</th><th>t [mm]</th><th>&sigma; [mm]</th><th>fx</th>"
      << "<th>fy</th><th>cx</th><th>cy</th><th>&sigma; fx, fy, cx, cy</th><th>k1, k2, p1, p2, k3</th></tr>\n";
  for (const CameraCalibration& c : cal.cameras) {
    const Eigen::Vector3d v = rotation_to_angle_axis(c.R) * 180.0 / M_PI;
    std::vector<std::string> dist;
    for (const double d : c.dist) dist.push_back(fixed_decimals(d, 5));
    html << "<tr><td class=l>" << html_escape(c.name) << "</td><td>" << vec3(v, 4) << "</td><td>"
         << vec3(c.sigma.rotation_deg, 5) << "</td><td>" << vec3(c.t_mm, 3) << "</td><td>"
         << vec3(c.sigma.t_mm, 4) << "</td><td>" << fixed_decimals(c.K(0, 0), 2) << "</td><td>"
         << fixed_decimals(c.K(1, 1), 2) << "</td><td>" << fixed_decimals(c.K(0, 2), 2) << "</td><td>"
         << fixed_decimals(c.K(1, 2), 2) << "</td><td>" << fixed_decimals(c.sigma.intrinsics[0], 2) << ", "
         << fixed_decimals(c.sigma.intrinsics[1], 2) << ", " << fixed_decimals(c.sigma.intrinsics[2], 2)
         << ", " << fixed_decimals(c.sigma.intrinsics[3], 2) << "</td><td>" << join(dist) << "</td></tr>\n";
  }
  html << "</table>\n";
  if (sigma_includes_intrinsics) {
    html << "<p>The 1&sigma; covers the corner noise of the global sets and the uncertainty of the "
            "intrinsics.</p>\n";
  } else {
    html << "<p>The intrinsics"
         << (cal.inputs.intrinsics_file.empty()
                 ? ""
                 : " come from " + html_escape(cal.inputs.intrinsics_file) + " and")
         << " are taken as exact: the 1&sigma; covers the corner noise of the global sets only.</p>\n";
  }
  if (cal.covariance) {
    html << "<p>Pixel errors in it (docs/method.md, section 5): the corners' noise, "
         << fixed_decimals(cal.covariance->noise_px, 4)
         << " px per coordinate, and each view's smooth error field, "
         << fixed_decimals(cal.covariance->view_field_px, 4)
         << " px per coefficient (rendered sessions: 0.001&ndash;0.004 px; far more points to a model error "
            "such as a "
            "glass wedge).</p>\n";
  }
  if (!cal.correlations.empty()) {
    html << "<h3>Largest correlations</h3>\n<table><tr><th class=l>a</th><th class=l>b</th><th>r</th></tr>\n";
    for (const Correlation& c : cal.correlations) {
      html << "<tr><td class=l>" << html_escape(c.a) << "</td><td class=l>" << html_escape(c.b) << "</td><td>"
           << fixed_decimals(c.value, 3) << "</td></tr>\n";
    }
    html << "</table>\n";
  }
}

// The rig from above and from the side; with scripts, one view of it that turns with the mouse.
void write_rig_views(std::ostream& html, const ReportInput& input, PlotWriter& plots) {
  const CalibrationResult& cal = input.calibration;
  html << "<h2>The rig</h2>\n";
  plots.write(
      html,
      {{"rig_above.png", plot_rig_view(cal, input.board_cols, input.board_rows, input.square_mm, true)},
       {"rig_side.png", plot_rig_view(cal, input.board_cols, input.board_rows, input.square_mm, false)}},
      {{{"kind", "rig"}, {"title", "The rig (master frame): drag to turn it"}}});
  html << "\n";
}

// Camera ci's residuals before and after the solve, their histogram and field over the image (the
// outliers left out), and the coverage of the image by every corner it saw.
void write_camera_plots(std::ostream& html, const ReportInput& input, size_t ci, PlotWriter& plots) {
  const CameraCalibration& c = input.calibration.cameras[ci];
  std::vector<Eigen::Vector2d> before, after, pixels;
  std::vector<double> norms;
  for (const ResidualSample& s : input.samples) {
    if (s.camera != static_cast<int>(ci) || s.outlier) continue;
    before.push_back(s.before);
    after.push_back(s.after);
    pixels.push_back(s.pixel);
    norms.push_back(s.after.norm());
  }
  std::vector<double> before_norms;
  for (const auto& b : before) before_norms.push_back(b.norm());
  const double lim_before = std::max(0.5, 1.2 * percentile(before_norms, 0.99));
  const double lim_after = std::max(0.1, 1.2 * percentile(norms, 0.99));
  const std::string n = c.name;
  const int camera = static_cast<int>(ci);
  html << "<h2>Camera " << html_escape(n) << " (" << to_string(c.side) << ")</h2>\n";
  const std::string before_title = n + ": before optimisation", after_title = n + ": after optimisation";
  plots.write(html, plot_file(n, "_before"), plot_residual_scatter(before, before_title, lim_before),
              {{"kind", "residuals"},
               {"camera", camera},
               {"stage", "before"},
               {"limit", lim_before},
               {"title", before_title}});
  plots.write(html, plot_file(n, "_after"), plot_residual_scatter(after, after_title, lim_after),
              {{"kind", "residuals"},
               {"camera", camera},
               {"stage", "after"},
               {"limit", lim_after},
               {"title", after_title}});
  const std::string hist_title = n + ": |residual| after";
  plots.write(
      html, plot_file(n, "_hist"), plot_histogram(norms, 30, lim_after, hist_title, "px"),
      {{"kind", "histogram"}, {"camera", camera}, {"bins", 30}, {"limit", lim_after}, {"title", hist_title}});
  const double scale = 0.05 * std::max(c.width, c.height) / std::max(percentile(norms, 0.9), 1e-3);
  const std::string vectors_title = n + ": residuals x" + fixed_decimals(scale, 0) + " over the image";
  plots.write(html, plot_file(n, "_vectors"),
              plot_residual_vectors(pixels, after, c.width, c.height, scale, vectors_title),
              {{"kind", "vectors"}, {"camera", camera}, {"scale", scale}, {"title", vectors_title}});
  std::vector<Eigen::Vector2d> coverage = pixels;
  if (ci < input.intrinsic_corners.size()) {
    coverage.insert(coverage.end(), input.intrinsic_corners[ci].begin(), input.intrinsic_corners[ci].end());
  }
  const std::string coverage_title = n + ": corner coverage (all sets)";
  json coverage_spec = heatmap_json(coverage_counts(coverage, c.width, c.height, 16, 12), 0, c.width, 0,
                                    c.height, coverage_title, "u [px]", "v [px]", "corners", true);
  coverage_spec["blank_zero"] = true;  // a cell without corners is white, as in plot_coverage
  plots.write(html, plot_file(n, "_coverage"),
              plot_coverage(coverage, c.width, c.height, 16, 12, coverage_title), coverage_spec);
  html << "\n";
}

void write_sets(std::ostream& html, const CalibrationResult& cal) {
  std::vector<SetResult> sets = cal.sets;
  std::sort(sets.begin(), sets.end(),
            [](const SetResult& a, const SetResult& b) { return a.rms_px > b.rms_px; });
  html << "<h2>Sets, worst first</h2>\n<table><tr><th>set</th><th>RMS px</th><th>corners</th></tr>\n";
  for (const SetResult& s : sets) {
    html << "<tr><td>" << s.id << "</td><td>" << fixed_decimals(s.rms_px, 4) << "</td><td>" << s.count
         << "</td></tr>\n";
  }
  html << "</table>\n";
}

// The image of a view: its link from the report and its name (in the session when it is there).
struct ImageLink {
  std::string href;
  std::string name;
};
using ImageLinks = std::map<std::pair<int, int>, ImageLink>;

ImageLinks image_links(const std::vector<ViewImage>& images, const std::string& session,
                       const std::filesystem::path& report_dir) {
  namespace fs = std::filesystem;
  ImageLinks out;
  for (const ViewImage& v : images) {
    const fs::path in_session =
        fs::absolute(v.path).lexically_normal().lexically_relative(fs::absolute(session).lexically_normal());
    const bool inside = !session.empty() && !in_session.empty() && *in_session.begin() != "..";
    out[{v.set, v.camera}] = {file_href(v.path, report_dir), inside ? in_session.string() : v.path};
  }
  return out;
}

std::string image_cell(const ImageLinks& images, int set, int camera) {
  const auto found = images.find({set, camera});
  if (found == images.end()) return "<td class=l></td>";
  return "<td class=l><a href=\"" + html_escape(found->second.href) + "\">" +
         html_escape(found->second.name) + "</a></td>";
}

// The views by their RMS, worst first, as many as a page holds; the page's data holds them all.
void write_views(std::ostream& html, const CalibrationResult& cal, const std::vector<ViewResiduals>& views,
                 const ImageLinks& images) {
  constexpr std::size_t kListed = 20;
  html << "<h2>Views, worst first</h2>\n<p>Each camera's view of a global set, by the RMS of its corners "
          "at the solution"
       << (views.size() > kListed
               ? " (the " + std::to_string(kListed) + " worst of " + std::to_string(views.size()) + ")"
               : std::string())
       << ", with its worst corner. A view far above the others is a blurred or moved capture, a "
          "reflection on the glass or a wrong detection: open its image.</p>\n"
       << "<table><tr><th>set</th><th class=l>camera</th><th>RMS px</th><th>corners</th><th>worst corner</th>"
          "<th>its |residual| px</th><th>outliers removed</th><th class=l>image</th></tr>\n";
  for (std::size_t k = 0; k < views.size() && k < kListed; ++k) {
    const ViewResiduals& v = views[k];
    html << "<tr><td>" << v.set << "</td><td class=l>" << html_escape(cal.cameras[v.camera].name)
         << "</td><td>" << fixed_decimals(v.rms_px, 4) << "</td><td>" << v.count << "</td><td>"
         << v.worst_corner << "</td><td>" << fixed_decimals(v.worst_px, 4) << "</td><td>" << v.outliers
         << "</td>" << image_cell(images, v.set, v.camera) << "</tr>\n";
  }
  html << "</table>\n";
}

void write_outliers(std::ostream& html, const CalibrationResult& cal,
                    const std::vector<ResidualSample>& samples, const ImageLinks& images) {
  html << "<h2>Outliers removed</h2>\n";
  int outliers = 0;
  std::ostringstream rows;
  for (const ResidualSample& s : samples) {
    if (!s.outlier) continue;
    ++outliers;
    rows << "<tr><td>" << s.set_id << "</td><td class=l>" << html_escape(cal.cameras[s.camera].name)
         << "</td><td>" << s.corner << "</td><td>" << fixed_decimals(s.pixel(0), 1) << ", "
         << fixed_decimals(s.pixel(1), 1) << "</td><td>" << fixed_decimals(s.after.norm(), 3) << "</td>"
         << image_cell(images, s.set_id, s.camera) << "</tr>\n";
  }
  if (outliers == 0) {
    html << "<p>None.</p>\n";
  } else {
    html << "<table><tr><th>set</th><th class=l>camera</th><th>corner</th><th>pixel</th><th>|residual| "
            "px</th><th class=l>image</th></tr>\n"
         << rows.str() << "</table>\n";
  }
}

// What the solve did not trust: the views it took out whole and the cameras that moved, each with
// its figures and likely cause, right under the verdict, since either changes what the rest means.
void write_rejections(std::ostream& html, const CalibrationResult& cal) {
  if (cal.rejected_views.empty() && cal.camera_moves.empty()) return;
  if (!cal.camera_moves.empty()) {
    html
        << "<h2>Cameras that moved</h2>\n<p>Each camera's pose relative to the master, measured set by set, "
           "steps between two sets: the solution is neither position. Calibrate the sets of one position "
           "(<code>rigcal-run --sets</code>).</p>\n<table><tr><th class=l>camera</th><th>last set before</th>"
           "<th>first set after</th><th>move mm</th><th>turn deg</th></tr>\n";
    for (const CameraMoveRecord& m : cal.camera_moves) {
      html << "<tr><td class=l>" << html_escape(m.camera) << "</td><td>" << m.last_set_before << "</td><td>"
           << m.first_set_after << "</td><td>" << fixed_decimals(m.translation_mm, 3) << "</td><td>"
           << fixed_decimals(m.rotation_deg, 4) << "</td></tr>\n";
    }
    html << "</table>\n";
  }
  if (!cal.rejected_views.empty()) {
    html << "<h2>Views taken out</h2>\n<p>Views whose corners contradict the rest of the session, taken out "
            "whole before corner outliers were looked for (docs/method.md, \"Inconsistent views\").</p>\n"
            "<table><tr><th>set</th><th class=l>kind</th><th class=l>camera</th><th>RMS px</th>"
            "<th class=l>why</th></tr>\n";
    for (const RejectedViewRecord& v : cal.rejected_views) {
      html << "<tr><td>" << v.set << "</td><td class=l>" << (v.intrinsic ? "intrinsic" : "global")
           << "</td><td class=l>" << html_escape(v.camera) << "</td><td>" << fixed_decimals(v.rms_px, 3)
           << "</td><td class=l>" << html_escape(v.reason) << "</td></tr>\n";
    }
    html << "</table>\n";
  }
}

// The trigger's spread and the board's motion per set, and what they do together: a board moving
// at v = motion_px / dt (dt the preview detections' interval, 0.2 s at the fastest) moves by
// v x spread between two cameras' exposures (docs/formats.md, "The trigger's spread").
void write_capture(std::ostream& html, const std::vector<SetCapture>& captures) {
  const bool any = std::any_of(captures.begin(), captures.end(), [](const SetCapture& c) {
    return c.spread_ms > 0 || c.motion_px.has_value();
  });
  if (!any) return;
  constexpr double kFastestDetectionS = 0.2;
  html
      << "<h2>Capture</h2>\n<p>Per global set: the trigger's spread (the frames' arrival times at the host), "
         "the board's largest corner motion in a camera's preview just before the set, and the shift "
         "between two cameras' exposures they give together (motion / "
      << kFastestDetectionS
      << " s &times; spread, at most). A shift near the residual RMS is a board that moved during the "
         "capture.</p>\n<table><tr><th>set</th><th>spread ms</th><th>motion px</th><th class=l>camera</th>"
         "<th>shift px, at most</th></tr>\n";
  for (const SetCapture& c : captures) {
    html << "<tr><td>" << c.set << "</td><td>" << fixed_decimals(c.spread_ms, 2) << "</td>";
    if (c.motion_px) {
      html << "<td>" << fixed_decimals(*c.motion_px, 3) << "</td><td class=l>" << html_escape(c.motion_camera)
           << "</td><td>" << fixed_decimals(*c.motion_px / kFastestDetectionS * c.spread_ms / 1000, 4)
           << "</td>";
    } else {
      html << "<td>not known</td><td class=l></td><td></td>";
    }
    html << "</tr>\n";
  }
  html << "</table>\n";
}

void write_warnings(std::ostream& html, const std::vector<std::string>& warnings) {
  if (warnings.empty()) return;
  html << "<h2>Warnings</h2>\n<ul>\n";
  for (const std::string& w : warnings) html << "<li>" << html_escape(w) << "</li>\n";
  html << "</ul>\n";
}

}  // namespace

cv::Mat plot_rig_view(const CalibrationResult& calibration, int board_cols, int board_rows, double square_mm,
                      bool from_above) {
  // Horizontal axis x (master frame), vertical axis z (from above) or y (from the side).
  const int vertical = from_above ? 2 : 1;
  std::vector<Eigen::Vector3d> centres, axes;
  for (const CameraCalibration& c : calibration.cameras) {
    centres.push_back(camera_centre_mm(c));
    axes.push_back(c.R.transpose() * Eigen::Vector3d(0, 0, 1));
  }
  std::vector<std::array<Eigen::Vector3d, 4>> boards;
  const double w = (board_cols - 1) * square_mm, h = (board_rows - 1) * square_mm;
  for (const SetResult& s : calibration.sets) {
    std::array<Eigen::Vector3d, 4> q;
    const Eigen::Vector3d corners[4] = {{0, 0, 0}, {w, 0, 0}, {w, h, 0}, {0, h, 0}};
    for (int k = 0; k < 4; ++k) q[k] = s.board_R * corners[k] + s.board_t_mm;
    boards.push_back(q);
  }
  double lo_x = 1e300, hi_x = -1e300, lo_v = 1e300, hi_v = -1e300;
  auto extend = [&](const Eigen::Vector3d& p) {
    lo_x = std::min(lo_x, p(0));
    hi_x = std::max(hi_x, p(0));
    lo_v = std::min(lo_v, p(vertical));
    hi_v = std::max(hi_v, p(vertical));
  };
  for (const auto& c : centres) extend(c);
  for (const auto& b : boards)
    for (const auto& p : b) extend(p);
  if (lo_x > hi_x) lo_x = -1, hi_x = 1, lo_v = -1, hi_v = 1;
  const double span = std::max({hi_x - lo_x, hi_v - lo_v, 1.0});
  const double cx = 0.5 * (lo_x + hi_x), cv_ = 0.5 * (lo_v + hi_v), half = 0.6 * span;
  PlotFrame f = make_plot(560, 560, cx - half, cx + half, cv_ - half, cv_ + half,
                          from_above ? "Rig from above (master frame)" : "Rig from the side (master frame)",
                          "x [mm]", from_above ? "z [mm]" : "y [mm]", !from_above);
  for (const auto& b : boards) {
    for (int k = 0; k < 4; ++k) {
      cv::line(f.canvas, f.to_pixel(b[k](0), b[k](vertical)),
               f.to_pixel(b[(k + 1) % 4](0), b[(k + 1) % 4](vertical)), cv::Scalar(170, 170, 170), 1,
               cv::LINE_AA);
    }
  }
  for (size_t i = 0; i < centres.size(); ++i) {
    const bool front = calibration.cameras[i].side == Side::kFront;
    const cv::Scalar color = front ? cv::Scalar(200, 110, 30) : cv::Scalar(40, 140, 40);
    const Eigen::Vector3d tip = centres[i] + axes[i] * 0.15 * span;
    const cv::Point2d a = f.to_pixel(centres[i](0), centres[i](vertical));
    cv::arrowedLine(f.canvas, a, f.to_pixel(tip(0), tip(vertical)), color, 2, cv::LINE_AA, 0, 0.2);
    cv::circle(f.canvas, a, 4, color, -1, cv::LINE_AA);
    // Right of the camera and above it, unless that leaves the plot: a camera near the right edge
    // has its name on its left.
    const std::string label = calibration.cameras[i].name + (front ? " (front)" : " (back)");
    int baseline = 0;
    const cv::Size size = cv::getTextSize(label, cv::FONT_HERSHEY_SIMPLEX, 0.45, 1, &baseline);
    cv::Point at(int(a.x) + 6, int(a.y) - 6);
    if (at.x + size.width > f.area.x + f.area.width - 2) at.x = int(a.x) - 6 - size.width;
    if (at.y - size.height < f.area.y + 2) at.y = int(a.y) + 6 + size.height;
    at.x = std::max(at.x, f.area.x + 2);
    cv::putText(f.canvas, label, at, cv::FONT_HERSHEY_SIMPLEX, 0.45, color, 1, cv::LINE_AA);
  }
  return f.canvas;
}

std::string write_report(const ReportInput& input, const std::string& report_dir) {
  namespace fs = std::filesystem;
  const fs::path final_dir(report_dir);
  const fs::path tmp =
      final_dir.parent_path() / (final_dir.filename().string() + ".tmp-" + std::to_string(::getpid()));
  fs::remove_all(tmp);
  fs::create_directories(tmp);
  try {
    const CalibrationResult& cal = input.calibration;
    const ImageLinks images = image_links(input.images, cal.inputs.session, final_dir);
    const std::vector<ViewResiduals> views = views_worst_first(input.samples);
    PlotWriter plots(tmp);
    std::ostringstream html;
    write_head(html);
    write_summary(html, cal, input.quality_verdict);
    write_rejections(html, cal);
    write_glass(html, cal);
    write_residuals(html, cal);
    write_cameras(html, cal, input.sigma_includes_intrinsics);
    if (input.validation_3d) write_validation_3d(html, *input.validation_3d, plots);
    write_uncertainty_maps(html, input, plots);
    if (input.validation) write_validation(html, *input.validation, cal, plots);
    if (input.comparison) write_comparison(html, *input.comparison, input.comparison_path, plots);
    write_rig_views(html, input, plots);
    for (size_t ci = 0; ci < cal.cameras.size(); ++ci) write_camera_plots(html, input, ci, plots);
    write_sets(html, cal);
    write_views(html, cal, views, images);
    write_capture(html, input.captures);
    write_outliers(html, cal, input.samples, images);
    write_warnings(html, input.warnings);
    json views_data = json::array();
    for (const ViewResiduals& v : views) {
      const auto image = images.find({v.set, v.camera});
      views_data.push_back({{"set", v.set},
                            {"camera", v.camera},
                            {"rms", v.rms_px},
                            {"count", v.count},
                            {"worst_corner", v.worst_corner},
                            {"worst", v.worst_px},
                            {"image", image == images.end() ? "" : image->second.href}});
    }
    const json data = {{"cameras", cameras_json(cal)},
                       {"sets", sets_json(cal, input.board_cols, input.board_rows, input.square_mm)},
                       {"observations", observations_json(input.samples, cal.cameras.size())},
                       {"views", views_data},
                       {"plots", plots.specs()}};
    html << "<script type=\"application/json\" id=\"rigcal-data\">" << script_json(data) << "</script>\n"
         << "<script>" << kChartJs << "</script>\n</body></html>\n";
    write_file_atomically((tmp / "index.html").string(), html.str());
  } catch (...) {
    std::error_code ignored;
    fs::remove_all(tmp, ignored);
    throw;
  }
  replace_directory(tmp.string(), final_dir.string());
  return (final_dir / "index.html").string();
}

}  // namespace rigcal
