#include "rigcal/calib/pipeline/calibration_pipeline.h"

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <filesystem>
#include <mutex>
#include <sstream>

#include "rigcal/calib/detect/board_detector.h"
#include "rigcal/calib/detect/board_size_count.h"
#include "rigcal/calib/detect/corner_cache.h"
#include "rigcal/calib/detect/session_detections.h"
#include "rigcal/calib/formats/atomic_file.h"
#include "rigcal/calib/formats/format_error.h"
#include "rigcal/calib/formats/session.h"
#include "rigcal/calib/formats/sha256.h"
#include "rigcal/calib/pipeline/camera_matching.h"
#include "rigcal/calib/pipeline/exports.h"
#include "rigcal/calib/pipeline/measurement_from_solution.h"
#include "rigcal/calib/pipeline/report.h"
#include "rigcal/calib/solve/intrinsics_initialization.h"
#include "rigcal/calib/solve/quality_gate.h"
#include "rigcal/calib/solve/rig_calibration.h"
#include "rigcal/calib/solve/rig_solve_setup.h"
#include "rigcal/calib/solve/zhang_calibration.h"

namespace rigcal {

namespace {

namespace fs = std::filesystem;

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

// What the run reads before any work: the session, its rig, the calibration to compare with, and
// where the result goes.
struct PipelineInputs {
  fs::path session;
  std::string session_yaml_text;  // hashed into calibration.yaml's inputs
  RigConfig rig;
  std::optional<CalibrationResult> other;  // --compare
  fs::path out_dir;
  fs::path calibration_path;
};

// How each camera's intrinsics are found: the joint problem's start (the default), Zhang per
// camera on its intrinsic sets (two-stage), or fixed at a given calibration.yaml's.
enum class IntrinsicsSource { kJoint, kZhang, kFile };

// The intrinsics step's result: each camera's intrinsics (fixed, or the joint problem's start)
// with what calibration.yaml and the report say about them.
struct IntrinsicsEstimate {
  std::vector<CameraIntrinsics> intrinsics;
  std::vector<CameraSigma> sigma;  // their 1 sigma (Zhang's, or the file's)
  // Zhang's full covariance, carried into the global 1 sigma. A calibration.yaml given with
  // --intrinsics holds only the 1 sigma, not the correlations, so its intrinsics are taken as exact.
  std::vector<Eigen::MatrixXd> covariance;
  std::vector<double> rms_px;
  // Per camera: the corners of its intrinsic sets (the report's coverage).
  std::vector<std::vector<Eigen::Vector2d>> corners;
};

std::optional<CalibrationResult> load_comparison(const std::string& path, const RigConfig& rig) {
  if (path.empty()) return std::nullopt;
  CalibrationResult other;
  try {
    other = load_calibration(path);
  } catch (const FormatError& e) {
    throw PipelineError(std::string("--compare: ") + e.what());
  }
  for (const CameraConfig& cam : rig.cameras) {
    if (!find_camera(other, cam.name)) throw PipelineError("--compare " + path + ": no camera " + cam.name);
  }
  if (other.master != rig.master) {
    throw PipelineError("--compare " + path + ": its master is " + other.master + ", the rig's " +
                        rig.master);
  }
  return other;
}

// The session and its rig, the file to compare with (read first, so that a bad one fails before
// any work) and the output directory, which must not hold an earlier result unless forced.
PipelineInputs load_inputs(const PipelineOptions& options) {
  PipelineInputs in;
  in.session = fs::path(options.session_dir);
  if (!fs::is_directory(in.session)) throw PipelineError(options.session_dir + ": no such session directory");
  const fs::path session_yaml = in.session / "session.yaml";
  if (!fs::exists(session_yaml)) {
    throw PipelineError(options.session_dir + ": not a session (no session.yaml)");
  }
  try {
    in.session_yaml_text = read_file(session_yaml.string());
    in.rig = options.rig_path.empty() ? load_session_info(options.session_dir).rig
                                      : load_rig_config(options.rig_path);
  } catch (const FormatError& e) {
    throw PipelineError(e.what());
  } catch (const std::system_error& e) {
    throw PipelineError(e.what());
  }
  in.other = load_comparison(options.compare_path, in.rig);
  in.out_dir = options.out_dir.empty() ? in.session / "calibration" : fs::path(options.out_dir);
  in.calibration_path = in.out_dir / "calibration.yaml";
  if (fs::exists(in.calibration_path) && !options.force) {
    throw PipelineError(in.calibration_path.string() +
                        " exists: an earlier result is never overwritten without --force");
  }
  return in;
}

// The board sizes the readable images of some frames show (board_size_count.h), most frequent
// first: a count is a sub-grid at worst, so two images that agree are believed.
std::vector<std::pair<int, cv::Size>> counted_sizes(const std::vector<SessionFrame>& frames) {
  std::vector<std::pair<int, cv::Size>> counts;
  for (const SessionFrame& f : frames) {
    if (!f.readable) continue;
    const LoadedImage image = load_image(f.path);
    if (!image.error.empty() || image.image.empty()) continue;
    const std::optional<cv::Size> seen = count_board_corners(to_gray8(image.image, f.bayer_pattern));
    if (!seen) continue;
    auto it = std::find_if(counts.begin(), counts.end(), [&](const auto& c) { return c.second == *seen; });
    if (it == counts.end()) {
      counts.emplace_back(1, *seen);
    } else {
      ++it->first;
    }
  }
  std::sort(counts.begin(), counts.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  return counts;
}

// When no camera of the first sets found the rig file's board: bad input, said at once, when two of
// their images agree on the size of the board they show and it is another. Otherwise (a first set
// that is merely blurred or empty) the session is detected on, and a camera without any board is
// named at the end (check_detections).
void check_first_sets(const std::vector<SessionFrame>& detected, const RigConfig& rig) {
  if (std::any_of(detected.begin(), detected.end(), [](const SessionFrame& f) { return f.detection.found; }))
    return;
  const std::string wanted = std::to_string(rig.board.cols) + "x" + std::to_string(rig.board.rows);
  const std::vector<std::pair<int, cv::Size>> counts = counted_sizes(detected);
  const cv::Size rig_size(std::max(rig.board.cols, rig.board.rows), std::min(rig.board.cols, rig.board.rows));
  const bool agreed = !counts.empty() && (counts[0].first >= 2 || detected.size() == 1);
  if (agreed && counts[0].second != rig_size) {
    throw PipelineError(detected.front().path + " and the other images of its set: the images show a " +
                        std::to_string(counts[0].second.width) + "x" +
                        std::to_string(counts[0].second.height) +
                        " board (inner corners); the rig file's board.inner_corners says " + wanted);
  }
}

// The detections of every frame, from the detector (through the corner cache beside the result)
// or, with --corners, from a corners.vnl: the one step between reading the session and calibrating.
std::vector<SessionFrame> detect(const PipelineOptions& options, const RigConfig& rig,
                                 const fs::path& out_dir, Progress& progress,
                                 std::vector<std::string>* warnings) {
  std::vector<SessionFrame> frames;
  try {
    frames = list_session_frames(options.session_dir, rig, warnings);
    const bool any_global = std::any_of(frames.begin(), frames.end(),
                                        [](const SessionFrame& f) { return f.kind == SetKind::kGlobal; });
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
  const int total = static_cast<int>(frames.size());
  progress("detect", 0, total);
  // The first global sets first (the first sets when there is none), one at a time: a rig file
  // that names another board is said after their images, not after the whole session's.
  std::vector<int> first_sets;
  for (const bool global_only : {true, false}) {
    for (const SessionFrame& f : frames) {
      if (first_sets.size() == 2) break;
      if ((f.kind == SetKind::kGlobal || !global_only) &&
          std::find(first_sets.begin(), first_sets.end(), f.set_id) == first_sets.end())
        first_sets.push_back(f.set_id);
    }
    if (!first_sets.empty()) break;
  }
  std::vector<SessionFrame> early, rest;
  int done = 0;
  for (std::size_t k = 0; k < first_sets.size(); ++k) {
    std::vector<SessionFrame> set;
    for (const SessionFrame& f : frames) {
      if (f.set_id == first_sets[k]) set.push_back(f);
    }
    detect_session_frames(&set, rig, &cache, [&](int n, int) { progress("detect", done + n, total); });
    done += static_cast<int>(set.size());
    early.insert(early.end(), set.begin(), set.end());
    check_first_sets(early, rig);
    if (std::any_of(set.begin(), set.end(), [](const SessionFrame& f) { return f.detection.found; })) break;
  }
  auto is_early = [&](const SessionFrame& f) {
    return std::any_of(early.begin(), early.end(), [&](const SessionFrame& e) { return e.path == f.path; });
  };
  for (const SessionFrame& f : frames) {
    if (!is_early(f)) rest.push_back(f);
  }
  detect_session_frames(&rest, rig, &cache, [&](int n, int) { progress("detect", done + n, total); });
  std::size_t a = 0, b = 0;
  for (SessionFrame& f : frames) f = is_early(f) ? early[a++] : rest[b++];
  return frames;
}

// A warning for every frame without a usable board; bad input when a camera has none at all
// (most likely the rig file names another board than the one captured).
void check_detections(const std::vector<SessionFrame>& frames, const RigConfig& rig, const RigBoard& board,
                      std::vector<std::string>* warnings) {
  std::vector<int> found_per_camera(rig.cameras.size(), 0);
  for (const SessionFrame& frame : frames) {
    if (!frame.readable) {
      warnings->push_back(frame.path + ": unreadable image skipped (" + frame.detection.reason + ")");
    } else if (!frame.detection.found) {
      warnings->push_back(frame.path + ": no board used (" + frame.detection.reason + ")");
    } else {
      ++found_per_camera[frame.camera];
    }
  }
  for (size_t k = 0; k < rig.cameras.size(); ++k) {
    if (found_per_camera[k] == 0) {
      throw PipelineError("camera " + rig.cameras[k].name + ": no " + std::to_string(board.cols) + "x" +
                          std::to_string(board.rows) +
                          " board found in any of its images; is board.inner_corners "
                          "in the rig file the board that was captured?");
    }
  }
}

// One observation of `frame`'s whole-board detection; its corners also go to *corners when given.
RigObservation whole_board_observation(const SessionFrame& frame, const RigBoard& board,
                                       std::vector<Eigen::Vector2d>* corners) {
  RigObservation obs;
  obs.set = frame.set_id;
  obs.camera = frame.camera;
  for (int id = 0; id < board.num_corners(); ++id) {
    const cv::Point2f& p = frame.detection.corners[id];
    obs.ids.push_back(id);
    obs.pixels.emplace_back(p.x, p.y);
    if (corners) corners->emplace_back(p.x, p.y);
  }
  return obs;
}

// The global problem: every global set's detections. The intrinsics step fills in each camera's
// intrinsics (fixed, or the joint problem's start).
bool selected(const std::vector<std::pair<int, int>>& ranges, int set) {
  if (ranges.empty()) return true;
  return std::any_of(ranges.begin(), ranges.end(),
                     [&](const auto& r) { return set >= r.first && set <= r.second; });
}

RigProblem build_global_problem(const RigConfig& rig, const RigBoard& board,
                                const std::vector<SessionFrame>& frames,
                                const std::vector<std::pair<int, int>>& sets) {
  RigProblem problem = rig_problem_frame(rig);
  for (const SessionFrame& frame : frames) {
    if (frame.kind != SetKind::kGlobal || !frame.detection.found || !selected(sets, frame.set_id)) continue;
    problem.observations.push_back(whole_board_observation(frame, board, nullptr));
  }
  sort_observations(&problem);
  return problem;
}

IntrinsicsSource intrinsics_source(const PipelineOptions& options, const RigConfig& rig) {
  if (!options.intrinsics_path.empty()) return IntrinsicsSource::kFile;
  if (options.two_stage || rig.calibration.method != CalibrationMethod::kJoint)
    return IntrinsicsSource::kZhang;
  return IntrinsicsSource::kJoint;
}

IntrinsicsEstimate empty_estimate(const RigConfig& rig) {
  IntrinsicsEstimate e;
  e.sigma.resize(rig.cameras.size());
  e.rms_px.assign(rig.cameras.size(), 0);
  e.corners.resize(rig.cameras.size());
  return e;
}

// The joint problem's start: its direct views are every intrinsic set's whole-board detection, as
// an observation of the intrinsic set (its own board pose relative to the camera); the start
// comes from intrinsics_initialization.h, whose unusual starts are warned about.
IntrinsicsEstimate start_joint_intrinsics(const RigConfig& rig, const RigBoard& board,
                                          const std::vector<SessionFrame>& frames, RigProblem* problem,
                                          Progress& progress, std::vector<std::string>* warnings) {
  IntrinsicsEstimate e = empty_estimate(rig);
  for (const SessionFrame& frame : frames) {
    if (frame.kind != SetKind::kIntrinsic || !frame.detection.found) continue;
    problem->intrinsic_observations.push_back(
        whole_board_observation(frame, board, &e.corners[frame.camera]));
  }
  sort_observations(problem);
  const IntrinsicsInitOptions init = rig_intrinsics_init_options(rig);
  progress("intrinsics", 0, static_cast<int>(rig.cameras.size()));
  std::vector<CameraIntrinsicsStart> starts;
  try {
    starts = initialize_intrinsics(*problem, init);
  } catch (const CalibrationInputError& e) {
    throw PipelineError(e.what());
  }
  for (const CameraIntrinsicsStart& s : starts) {
    e.intrinsics.push_back(s.intrinsics);
    // Zhang on intrinsic sets (with or without global views) is the usual start; say the others.
    if (s.how != IntrinsicsStart::kZhangDirect || s.intrinsic_views == 0) warnings->push_back(s.note);
  }
  progress("intrinsics", static_cast<int>(rig.cameras.size()), static_cast<int>(rig.cameras.size()));
  return e;
}

// Two-stage: Zhang per camera on its intrinsic sets with the whole board detected, at least the
// rig file's quality.min_intrinsic_sets of them.
IntrinsicsEstimate calibrate_intrinsics_zhang(const RigConfig& rig, const RigBoard& board,
                                              const std::vector<SessionFrame>& frames, Progress& progress) {
  IntrinsicsEstimate e = empty_estimate(rig);
  const size_t num_cameras = rig.cameras.size();
  e.covariance.resize(num_cameras);
  std::vector<std::vector<PlanarView>> views(num_cameras);
  for (const SessionFrame& frame : frames) {
    if (frame.kind != SetKind::kIntrinsic || !frame.detection.found) continue;
    PlanarView view;
    for (int id = 0; id < board.num_corners(); ++id) {
      view.board.push_back(board.corner(id));
      const cv::Point2f& p = frame.detection.corners[id];
      view.pixels.emplace_back(p.x, p.y);
      e.corners[frame.camera].emplace_back(p.x, p.y);
    }
    views[frame.camera].push_back(std::move(view));
  }
  const int min_sets = rig.quality.min_intrinsic_sets;
  for (size_t k = 0; k < num_cameras; ++k) {
    if (static_cast<int>(views[k].size()) < min_sets) {
      throw PipelineError(
          "camera " + rig.cameras[k].name + ": " + std::to_string(views[k].size()) +
          " intrinsic sets with the whole board detected, at least " + std::to_string(min_sets) +
          " needed (the rig file's quality.min_intrinsic_sets; capture more, or pass --intrinsics)");
    }
  }
  // Cameras are independent: calibrated in parallel, errors collected and reported in camera order.
  e.intrinsics.resize(num_cameras);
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
      e.intrinsics[k] = z.intrinsics;
      e.sigma[k].intrinsics = z.sigma;
      e.covariance[k] = z.covariance;
      e.rms_px[k] = z.rms_px;
    } catch (const std::exception& ex) {
      errors[k] = "camera " + cam.name + ": intrinsic calibration failed: " + ex.what();
    }
    progress("intrinsics", ++done, static_cast<int>(num_cameras), cam.name);
  });
  for (const std::string& error : errors) {
    if (!error.empty()) throw PipelineError(error);
  }
  return e;
}

// --intrinsics: every camera's K and dist from the file, which must hold each camera of the rig
// at the rig's image size.
IntrinsicsEstimate intrinsics_from_file(const std::string& path, const RigConfig& rig) {
  IntrinsicsEstimate e = empty_estimate(rig);
  CalibrationResult given;
  try {
    given = load_calibration(path);
  } catch (const FormatError& ex) {
    throw PipelineError(ex.what());
  }
  for (size_t k = 0; k < rig.cameras.size(); ++k) {
    const CameraConfig& cam = rig.cameras[k];
    const CameraCalibration* found = find_camera(given, cam.name);
    if (!found) throw PipelineError(path + ": no intrinsics for camera " + cam.name);
    if (found->width != cam.width || found->height != cam.height) {
      throw PipelineError(path + ": camera " + cam.name + " has image size " + std::to_string(found->width) +
                          "x" + std::to_string(found->height) + ", the rig file says " +
                          std::to_string(cam.width) + "x" + std::to_string(cam.height));
    }
    e.intrinsics.push_back(CameraIntrinsics::from_K_dist(found->K, found->dist, found->width, found->height));
    e.sigma[k].intrinsics = found->sigma.intrinsics;
    e.rms_px[k] = found->intrinsic_rms_px;
  }
  return e;
}

// Each camera's intrinsics the way `source` says, set into the problem.
IntrinsicsEstimate calibrate_intrinsics(IntrinsicsSource source, const PipelineOptions& options,
                                        const RigConfig& rig, const RigBoard& board,
                                        const std::vector<SessionFrame>& frames, tbb::task_arena& arena,
                                        RigProblem* problem, Progress& progress,
                                        std::vector<std::string>* warnings) {
  IntrinsicsEstimate e;
  switch (source) {
    case IntrinsicsSource::kJoint:
      e = start_joint_intrinsics(rig, board, frames, problem, progress, warnings);
      break;
    case IntrinsicsSource::kZhang:
      arena.execute([&] { e = calibrate_intrinsics_zhang(rig, board, frames, progress); });
      break;
    case IntrinsicsSource::kFile:
      e = intrinsics_from_file(options.intrinsics_path, rig);
      break;
  }
  for (size_t k = 0; k < rig.cameras.size(); ++k) problem->cameras[k].intrinsics = e.intrinsics[k];
  return e;
}

// The solve's options from the rig file; the intrinsics are refined in the joint problem, and in
// the two-stage one when calibration.refine_intrinsics asks for it.
RigSolveOptions solve_options(const RigConfig& rig, IntrinsicsSource source,
                              const IntrinsicsEstimate& intrinsics, int solver_threads, Progress& progress) {
  RigSolveOptions solve =
      rig_solve_options(rig, source == IntrinsicsSource::kJoint ||
                                 (rig.calibration.refine_intrinsics && source != IntrinsicsSource::kFile));
  solve.num_threads = solver_threads;
  solve.intrinsics_covariance = intrinsics.covariance;
  solve.progress = [&progress, max_iterations = solve.max_iterations](const SolveProgress& p) {
    std::ostringstream msg;
    msg << "round " << p.round << " iteration " << p.iteration << " rms " << p.rms_px << " px";
    progress("solve", p.iteration, max_iterations, msg.str());
    return true;
  };
  return solve;
}

RigSolution solve(const RigProblem& problem, const RigSolveOptions& options, Progress& progress,
                  std::vector<std::string>* warnings) {
  progress("initialise", 0, 1);
  RigSolution solution;
  try {
    solution = calibrate_rig(problem, options);
  } catch (const RigCalibrationError& e) {
    throw PipelineError(std::string("global calibration: ") + e.what());
  }
  for (const std::string& w : solution.warnings) warnings->push_back(w);
  return solution;
}

// --validate: the folds' fits against the full one (cross_validation.h).
CrossValidation validate(const RigProblem& problem, const RigSolveOptions& options,
                         const RigSolution& solution, int folds, Progress& progress) {
  RigSolveOptions fold = options;
  fold.progress = nullptr;
  try {
    return cross_validate(problem, fold, solution, folds,
                          [&](int done, int total) { progress("validate", done, total); });
  } catch (const RigCalibrationError& e) {
    throw PipelineError(std::string("--validate: ") + e.what());
  }
}

// The solution in the calibration.yaml shape, with the inputs it came from.
CalibrationResult calibration_result(const PipelineOptions& options, const PipelineInputs& in,
                                     IntrinsicsSource source, const IntrinsicsEstimate& intrinsics,
                                     const RigSolveOptions& solve, const RigSolution& solution) {
  const RigConfig& rig = in.rig;
  CalibrationResult cal;
  cal.master = rig.master;
  cal.thickness_mm = solution.thickness_mm;
  cal.refractive_index = solution.index;
  for (size_t k = 0; k < rig.cameras.size(); ++k) {
    CameraCalibration c;
    c.name = rig.cameras[k].name;
    c.side = rig.cameras[k].side;
    c.width = rig.cameras[k].width;
    c.height = rig.cameras[k].height;
    const CameraIntrinsics& in_k =
        solution.state.intrinsics.empty() ? intrinsics.intrinsics[k] : solution.state.intrinsics[k];
    c.K = in_k.K();
    c.dist = in_k.dist();
    c.R = solution.state.camera_from_master[k].R;
    c.t_mm = solution.state.camera_from_master[k].t;
    c.sigma = solution.camera_sigma[k];
    if (!solve.refine_intrinsics) c.sigma.intrinsics = intrinsics.sigma[k].intrinsics;
    c.residuals = solution.per_camera[k];
    // Joint: the RMS over the camera's intrinsic-set corners at the solution (0 without any).
    if (source == IntrinsicsSource::kJoint) {
      c.intrinsic_rms_px =
          solution.per_camera_intrinsic.empty() ? 0.0 : solution.per_camera_intrinsic[k].rms_px;
    } else {
      c.intrinsic_rms_px = intrinsics.rms_px[k];
    }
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
  for (const RejectedView& v : solution.rejected_views) {
    cal.rejected_views.push_back({v.set, rig.cameras[v.camera].name, v.intrinsic, v.rms_px, v.reason});
  }
  for (const CameraMove& m : solution.camera_moves) {
    cal.camera_moves.push_back(
        {rig.cameras[m.camera].name, m.last_set_before, m.first_set_after, m.translation_mm, m.rotation_deg});
  }
  cal.inputs.session = fs::absolute(in.session).lexically_normal().string();
  cal.inputs.set_ids = solution.state.set_ids;
  cal.inputs.session_yaml_sha256 = sha256_hex(in.session_yaml_text);
  cal.inputs.rigcal_version = rigcal_version();
  if (!options.intrinsics_path.empty()) {
    cal.inputs.intrinsics_file = fs::absolute(options.intrinsics_path).lexically_normal().string();
  }
  if (!options.corners_path.empty()) {
    cal.inputs.corners_file = fs::absolute(options.corners_path).lexically_normal().string();
  }
  return cal;
}

// The 3D acceptance test of the result (validation_3d.h) on the sets it was solved from.
Validation3dResult acceptance_test(CalibrationResult& cal, const RigBoard& board, const RigProblem& problem,
                                   const RigSolution& solution, Progress& progress,
                                   std::vector<std::string>* warnings) {
  progress("validate_3d", 0, 1);
  const MeasurementRig rig = measurement_rig(cal, "the solution");
  Validation3dResult result =
      validate_3d(rig, BoardGrid{board.cols, board.rows, board.square_mm}, board_sets(problem, solution));
  if (result.failed_points > 0) {
    warnings->push_back("3D acceptance test: " + std::to_string(result.failed_points) +
                        " corners would not triangulate and are left out");
  }
  cal.validation_3d = result.figures;
  progress("validate_3d", 1, 1);
  return result;
}

// With --validate: the same test on each fold's sets, measured with the rig fitted without them.
void held_out_acceptance_test(CalibrationResult& cal, const RigBoard& board, const RigProblem& problem,
                              const RigSolution& solution, const CrossValidation& validation,
                              Validation3dResult* result) {
  const HeldOutSets held_out = held_out_sets(cal, problem, solution, validation);
  if (held_out.rigs.empty()) return;
  const Validation3dResult v =
      validate_3d(*held_out.rigs.front(), BoardGrid{board.cols, board.rows, board.square_mm}, held_out.sets);
  cal.validation_3d->held_out = v.figures.all;
  result->figures.held_out = v.figures.all;
}

// Every corner of the global problem with its residual before and after the solve
// (solution.residuals is parallel to problem.observations).
std::vector<ResidualSample> residual_samples(const RigProblem& problem, const RigSolution& solution) {
  std::vector<ResidualSample> out;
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
      out.push_back(s);
    }
  }
  return out;
}

