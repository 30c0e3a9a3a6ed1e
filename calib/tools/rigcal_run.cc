// rigcal-run: calibrates a captured session headless (docs/running.md).
// Exit codes: 0 ok, 2 bad input, 3 the result failed its quality gate.

#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>

#include "rigcal/calib/formats/format_error.h"
#include "rigcal/calib/geometry/pose.h"
#include "rigcal/calib/pipeline/calibration_comparison.h"
#include "rigcal/calib/pipeline/calibration_pipeline.h"
#include "rigcal/version.h"

namespace {

nlohmann::json to_json(const rigcal::PipelineResult& r) {
  nlohmann::json j;
  const rigcal::CalibrationResult& c = r.calibration;
  j["calibration"] = r.calibration_path;
  j["report"] = r.report_path;
  j["exports"] = r.export_paths;
  j["quality_ok"] = r.quality_ok;
  j["quality_reason"] = r.quality_reason;
  j["quality_sets"] = r.quality_sets;
  j["warnings"] = r.warnings;
  j["rejected_views"] = nlohmann::json::array();
  for (const rigcal::RejectedViewRecord& v : c.rejected_views) {
    j["rejected_views"].push_back({{"set", v.set},
                                   {"camera", v.camera},
                                   {"kind", v.intrinsic ? "intrinsic" : "global"},
                                   {"rms_px", v.rms_px},
                                   {"reason", v.reason}});
  }
  j["camera_moves"] = nlohmann::json::array();
  for (const rigcal::CameraMoveRecord& m : c.camera_moves) {
    j["camera_moves"].push_back({{"camera", m.camera},
                                 {"between", {m.last_set_before, m.first_set_after}},
                                 {"translation_mm", m.translation_mm},
                                 {"rotation_deg", m.rotation_deg}});
  }
  j["refractive_index"] = {{"value", c.refractive_index.value},
                           {"sigma", c.refractive_index.sigma},
                           {"estimated", c.refractive_index.estimated}};
  j["residuals"] = {{"rms_px", c.residuals.rms_px},
                    {"mean_px", c.residuals.mean_px},
                    {"std_px", c.residuals.std_px},
                    {"count", c.residuals.count},
                    {"outliers", c.residuals.outliers}};
  for (const rigcal::CameraCalibration& cam : c.cameras) {
    j["cameras"].push_back({{"name", cam.name},
                            {"side", rigcal::to_string(cam.side)},
                            {"rms_px", cam.residuals.rms_px},
                            {"t_mm", {cam.t_mm(0), cam.t_mm(1), cam.t_mm(2)}},
                            {"t_sigma_mm", {cam.sigma.t_mm(0), cam.sigma.t_mm(1), cam.sigma.t_mm(2)}}});
  }
  if (c.validation_3d) {
    const auto figures = [](const rigcal::Validation3dFigures& f) {
      const auto e = [](const rigcal::ErrorFigures& x) {
        return nlohmann::json{{"rms", x.rms}, {"max", x.max}, {"predicted_rms", x.predicted_rms}};
      };
      return nlohmann::json{{"sets", f.sets},
                            {"lengths", f.lengths},
                            {"length_error_mm", e(f.length_error_mm)},
                            {"shape_error_mm", e(f.shape_error_mm)}};
    };
    nlohmann::json jv;
    jv["pairs"] = nlohmann::json::array();
    for (const rigcal::Validation3dPair& p : c.validation_3d->pairs) {
      nlohmann::json jp = figures(p.figures);
      jp["cameras"] = {p.a, p.b};
      jv["pairs"].push_back(jp);
    }
    jv["all"] = figures(c.validation_3d->all);
    if (c.validation_3d->held_out) jv["held_out"] = figures(*c.validation_3d->held_out);
    j["validation_3d"] = jv;
  }
  if (r.validation) {
    const rigcal::CrossValidation& v = *r.validation;
    nlohmann::json jv;
    jv["folds"] = v.folds;
    jv["spread_dof"] = v.spread_dof;
    jv["held_out_sets"] = v.held_out_sets;
    jv["in_sample_rms_px"] = v.in_sample.rms_px;
    jv["held_out_rms_px"] = v.held_out.rms_px;
    for (std::size_t k = 0; k < v.cameras.size(); ++k) {
      const rigcal::CameraValidation& cv = v.cameras[k];
      auto vec = [](const Eigen::Vector3d& x) { return nlohmann::json{x(0), x(1), x(2)}; };
      jv["cameras"].push_back({{"name", c.cameras[k].name},
                               {"in_sample_rms_px", cv.in_sample.rms_px},
                               {"held_out_rms_px", cv.held_out.rms_px},
                               {"held_out_count", cv.held_out.count},
                               {"spread_ratio", cv.spread_ratio},
                               {"rotation_spread_deg", vec(cv.rotation_spread_deg)},
                               {"rotation_sigma_deg", vec(cv.rotation_sigma_deg)},
                               {"t_spread_mm", vec(cv.t_spread_mm)},
                               {"t_sigma_mm", vec(cv.t_sigma_mm)}});
    }
    j["validation"] = jv;
  }
  if (r.comparison) {
    const rigcal::CalibrationDifference& d = *r.comparison;
    nlohmann::json jc;
    auto vec = [](const Eigen::Vector3d& x) { return nlohmann::json{x(0), x(1), x(2)}; };
    jc["chi2"] = d.chi2;
    jc["dof"] = d.dof;
    jc["refractive_index"] = {{"difference", d.index}, {"sigma", d.index_sigma}};
    for (const rigcal::CameraDifference& c : d.cameras) {
      jc["cameras"].push_back({{"name", c.name},
                               {"rotation_deg", vec(c.rotation_deg)},
                               {"rotation_sigma_deg", vec(c.rotation_sigma_deg)},
                               {"angle_deg", c.angle_deg},
                               {"t_mm", vec(c.t_mm)},
                               {"t_sigma_mm", vec(c.t_sigma_mm)},
                               {"distance_mm", c.distance_mm},
                               {"centre_distance_mm", c.centre_distance_mm},
                               {"chi2", c.chi2},
                               {"dof", c.dof}});
    }
    j["comparison"] = jc;
  }
  return j;
}

void print_validation(const rigcal::PipelineResult& r) {
  const rigcal::CrossValidation& v = *r.validation;
  std::printf(
      "\nvalidation, %d folds (spread: jackknife 1 sigma of the %d fold fits / the full fit's 1 sigma; "
      "about 1 +- %.2f when the model is right):\n",
      v.folds, v.folds, 1 / std::sqrt(2.0 * v.spread_dof));
  std::printf("%-10s %12s %12s %8s %12s\n", "camera", "in-sample px", "held-out px", "ratio", "pose spread");
  for (std::size_t k = 0; k < v.cameras.size(); ++k) {
    const rigcal::CameraValidation& cv = v.cameras[k];
    std::printf("%-10s %12.4f %12.4f %8.3f ", r.calibration.cameras[k].name.c_str(), cv.in_sample.rms_px,
                cv.held_out.rms_px, cv.in_sample.rms_px > 0 ? cv.held_out.rms_px / cv.in_sample.rms_px : 0.0);
    if (cv.spread_ratio > 0) {
      std::printf("%12.3f\n", cv.spread_ratio);
    } else {
      std::printf("%12s\n", "(master)");
    }
  }
  std::printf("%-10s %12.4f %12.4f %8.3f\n", "all", v.in_sample.rms_px, v.held_out.rms_px,
              v.in_sample.rms_px > 0 ? v.held_out.rms_px / v.in_sample.rms_px : 0.0);
}

void print_comparison(const rigcal::PipelineResult& r, const std::string& path) {
  const rigcal::CalibrationDifference& d = *r.comparison;
  std::printf(
      "\nbeside %s (this minus that; 1 sigma of the difference from both files, taken as independent):\n",
      path.c_str());
  std::printf("%-10s %11s %11s %28s %28s %10s\n", "camera", "angle deg", "|dt| mm", "dt [mm]", "1 sigma [mm]",
              "chi2/dof");
  for (const rigcal::CameraDifference& c : d.cameras) {
    if (c.dof == 0) continue;
    std::printf("%-10s %11.5f %11.4f %9.4f %9.4f %9.4f %9.4f %9.4f %9.4f %6.1f/%d\n", c.name.c_str(),
                c.angle_deg, c.distance_mm, c.t_mm(0), c.t_mm(1), c.t_mm(2), c.t_sigma_mm(0), c.t_sigma_mm(1),
                c.t_sigma_mm(2), c.chi2, c.dof);
  }
  if (d.index_sigma > 0) std::printf("n: %+.6f +- %.6f\n", d.index, d.index_sigma);
  std::printf("chi2 %.1f for %d degrees of freedom\n", d.chi2, d.dof);
}

void print_summary(const rigcal::PipelineResult& r, const std::string& compare_path) {
  const rigcal::CalibrationResult& c = r.calibration;
  std::printf("calibration: %s\n", r.calibration_path.c_str());
  if (!r.report_path.empty()) std::printf("report:      %s\n", r.report_path.c_str());
  std::printf("global sets: %zu, corners: %d, outliers removed: %d\n", c.sets.size(), c.residuals.count,
              c.residuals.outliers);
  std::printf("residuals:   RMS %.4f px, mean %.4f px, std %.4f px\n", c.residuals.rms_px,
              c.residuals.mean_px, c.residuals.std_px);
  for (const rigcal::RejectedViewRecord& v : c.rejected_views) {
    std::printf("view taken out: %s\n", v.reason.c_str());
  }
  for (const rigcal::CameraMoveRecord& m : c.camera_moves) {
    std::printf("camera moved: %s between sets %d and %d: %.3f mm, %.3f deg\n", m.camera.c_str(),
                m.last_set_before, m.first_set_after, m.translation_mm, m.rotation_deg);
  }
  if (c.refractive_index.estimated) {
    std::printf("glass:       n = %.5f +- %.5f (1 sigma), d = %.3f mm\n", c.refractive_index.value,
                c.refractive_index.sigma, c.thickness_mm.value);
  } else {
    std::printf("glass:       n = %.5f (fixed), d = %.3f mm\n", c.refractive_index.value,
                c.thickness_mm.value);
  }
  std::printf("%-10s %-6s %9s %28s %22s\n", "camera", "side", "RMS px", "t [mm] (from master)",
              "1 sigma t [mm]");
  for (const rigcal::CameraCalibration& cam : c.cameras) {
    std::printf("%-10s %-6s %9.4f %9.3f %9.3f %9.3f %7.4f %7.4f %7.4f\n", cam.name.c_str(),
                rigcal::to_string(cam.side), cam.residuals.rms_px, cam.t_mm(0), cam.t_mm(1), cam.t_mm(2),
                cam.sigma.t_mm(0), cam.sigma.t_mm(1), cam.sigma.t_mm(2));
  }
  if (c.validation_3d && c.validation_3d->all.lengths > 0) {
    const rigcal::Validation3dFigures& a = c.validation_3d->all;
    std::printf(
        "3D test:     %zu camera pairs, %d lengths: length error RMS %.4f mm (max %.4f, predicted %.4f), "
        "shape error RMS %.4f mm (predicted %.4f)\n",
        c.validation_3d->pairs.size(), a.lengths, a.length_error_mm.rms, a.length_error_mm.max,
        a.length_error_mm.predicted_rms, a.shape_error_mm.rms, a.shape_error_mm.predicted_rms);
  }
  if (r.validation) print_validation(r);
  if (r.comparison) print_comparison(r, compare_path);
  for (const std::string& w : r.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"rigcal-run: calibrate a captured session (joint refractive bundle adjustment)"};
  app.set_version_flag("--version", std::string("rigcal-run ") + rigcal::kVersion);
  rigcal::PipelineOptions options;
  bool json = false;
  std::string truth_path;
  app.add_option("session", options.session_dir, "Session directory (session.yaml, sets/)")->required();
  app.add_option("--config", options.rig_path, "Rig file to use instead of the one recorded in session.yaml");
  app.add_option("--intrinsics", options.intrinsics_path,
                 "calibration.yaml whose K and dist to use, fixed, instead of estimating the intrinsics");
  app.add_option("--corners", options.corners_path,
                 "mrcal corners.vnl to take the detections from instead of detecting (rows name images by "
                 "their path relative to the session, ids in the board frame; docs/detection.md)");
  app.add_flag(
      "--two-stage", options.two_stage,
      "Zhang per camera on its intrinsic sets, then the global solve with those intrinsics fixed "
      "(the paper's method), instead of the joint solve over all views (rig file: calibration.method)");
  app.add_option(
      "--sets", options.sets,
      "Calibrate from these global sets only, e.g. 11-20 or 1-9,12 (after a camera moved: the sets "
      "of one of its positions); intrinsic sets are all used");
  app.add_option("--out", options.out_dir, "Output directory (default SESSION/calibration)");
  app.add_flag("--force", options.force, "Overwrite an earlier result in the output directory");
  app.add_flag("--json", json, "Print the summary as JSON");
  app.add_option("--threads", options.threads, "Worker threads for detection (default: all cores)");
  app.add_option("--solver-threads", options.solver_threads,
                 "Threads of the rig solve (default 1: the result is bit-reproducible; with more the last "
                 "digits can differ between runs)")
      ->check(CLI::Range(1, 1024));
  app.add_option(
         "--validate", options.validate_folds,
         "Validate on data the fit never saw: fit K more times, each without one of K folds of the sets, "
         "and report held-out against in-sample RMS and the pose spread against the 1 sigma")
      ->check(CLI::Range(2, 1000));
  app.add_option(
         "--compare", options.compare_path,
         "A calibration.yaml of the same rig (e.g. from another session): print and report every camera's "
         "pose difference with its 1 sigma from both files")
      ->check(CLI::ExistingFile);
  app.add_option("--truth", truth_path, "A truth.yaml (rigcal-sim render) to print the result beside");
  bool no_report = false, no_exports = false;
  app.add_flag("--no-report", no_report, "Skip the HTML report");
  app.add_flag("--no-exports", no_exports, "Skip the OpenCV, Kalibr and mrcal exports");
  CLI11_PARSE(app, argc, argv);
  options.write_report = !no_report;
  options.write_exports = !no_exports;

  const bool tty = ::isatty(STDERR_FILENO);
  if (tty) {
    options.progress = [](const rigcal::PipelineProgress& p) {
      std::fprintf(stderr, "\r\033[K%-10s %d/%d %s", p.stage.c_str(), p.done, p.total, p.message.c_str());
      std::fflush(stderr);
    };
  }
  rigcal::PipelineResult result;
  try {
    result = rigcal::run_calibration_pipeline(options);
  } catch (const rigcal::PipelineError& e) {
    if (tty) std::fprintf(stderr, "\n");
    std::fprintf(stderr, "rigcal-run: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    if (tty) std::fprintf(stderr, "\n");
    std::fprintf(stderr, "rigcal-run: %s\n", e.what());
    return 2;
  }
  if (tty) std::fprintf(stderr, "\n");
  if (json) {
    std::cout << to_json(result).dump(2) << "\n";
  } else {
    print_summary(result, options.compare_path);
  }
  if (!truth_path.empty()) {
    try {
      const rigcal::CalibrationComparison cmp =
          rigcal::compare_calibrations(result.calibration, rigcal::load_calibration(truth_path));
      std::printf("\nbeside the truth (%s):\n%s", truth_path.c_str(), rigcal::comparison_table(cmp).c_str());
    } catch (const std::exception& e) {
      std::fprintf(stderr, "rigcal-run: --truth %s: %s\n", truth_path.c_str(), e.what());
      return 2;
    }
  }
  if (!result.quality_ok) {
    std::fprintf(stderr, "rigcal-run: quality gate failed: %s\n", result.quality_reason.c_str());
    return 3;
  }
  return 0;
}
