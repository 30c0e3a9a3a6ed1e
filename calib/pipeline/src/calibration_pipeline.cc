#include "rigcal/calib/pipeline/calibration_pipeline.h"

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <map>
#include <mutex>
#include <set>
#include <sstream>

#include "rigcal/calib/formats/atomic_file.h"
#include "rigcal/calib/detect/board_detector.h"
#include "rigcal/calib/detect/corner_cache.h"
#include "rigcal/calib/pipeline/exports.h"
#include "rigcal/calib/formats/format_error.h"
#include "rigcal/calib/formats/sha256.h"
#include "rigcal/calib/solve/intrinsics_initialization.h"
#include "rigcal/calib/pipeline/report.h"
#include "rigcal/calib/solve/rig_calibration.h"
#include "rigcal/calib/solve/rig_solve_setup.h"
#include "rigcal/calib/formats/session.h"
#include "rigcal/calib/detect/session_detections.h"
#include "rigcal/calib/solve/zhang_calibration.h"

namespace rigcal {

namespace {

namespace fs = std::filesystem;

// Fewer views than this leave Zhang's closed form under-determined (with skew fixed, 2 suffice in
// theory; 3 is the least that also gives a residual to judge by).
constexpr int kMinIntrinsicViews = 3;

class Progress {
 public:
  explicit Progress(const std::function<void(const PipelineProgress&)>& sink) : sink_(sink) {}
  void operator()(const std::string& stage, int done, int total, const std::string& message = "") {
    if (!sink_) return;
    std::lock_guard<std::mutex> lock(mutex_);
    sink_(PipelineProgress{stage, done, total, message});
  }