// How every solved global set was taken, from its set.yaml (a set that no longer reads is left out:
// its frames were read, so this is only the report's table).
std::vector<SetCapture> set_captures(const fs::path& session, const std::vector<int>& set_ids) {
  std::vector<SetCapture> out;
  for (int id : set_ids) {
    SetRecord record;
    try {
      record = load_set_record((session / "sets" / set_dir_name(id)).string());
    } catch (const std::exception&) {
      continue;
    }
    SetCapture c;
    c.set = id;
    c.spread_ms = record.spread_ms;
    for (const FrameRecord& f : record.frames) {
      if (f.motion_px && (!c.motion_px || *f.motion_px > *c.motion_px)) {
        c.motion_px = f.motion_px;
        c.motion_camera = f.camera;
      }
    }
    out.push_back(c);
  }
  return out;
}

// The image of every global set's view the solve used, for the report to link.
std::vector<ViewImage> view_images(const std::vector<SessionFrame>& frames) {
  std::vector<ViewImage> out;
  for (const SessionFrame& f : frames) {
    if (f.kind == SetKind::kGlobal && f.detection.found)
      out.push_back({f.set_id, f.camera, fs::absolute(f.path).string()});
  }
  return out;
}

// calibration.yaml, then the report and the exports beside it.
void write_outputs(const PipelineOptions& options, const PipelineInputs& in, const RigBoard& board,
                   const IntrinsicsEstimate& intrinsics, bool sigma_includes_intrinsics,
                   const std::vector<SessionFrame>& frames, Progress& progress, PipelineResult* out) {
  progress("report", 0, 1);
  save_calibration(in.calibration_path.string(), out->calibration);
  out->calibration_path = in.calibration_path.string();
  if (options.write_report) {
    ReportInput report;
    report.calibration = out->calibration;
    report.images = view_images(frames);
    report.captures = set_captures(in.session, out->calibration.inputs.set_ids);
    report.board_cols = board.cols;
    report.board_rows = board.rows;
    report.square_mm = board.square_mm;
    report.warnings = out->warnings;
    report.intrinsic_corners = intrinsics.corners;
    report.quality_verdict = out->quality_ok ? "passed" : "failed: " + out->quality_reason;
    report.sigma_includes_intrinsics = sigma_includes_intrinsics;
    report.samples = out->residuals;
    report.validation = out->validation;
    report.validation_3d = out->validation_3d;
    add_uncertainty_maps(&report);
    report.comparison = out->comparison;
    report.comparison_path = options.compare_path;
    out->report_path = write_report(report, (in.out_dir / "report").string());
  }
  if (options.write_exports) {
    out->export_paths = write_exports(out->calibration, (in.out_dir / "exports").string(), &out->warnings);
  }
  progress("report", 1, 1);
}

}  // namespace

