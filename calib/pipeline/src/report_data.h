#pragma once
// The data the report's script (report/report.js) draws its plots from, as JSON in the page: the
// rig, every observation of the global solve with its residuals, and a spec per plot.
// docs/report.md, "The page's data", describes it.

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "rigcal/calib/formats/calibration_file.h"
#include "rigcal/calib/pipeline/plot.h"
#include "rigcal/calib/pipeline/report.h"

namespace rigcal {

// Per camera: name, side, image size, and its centre and axes (x, y, z: the optical axis) in the
// master frame, mm.
nlohmann::json cameras_json(const CalibrationResult& calibration);

// Per global set: id, RMS, corner count and the board's outline (its four outer corners) in the
// master frame, mm.
nlohmann::json sets_json(const CalibrationResult& calibration, int board_cols, int board_rows,
                         double square_mm);

// Per camera (as indexed in calibration.cameras), its observations column by column: set, corner,
// observed pixel u, v, residual before the solve (before_du, before_dv) and after it (du, dv), and
// the indices of the observations the outlier test removed.
nlohmann::json observations_json(const std::vector<ResidualSample>& samples, std::size_t cameras);

// The spec of a heat map: values(row, col) over [x0, x1] x [y0, y1] (row 0 at y0; NaN: nothing
// there, written null), each with `unit`.
nlohmann::json heatmap_json(const Eigen::MatrixXd& values, double x0, double x1, double y0, double y1,
                            const std::string& title, const std::string& x_label, const std::string& y_label,
                            const std::string& unit, bool y_down);

// The spec of a line plot: plot_lines' series.
nlohmann::json lines_json(const std::vector<LineSeries>& series, const std::string& title,
                          const std::string& x_label, const std::string& y_label);

// The spec of a ratio plot: plot_ratios' labels, series (NaN written null) and band.
nlohmann::json ratios_json(const std::vector<std::string>& labels, const std::vector<RatioSeries>& series,
                           double band_lo, double band_hi, const std::string& title,
                           const std::string& y_label);

// `json` as the text of a <script type="application/json"> element: every '<' written \u003c, so
// that no string in it (a camera name, a path) can end the element.
std::string script_json(const nlohmann::json& json);

}  // namespace rigcal
