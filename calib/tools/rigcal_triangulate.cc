// rigcal-triangulate: 3D points from their pixels in a calibrated rig, with their uncertainty
// (docs/measurement.md). Exit codes: 0 ok, 2 bad input (nothing written).

#include <CLI/CLI.hpp>
#include <cstdio>
#include <optional>

#include "rigcal/calib/formats/atomic_file.h"
#include "rigcal/calib/formats/format_error.h"
#include "rigcal/calib/measure/observation_table.h"
#include "rigcal/version.h"

int main(int argc, char** argv) {
  CLI::App app{"rigcal-triangulate: triangulate points seen by two or more cameras of a calibrated rig"};
  app.set_version_flag("--version", std::string("rigcal-triangulate ") + rigcal::kVersion);
  std::string calibration_path, observations_path, out_path;
  bool full_covariance = false, no_calibration = false;
  double pixel_sigma = 0;
  std::optional<int> board_set;
  app.add_option("--calibration", calibration_path, "calibration.yaml of the rig (rigcal-run)")->required();
  app.add_option("--observations", observations_path, "OBS.csv: point,camera,u,v (one row per observation)")
      ->required();
  app.add_option("--out", out_path, "POINTS.csv to write (master camera frame, mm)")->required();
  app.add_flag("--covariance", full_covariance, "Add the full 3x3 covariance of each point (six columns)");
  app.add_option("--pixel-sigma", pixel_sigma,
                 "Pixel noise of the observations, per coordinate (default: the calibration's residuals)")
      ->check(CLI::PositiveNumber);
  app.add_flag("--no-calibration-uncertainty", no_calibration,
               "Sigma from pixel noise only, without the calibration's own uncertainty");
  app.add_option("--through-board-of-set", board_set,
                 "Back cameras see the points through the board's glass in this global set's pose "
                 "(n and d of the calibration, their uncertainty carried): the board's own corners");
  CLI11_PARSE(app, argc, argv);

  try {
    // Read once: the rig and, for --through-board-of-set, the set's board pose come from one file.
    const rigcal::CalibrationResult cal = rigcal::load_calibration(calibration_path);
    const rigcal::MeasurementRig rig = rigcal::measurement_rig(cal, calibration_path);
    std::optional<rigcal::GlassPlate> plate;
    if (board_set) {
      for (const rigcal::SetResult& s : cal.sets) {
        if (s.id == *board_set) {
          plate = rigcal::GlassPlate{rigcal::Pose{s.board_R, s.board_t_mm}.inverse(), rig.thickness_mm,
                                     rig.index, true};
        }
      }
      if (!plate) {
        std::fprintf(stderr, "rigcal-triangulate: --through-board-of-set %d: %s has no global set %d\n",
                     *board_set, calibration_path.c_str(), *board_set);
        return 2;
      }
    }
    const std::vector<rigcal::ObservedPoint> points = rigcal::read_observations(observations_path, rig);
    rigcal::TriangulationOptions options;
    options.pixel_sigma_px = pixel_sigma;
    options.calibration_uncertainty = !no_calibration;
    options.plate = plate ? &*plate : nullptr;
    std::vector<rigcal::TriangulatedPoint> results;
    for (const rigcal::ObservedPoint& p : points) {
      try {
        results.push_back(rigcal::triangulate_point(rig, p.observations, options));
      } catch (const rigcal::TriangulationError& e) {
        std::fprintf(stderr, "rigcal-triangulate: %s:%d: point %s: %s\n", observations_path.c_str(), p.line,
                     p.name.c_str(), e.what());
        return 2;
      }
    }
    if (points.empty()) {
      std::fprintf(stderr, "rigcal-triangulate: %s: no observations after the header\n",
                   observations_path.c_str());
      return 2;
    }
    rigcal::write_file_atomically(out_path, rigcal::points_csv(points, results, full_covariance));
    if (!no_calibration && !rig.has_covariance) {
      std::fprintf(stderr,
                   "rigcal-triangulate: %s carries no covariance (written by an older rigcal): sigma is the "
                   "pixel noise's only, the calibration's uncertainty is absent\n",
                   calibration_path.c_str());
    } else if (!no_calibration && !rig.covariance_includes_intrinsics) {
      std::fprintf(
          stderr, "rigcal-triangulate: %s took its intrinsics as exact: sigma leaves out their uncertainty\n",
          calibration_path.c_str());
    }
    std::printf("%zu points -> %s (pixel sigma %.3g px%s)\n", points.size(), out_path.c_str(),
                pixel_sigma > 0 ? pixel_sigma : rig.pixel_sigma_px,
                !no_calibration && rig.has_covariance ? ", with the calibration's uncertainty" : "");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rigcal-triangulate: %s\n", e.what());
    return 2;
  }
  return 0;
}