PipelineResult run_calibration_pipeline(const PipelineOptions& options) {
  Progress progress(options.progress);
  PipelineResult out;
  const PipelineInputs in = load_inputs(options);
  const RigConfig& rig = in.rig;
  const RigBoard board = rig_board(rig);
  const int threads = options.threads > 0 ? options.threads : tbb::this_task_arena::max_concurrency();
  tbb::task_arena arena(threads);

  std::vector<SessionFrame> frames;
  arena.execute([&] { frames = detect(options, rig, in.out_dir, progress, &out.warnings); });
  check_detections(frames, rig, board, &out.warnings);

  const std::vector<std::pair<int, int>> sets = parse_set_selection(options.sets);
  RigProblem problem = build_global_problem(rig, board, frames, sets);
  if (!sets.empty() && problem.observations.empty()) {
    throw PipelineError("--sets " + options.sets +
                        ": no global set of the session with a detection is selected");
  }
  const IntrinsicsSource source = intrinsics_source(options, rig);
  if (options.validate_folds > 0 && source == IntrinsicsSource::kZhang) {
    throw PipelineError(
        "--validate compares the folds' spread with the 1 sigma, and the two-stage 1 sigma carries "
        "Zhang's uncertainty of the intrinsic sets, which the folds do not resample: validate the "
        "joint solve (without --two-stage) or fixed --intrinsics");
  }
  const IntrinsicsEstimate intrinsics =
      calibrate_intrinsics(source, options, rig, board, frames, arena, &problem, progress, &out.warnings);

  const RigSolveOptions solve_opts = solve_options(rig, source, intrinsics, options.solver_threads, progress);
  const RigSolution solution = solve(problem, solve_opts, progress, &out.warnings);
  if (options.validate_folds > 0) {
    out.validation = validate(problem, solve_opts, solution, options.validate_folds, progress);
  }

  out.calibration = calibration_result(options, in, source, intrinsics, solve_opts, solution);
  std::vector<std::string> names;
  for (const CameraConfig& c : rig.cameras) names.push_back(c.name);
  out.calibration.covariance =
      measurement_covariance(solution, names, intrinsics.covariance, solve_opts.refine_intrinsics);
  arena.execute([&] {
    out.validation_3d = acceptance_test(out.calibration, board, problem, solution, progress, &out.warnings);
    if (out.validation) {
      held_out_acceptance_test(out.calibration, board, problem, solution, *out.validation,
                               &*out.validation_3d);
    }
  });
  if (in.other) out.comparison = calibration_difference(out.calibration, *in.other);
  const QualityVerdict verdict = check_rig_quality(problem, solution, rig.quality);
  out.quality_ok = verdict.ok;
  out.quality_reason = verdict.reason;
  out.quality_sets = verdict.sets;
  out.residuals = residual_samples(problem, solution);

  arena.execute([&] {
    write_outputs(options, in, board, intrinsics,
                  solve_opts.refine_intrinsics || solution.covariance.includes_intrinsics, frames, progress,
                  &out);
  });
  return out;
}

std::vector<std::pair<int, int>> parse_set_selection(const std::string& text) {
  std::vector<std::pair<int, int>> ranges;
  if (text.empty()) return ranges;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    const auto bad = [&](const std::string& why) {
      return PipelineError("--sets " + text + ": '" + item + "' " + why +
                           " (set ids or ranges, e.g. 11-20,25)");
    };
    const std::size_t dash = item.find('-', 1);
    std::pair<int, int> r;
    try {
      std::size_t used = 0;
      const std::string first = dash == std::string::npos ? item : item.substr(0, dash);
      r.first = std::stoi(first, &used);
      if (used != first.size()) throw bad("is not a set id");
      r.second = r.first;
      if (dash != std::string::npos) {
        const std::string last = item.substr(dash + 1);
        r.second = std::stoi(last, &used);
        if (used != last.size()) throw bad("is not a range of set ids");
      }
    } catch (const std::logic_error&) {
      throw bad("is not a set id or a range");
    }
    if (r.first < 0 || r.second < r.first) throw bad("is an empty or negative range");
    ranges.push_back(r);
  }
  if (ranges.empty()) throw PipelineError("--sets " + text + ": no set ids");
  return ranges;
}

}  // namespace rigcal