 private:
  const std::function<void(const PipelineProgress&)>& sink_;
  std::mutex mutex_;
};

// The detections of every frame, from the detector (through the corner cache beside the result)
// or, with --corners, from a corners.vnl: the one step between reading the session and calibrating.
std::vector<SessionFrame> session_detections(const PipelineOptions& options, const RigConfig& rig,
                                             const fs::path& out_dir, Progress& progress,
                                             std::vector<std::string>* warnings) {
  std::vector<SessionFrame> frames;
  try {
    frames = list_session_frames(options.session_dir, rig, warnings);
    const bool any_global =
        std::any_of(frames.begin(), frames.end(), [](const SessionFrame& f) { return f.kind == SetKind::kGlobal; });
    const std::string ambiguous = board_orientation_problem(rig.board.cols, rig.board.rows);
    if (any_global && !ambiguous.empty()) {
      throw PipelineError("rig file board.inner_corners " + std::to_string(rig.board.cols) + "x" +
                          std::to_string(rig.board.rows) + ": " + ambiguous);
    }
    fs::create_directories(out_dir);
    if (!options.corners_path.empty()) {
      progress("detect", 0, 1, "reading " + options.corners_path);
      read_session_corners(&frames, options.session_dir, rig, options.corners_path);
      progress("detect", 1, 1);
      return frames;
    }
  } catch (const FormatError& e) {
    throw PipelineError(e.what());
  }
  const CornerCache cache((out_dir / "corner-cache").string());
  progress("detect", 0, static_cast<int>(frames.size()));
  detect_session_frames(&frames, rig, &cache, [&](int done, int total) { progress("detect", done, total); });
  return frames;
}

std::vector<CameraIntrinsics> intrinsics_from_file(const std::string& path, const RigConfig& rig,
                                                   std::vector<CameraSigma>* sigma, std::vector<double>* rms) {
  CalibrationResult given;
  try {
    given = load_calibration(path);
  } catch (const FormatError& e) {
    throw PipelineError(e.what());
  }
  std::vector<CameraIntrinsics> out;
  for (size_t k = 0; k < rig.cameras.size(); ++k) {
    const CameraConfig& cam = rig.cameras[k];
    const CameraCalibration* found = nullptr;
    for (const CameraCalibration& c : given.cameras) {
      if (c.name == cam.name) found = &c;
    }
    if (!found) throw PipelineError(path + ": no intrinsics for camera " + cam.name);
    if (found->width != cam.width || found->height != cam.height) {
      throw PipelineError(path + ": camera " + cam.name + " has image size " + std::to_string(found->width) + "x" +
                          std::to_string(found->height) + ", the rig file says " + std::to_string(cam.width) +
                          "x" + std::to_string(cam.height));
    }
    out.push_back(CameraIntrinsics::from_K_dist(found->K, found->dist, found->width, found->height));
    (*sigma)[k].intrinsics = found->sigma.intrinsics;
    (*rms)[k] = found->intrinsic_rms_px;
  }
  return out;
}

std::vector<CameraIntrinsics> intrinsics_from_sets(const std::vector<SessionFrame>& jobs, const RigConfig& rig,
                                                   const RigBoard& board, std::vector<CameraSigma>* sigma,
                                                   std::vector<Eigen::MatrixXd>* covariance, std::vector<double>* rms,
                                                   std::vector<std::vector<Eigen::Vector2d>>* corners,
                                                   Progress& progress) {
  const size_t num_cameras = rig.cameras.size();
  std::vector<std::vector<PlanarView>> views(num_cameras);
  for (const SessionFrame& job : jobs) {
    if (job.kind != SetKind::kIntrinsic || !job.detection.found) continue;
    PlanarView view;
    for (int id = 0; id < board.num_corners(); ++id) {
      view.board.push_back(board.corner(id));
      const cv::Point2f& p = job.detection.corners[id];
      view.pixels.emplace_back(p.x, p.y);
      (*corners)[job.camera].emplace_back(p.x, p.y);
    }
    views[job.camera].push_back(std::move(view));
  }
  for (size_t k = 0; k < num_cameras; ++k) {
    if (static_cast<int>(views[k].size()) < kMinIntrinsicViews) {
      throw PipelineError("camera " + rig.cameras[k].name + ": " + std::to_string(views[k].size()) +
                          " intrinsic sets with the whole board detected, at least " +
                          std::to_string(kMinIntrinsicViews) + " needed (capture more, or pass --intrinsics)");
    }
  }
  // Cameras are independent: calibrated in parallel, errors collected and reported in camera order.
  std::vector<CameraIntrinsics> out(num_cameras);
  std::vector<std::string> errors(num_cameras);
  std::atomic<int> done{0};
  tbb::parallel_for(size_t{0}, num_cameras, [&](size_t k) {
    const CameraConfig& cam = rig.cameras[k];
    ZhangOptions options;
    options.camera = cam.name;
    options.lens.fix_aspect = rig.calibration.fix_aspect_ratio;
    options.lens.fix_k3 = rig.calibration.fix_k3;
    options.lens.fix_tangential = rig.calibration.fix_tangential;
    try {
      const ZhangResult z = calibrate_zhang(views[k], cam.width, cam.height, options);
      out[k] = z.intrinsics;
      (*sigma)[k].intrinsics = z.sigma;
      (*covariance)[k] = z.covariance;
      (*rms)[k] = z.rms_px;
    } catch (const std::exception& e) {
      errors[k] = "camera " + cam.name + ": intrinsic calibration failed: " + e.what();
    }
    progress("intrinsics", ++done, static_cast<int>(num_cameras), cam.name);
  });
  for (const std::string& e : errors) {
    if (!e.empty()) throw PipelineError(e);
  }
  return out;
}

// The joint problem's direct views: every intrinsic set's whole-board detection, as an
// observation of the intrinsic set (its own board pose relative to the camera).
std::vector<RigObservation> intrinsic_observations(const std::vector<SessionFrame>& jobs, const RigBoard& board,
                                                   std::vector<std::vector<Eigen::Vector2d>>* corners) {
  std::vector<RigObservation> out;
  for (const SessionFrame& job : jobs) {
    if (job.kind != SetKind::kIntrinsic || !job.detection.found) continue;
    RigObservation obs;
    obs.set = job.set_id;
    obs.camera = job.camera;
    for (int id = 0; id < board.num_corners(); ++id) {
      const cv::Point2f& p = job.detection.corners[id];
      obs.ids.push_back(id);
      obs.pixels.emplace_back(p.x, p.y);
      (*corners)[job.camera].emplace_back(p.x, p.y);
    }
    out.push_back(std::move(obs));
  }
  return out;
}

std::string quality_problem(const CalibrationResult& result, const RigConfig& rig) {
  std::ostringstream why;
  if (static_cast<int>(result.sets.size()) < rig.quality.min_global_sets) {
    why << result.sets.size() << " global sets solved, the rig file's quality.min_global_sets is "
        << rig.quality.min_global_sets;
  } else if (result.residuals.rms_px > rig.quality.max_rms_px) {
    why << "overall RMS " << result.residuals.rms_px << " px exceeds quality.max_rms_px " << rig.quality.max_rms_px;
  } else {
    for (const CameraCalibration& c : result.cameras) {
      if (c.residuals.rms_px > rig.quality.max_rms_px) {
        why << "camera " << c.name << " RMS " << c.residuals.rms_px << " px exceeds quality.max_rms_px "
            << rig.quality.max_rms_px;
        break;
      }
    }
  }
  return why.str();
}

}  // namespace

PipelineResult run_calibration_pipeline(const PipelineOptions& options) {
  Progress progress(options.progress);
  PipelineResult out;
  const fs::path session(options.session_dir);
  if (!fs::is_directory(session)) throw PipelineError(options.session_dir + ": no such session directory");
  const fs::path session_yaml = session / "session.yaml";
  if (!fs::exists(session_yaml)) {
    throw PipelineError(options.session_dir + ": not a session (no session.yaml)");
  }

  RigConfig rig;
  std::string session_yaml_text;
  try {
    session_yaml_text = read_file(session_yaml.string());
    rig = options.rig_path.empty() ? load_session_info(options.session_dir).rig : load_rig_config(options.rig_path);
  } catch (const FormatError& e) {
    throw PipelineError(e.what());
  } catch (const std::system_error& e) {
    throw PipelineError(e.what());
  }

  // The file to compare with is read first, so that a bad one fails before any work.
  std::optional<CalibrationResult> other;
  if (!options.compare_path.empty()) {
    try {
      other = load_calibration(options.compare_path);
    } catch (const FormatError& e) {
      throw PipelineError(std::string("--compare: ") + e.what());
    }
    for (const CameraConfig& cam : rig.cameras) {
      const bool found = std::any_of(other->cameras.begin(), other->cameras.end(),
                                     [&](const CameraCalibration& c) { return c.name == cam.name; });
      if (!found) throw PipelineError("--compare " + options.compare_path + ": no camera " + cam.name);
    }
    if (other->master != rig.master) {
      throw PipelineError("--compare " + options.compare_path + ": its master is " + other->master + ", the rig's " +
                          rig.master);
    }
  }

  const fs::path out_dir = options.out_dir.empty() ? session / "calibration" : fs::path(options.out_dir);
  const fs::path calibration_path = out_dir / "calibration.yaml";
  if (fs::exists(calibration_path) && !options.force) {
    throw PipelineError(calibration_path.string() + " exists: an earlier result is never overwritten without --force");
  }

  const RigBoard board = rig_board(rig);

  const int threads = options.threads > 0 ? options.threads : tbb::this_task_arena::max_concurrency();
  tbb::task_arena arena(threads);
  std::vector<SessionFrame> jobs;
  arena.execute([&] { jobs = session_detections(options, rig, out_dir, progress, &out.warnings); });
  std::vector<int> found_per_camera(rig.cameras.size(), 0);
  for (const SessionFrame& job : jobs) {
    if (!job.readable) {
      out.warnings.push_back(job.path + ": unreadable image skipped (" + job.detection.reason + ")");
    } else if (!job.detection.found) {
      out.warnings.push_back(job.path + ": no board used (" + job.detection.reason + ")");
    } else {
      ++found_per_camera[job.camera];
    }
  }
  for (size_t k = 0; k < rig.cameras.size(); ++k) {
    if (found_per_camera[k] == 0) {
      throw PipelineError("camera " + rig.cameras[k].name + ": no " + std::to_string(board.cols) + "x" +
                          std::to_string(board.rows) + " board found in any of its images; is board.inner_corners "
                          "in the rig file the board that was captured?");
    }
  }

  // The global problem; the intrinsics step fills in each camera's intrinsics (fixed, or the
  // joint problem's start).
  RigProblem problem = rig_problem_frame(rig);
  for (const SessionFrame& job : jobs) {
    if (job.kind != SetKind::kGlobal || !job.detection.found) continue;
    RigObservation obs;
    obs.set = job.set_id;
    obs.camera = job.camera;
    for (int id = 0; id < board.num_corners(); ++id) {
      obs.ids.push_back(id);
      obs.pixels.emplace_back(job.detection.corners[id].x, job.detection.corners[id].y);
    }
    problem.observations.push_back(std::move(obs));
  }
  sort_observations(&problem);

  // Intrinsics: the joint problem's start (the default), Zhang per camera (two-stage), or a file.
  const bool joint = options.intrinsics_path.empty() && !options.two_stage &&
                     rig.calibration.method == CalibrationMethod::kJoint;
  if (options.validate_folds > 0 && !joint && options.intrinsics_path.empty()) {
    throw PipelineError("--validate compares the folds' spread with the 1 sigma, and the two-stage 1 sigma carries "
                        "Zhang's uncertainty of the intrinsic sets, which the folds do not resample: validate the "
                        "joint solve (without --two-stage) or fixed --intrinsics");
  }
  std::vector<CameraSigma> sigma(rig.cameras.size());
  // Zhang's full covariance, carried into the global 1 sigma. A calibration.yaml given with
  // --intrinsics holds only the 1 sigma, not the correlations, so its intrinsics are taken as exact.
  std::vector<Eigen::MatrixXd> intrinsics_covariance;
  std::vector<double> intrinsic_rms(rig.cameras.size(), 0);
  std::vector<std::vector<Eigen::Vector2d>> intrinsic_corners(rig.cameras.size());
  std::vector<CameraIntrinsics> intrinsics;
  if (joint) {
    problem.intrinsic_observations = intrinsic_observations(jobs, board, &intrinsic_corners);
    sort_observations(&problem);
    const IntrinsicsInitOptions init = rig_intrinsics_init_options(rig);
    progress("intrinsics", 0, static_cast<int>(rig.cameras.size()));
    std::vector<CameraIntrinsicsStart> starts;
    try {
      starts = initialize_intrinsics(problem, init);
    } catch (const CalibrationInputError& e) {
      throw PipelineError(e.what());
    }
    for (const CameraIntrinsicsStart& s : starts) {
      intrinsics.push_back(s.intrinsics);
      // Zhang on intrinsic sets (with or without global views) is the usual start; say the others.
      if (s.how != IntrinsicsStart::kZhangDirect || s.intrinsic_views == 0) {
        out.warnings.push_back(s.note);
      }
    }
    progress("intrinsics", static_cast<int>(rig.cameras.size()), static_cast<int>(rig.cameras.size()));
  } else if (options.intrinsics_path.empty()) {
    intrinsics_covariance.resize(rig.cameras.size());
    arena.execute([&] {
      intrinsics = intrinsics_from_sets(jobs, rig, board, &sigma, &intrinsics_covariance, &intrinsic_rms,
                                        &intrinsic_corners, progress);
    });
  } else {
    intrinsics = intrinsics_from_file(options.intrinsics_path, rig, &sigma, &intrinsic_rms);
  }
  for (size_t k = 0; k < rig.cameras.size(); ++k) problem.cameras[k].intrinsics = intrinsics[k];

  RigSolveOptions solve =
      rig_solve_options(rig, joint || (rig.calibration.refine_intrinsics && options.intrinsics_path.empty()));
  solve.num_threads = threads;
  solve.intrinsics_covariance = intrinsics_covariance;
  solve.progress = [&](const SolveProgress& p) {
    std::ostringstream msg;
    msg << "round " << p.round << " iteration " << p.iteration << " rms " << p.rms_px << " px";
    progress("solve", p.iteration, solve.max_iterations, msg.str());
    return true;
  };
  progress("initialise", 0, 1);
  RigSolution solution;
  try {
    solution = calibrate_rig(problem, solve);
  } catch (const RigCalibrationError& e) {
    throw PipelineError(std::string("global calibration: ") + e.what());
  }
  for (const std::string& w : solution.warnings) out.warnings.push_back(w);
  if (options.validate_folds > 0) {
    RigSolveOptions fold = solve;
    fold.progress = nullptr;
    try {
      out.validation = cross_validate(problem, fold, solution, options.validate_folds, [&](int done, int total) {
        progress("validate", done, total);
      });
    } catch (const RigCalibrationError& e) {
      throw PipelineError(std::string("--validate: ") + e.what());
    }
  }

  // The result in the calibration.yaml shape.
  CalibrationResult& cal = out.calibration;
  cal.master = rig.master;
  cal.thickness_mm = solution.thickness_mm;
  cal.refractive_index = solution.index;
  for (size_t k = 0; k < rig.cameras.size(); ++k) {
    CameraCalibration c;
    c.name = rig.cameras[k].name;
    c.side = rig.cameras[k].side;
    c.width = rig.cameras[k].width;
    c.height = rig.cameras[k].height;
    const CameraIntrinsics& in = solution.state.intrinsics.empty() ? intrinsics[k] : solution.state.intrinsics[k];
    c.K = in.K();
    c.dist = in.dist();
    c.R = solution.state.camera_from_master[k].R;
    c.t_mm = solution.state.camera_from_master[k].t;
    c.sigma = solution.camera_sigma[k];
    if (!solve.refine_intrinsics) c.sigma.intrinsics = sigma[k].intrinsics;
    c.residuals = solution.per_camera[k];
    // Joint: the RMS over the camera's intrinsic-set corners at the solution (0 without any).
    c.intrinsic_rms_px = joint ? (solution.per_camera_intrinsic.empty() ? 0.0 : solution.per_camera_intrinsic[k].rms_px)
                               : intrinsic_rms[k];
    cal.cameras.push_back(c);
  }
  cal.residuals = solution.overall;
  for (size_t s = 0; s < solution.state.set_ids.size(); ++s) {
    SetResult r;
    r.id = solution.state.set_ids[s];
    r.board_R = solution.state.master_from_board[s].R;
    r.board_t_mm = solution.state.master_from_board[s].t;
    r.rms_px = solution.per_set[s].rms_px;
    r.count = solution.per_set[s].count;
    cal.sets.push_back(r);
  }
  cal.correlations = solution.correlations;
  cal.inputs.session = fs::absolute(session).lexically_normal().string();
  cal.inputs.set_ids = solution.state.set_ids;
  cal.inputs.session_yaml_sha256 = sha256_hex(session_yaml_text);
  cal.inputs.rigcal_version = rigcal_version();
  if (!options.intrinsics_path.empty()) {
    cal.inputs.intrinsics_file = fs::absolute(options.intrinsics_path).lexically_normal().string();
  }
  if (!options.corners_path.empty()) {
    cal.inputs.corners_file = fs::absolute(options.corners_path).lexically_normal().string();
  }

  if (other) out.comparison = calibration_difference(cal, *other);

  out.quality_reason = quality_problem(cal, rig);
  out.quality_ok = out.quality_reason.empty();

  // solution.residuals is parallel to problem.observations.
  for (size_t i = 0; i < solution.residuals.size(); ++i) {
    const ObservationResiduals& o = solution.residuals[i];
    for (size_t k = 0; k < o.ids.size(); ++k) {
      ResidualSample s;
      s.set_id = o.set;
      s.camera = o.camera;
      s.corner = o.ids[k];
      s.pixel = problem.observations[i].pixels[k];
      s.before = o.before[k];
      s.after = o.after[k];
      s.outlier = o.outlier[k];
      out.residuals.push_back(s);
    }
  }

  progress("report", 0, 1);
  save_calibration(calibration_path.string(), cal);
  out.calibration_path = calibration_path.string();
  if (options.write_report) {
    ReportInput report;
    report.calibration = cal;
    report.board_cols = board.cols;
    report.board_rows = board.rows;
    report.square_mm = board.square_mm;
    report.warnings = out.warnings;
    report.intrinsic_corners = intrinsic_corners;
    report.quality_verdict = out.quality_ok ? "passed" : "failed: " + out.quality_reason;
    report.sigma_includes_intrinsics = solve.refine_intrinsics || solution.covariance.includes_intrinsics;
    report.samples = out.residuals;
    report.validation = out.validation;
    report.comparison = out.comparison;
    report.comparison_path = options.compare_path;
    out.report_path = write_report(report, (out_dir / "report").string());
  }
  if (options.write_exports) {
    out.export_paths = write_exports(cal, (out_dir / "exports").string(), &out.warnings);
  }
  progress("report", 1, 1);
  return out;
}

}  // namespace rigcal
