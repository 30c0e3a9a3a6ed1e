#include "rigcal/calib/guidance/live_estimate.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>

#include "rigcal/calib/geometry/refractive_projection.h"
#include "rigcal/calib/guidance/predicted_covariance.h"
#include "rigcal/calib/sim/board_pose_sampler.h"
#include "rigcal/calib/sim/rig_generator.h"
#include "rigcal/calib/solve/intrinsics_initialization.h"
#include "rigcal/calib/solve/quality_gate.h"
#include "rigcal/calib/solve/rig_initialization.h"
#include "rigcal/calib/solve/rig_solve_setup.h"

namespace rigcal {

namespace {

constexpr double kRadToDeg = 180.0 / M_PI;
// validate_rig_problem's minimum of global views per camera.
constexpr int kMinViews = 3;
// Weight of the squared ratios in the score once every target is met (they then only break ties).
constexpr double kMetWeight = 1e-3;

std::string format(double v) {
  std::ostringstream s;
  s.precision(3);
  s << v;
  return s.str();
}

// One quantity held against its target, for "limiting" and the score.
struct TargetRatio {
  std::string what;  // "cam3 position 0.031 mm (target 0.020 mm)"
  double ratio = 0;  // sigma / target
};

std::vector<TargetRatio> target_ratios(const LiveUncertainty& u, const QualityConfig& q) {
  std::vector<TargetRatio> out;
  auto add = [&](const std::string& what, double sigma, double target, const std::string& unit) {
    if (!(target > 0)) return;
    const std::string suffix = unit.empty() ? "" : " " + unit;
    out.push_back(
        {what + " " + format(sigma) + suffix + " (target " + format(target) + suffix + ")", sigma / target});
  };
  for (const LiveCameraSigma& c : u.cameras) {
    if (!c.master) {
      add(c.name + " position", c.position_mm, q.target_sigma_mm, "mm");
      add(c.name + " orientation", c.orientation_deg, q.target_sigma_deg, "deg");
    }
    if (c.focal_px > 0) add(c.name + " focal length", c.focal_px, q.target_sigma_focal_px, "px");
    if (c.principal_px > 0)
      add(c.name + " principal point", c.principal_px, q.target_sigma_principal_px, "px");
  }
  if (u.index_estimated) add("n", u.index_sigma, q.target_sigma_index, "");
  return out;
}

// The figures of a covariance (live_estimate.h), the targets applied.
LiveUncertainty uncertainty_of(const RigConfig& rig, const RigProblem& problem, const RigState& state,
                               const RigCovariance& cov) {
  LiveUncertainty u;
  u.state = LiveState::kSolved;
  const Eigen::VectorXd sd = cov.matrix.size()
                                 ? Eigen::VectorXd(cov.matrix.diagonal().cwiseMax(0).cwiseSqrt())
                                 : Eigen::VectorXd::Zero(static_cast<Eigen::Index>(cov.names.size()));
  for (std::size_t k = 0; k < problem.cameras.size(); ++k) {
    LiveCameraSigma c;
    c.name = problem.cameras[k].name;
    c.master = static_cast<int>(k) == problem.master;
    const int at = cov.camera_offset.empty() ? -1 : cov.camera_offset[k];
    if (at >= 0) {
      c.orientation_deg = sd.segment<3>(at).maxCoeff() * kRadToDeg;
      c.position_mm = sd.segment<3>(at + 3).maxCoeff();
    }
    const int in = cov.intrinsics_offset.empty() ? -1 : cov.intrinsics_offset[k];
    if (in >= 0) {
      c.focal_px = std::max(sd(in + kFx), sd(in + kFy));
      c.principal_px = std::max(sd(in + kCx), sd(in + kCy));
    }
    u.cameras.push_back(c);
  }
  u.index = state.index;
  u.thickness_mm = state.thickness_mm;
  if (cov.index_offset >= 0) {
    u.index_estimated = true;
    u.index_sigma = sd(cov.index_offset);
  }
  if (cov.thickness_offset >= 0) {
    u.thickness_estimated = true;
    u.thickness_sigma_mm = sd(cov.thickness_offset);
  }
  const QualityConfig& q = rig.quality;
  u.has_targets = q.has_targets();
  for (LiveCameraSigma& c : u.cameras) {
    const bool pose_ok = c.master || ((!(q.target_sigma_mm > 0) || c.position_mm <= q.target_sigma_mm) &&
                                      (!(q.target_sigma_deg > 0) || c.orientation_deg <= q.target_sigma_deg));
    const bool focal_ok = !(q.target_sigma_focal_px > 0) || c.focal_px <= q.target_sigma_focal_px;
    const bool principal_ok =
        !(q.target_sigma_principal_px > 0) || c.principal_px <= q.target_sigma_principal_px;
    c.met = pose_ok && focal_ok && principal_ok;
  }
  double worst = 1;
  bool all_met = cov.valid;
  for (const TargetRatio& r : target_ratios(u, q)) {
    if (r.ratio > 1) all_met = false;
    if (r.ratio > worst) {
      worst = r.ratio;
      u.limiting = r.what;
    }
  }
  if (!cov.valid && u.has_targets && u.limiting.empty()) {
    u.limiting = "the geometry does not determine every parameter yet";
  }
  u.enough = u.has_targets && all_met;
  return u;
}

// Before a solution: the cameras listed all the same (names, no figures), targets unmet.
LiveUncertainty unsolved(const RigConfig& rig, const RigProblem& problem) {
  LiveUncertainty u;
  u.has_targets = rig.quality.has_targets();
  for (std::size_t k = 0; k < problem.cameras.size(); ++k) {
    LiveCameraSigma c;
    c.name = problem.cameras[k].name;
    c.master = static_cast<int>(k) == problem.master;
    c.met = !u.has_targets;
    u.cameras.push_back(c);
  }
  return u;
}

// The score of a global candidate (lower is better; docs/guidance.md, "Scoring").
double global_score(const RigConfig& rig, const LiveUncertainty& predicted, const RigCovariance& current,
                    const RigCovariance& predicted_cov) {
  if (!rig.quality.has_targets()) return normalised_trace(current, predicted_cov, {});
  double excess = 0, squares = 0;
  for (const TargetRatio& r : target_ratios(predicted, rig.quality)) {
    excess += std::pow(std::max(r.ratio - 1, 0.0), 2);
    squares += r.ratio * r.ratio;
  }
  return excess + kMetWeight * squares;
}

// The board's outer inner-grid corners, in order.
std::vector<Eigen::Vector2d> grid_outline(const RigBoard& board) {
  const double w = (board.cols - 1) * board.square_mm, h = (board.rows - 1) * board.square_mm;
  return {{0, 0}, {w, 0}, {w, h}, {0, h}};
}

}  // namespace

const char* to_string(LiveState state) {
  switch (state) {
    case LiveState::kWaiting:
      return "waiting";
    case LiveState::kSolved:
      return "solved";
    case LiveState::kFailed:
      return "failed";
    case LiveState::kRejected:
      return "rejected";
  }
  return "failed";
}

BoardPoseSamplerOptions suggestion_sampler_options() {
  BoardPoseSamplerOptions o;
  o.max_tilt_deg = 40;
  o.max_shift_mm = 40;
  o.max_depth_shift_mm = 50;
  return o;
}

LiveEstimator::LiveEstimator(const RigConfig& rig)
    : rig_(rig),
      options_(rig_solve_options(rig, /*refine_intrinsics=*/true)),
      sampler_(suggestion_sampler_options()) {
  // One core; outlier rounds each re-solve, so one round at most (docs/guidance.md).
  options_.num_threads = 1;
  options_.max_outlier_rounds = std::min(options_.max_outlier_rounds, 1);
  // A warm start is a step or two from the minimum: stop when the cost changes by less than 1e-9
  // of itself (rigcal-run's 1e-14 polishes digits far below the 1 sigma the operator sees).
  options_.function_tolerance = 1e-9;
  options_.parameter_tolerance = 1e-10;
  problem_ = rig_problem_frame(rig_);
  last_ = unsolved(rig_, problem_);
  last_.message = "no sets yet";
}

void LiveEstimator::add(LiveSet set) {
  for (RigObservation& v : set.views) v.set = set.set;
  if (set.intrinsic && set.views.size() == 1) set.camera = set.views[0].camera;
  sets_[{set.set, set.intrinsic}] = std::move(set);
}

void LiveEstimator::remove(int set) {
  sets_.erase({set, false});
  sets_.erase({set, true});
}

const LiveUncertainty& LiveEstimator::last() const { return last_; }

RigProblem LiveEstimator::build_problem() const {
  RigProblem problem = rig_problem_frame(rig_);
  for (const auto& [key, set] : sets_) {
    for (const RigObservation& v : set.views) {
      if (v.camera < 0 || v.camera >= static_cast<int>(problem.cameras.size()) || v.ids.size() < 4) continue;
      (set.intrinsic ? problem.intrinsic_observations : problem.observations).push_back(v);
    }
  }
  sort_observations(&problem);
  return problem;
}

RigState LiveEstimator::warm_start(const RigProblem& problem) const {
  const RigState& last = solution_->state;
  RigState start;
  start.camera_from_master = last.camera_from_master;
  start.intrinsics = last.intrinsics;
  start.index = last.index;
  start.thickness_mm = last.thickness_mm;
  // New views' board poses: PnP with the current intrinsics (refraction ignored, as in the
  // initialisation; the solve removes it).
  RigProblem pnp = problem;
  for (std::size_t k = 0; k < pnp.cameras.size(); ++k) pnp.cameras[k].intrinsics = last.intrinsics[k];
  pnp.observations.clear();
  pnp.intrinsic_observations.clear();
  std::vector<int> new_sets;
  for (const RigObservation& obs : problem.observations) {
    if (last.set_position(obs.set) >= 0) continue;
    if (new_sets.empty() || new_sets.back() != obs.set) new_sets.push_back(obs.set);
    pnp.observations.push_back(obs);
  }
  std::vector<std::string> ignored;
  const std::vector<ViewPose> views = pnp_views(pnp, &ignored);
  for (const RigObservation& obs : problem.observations) {
    if (!start.set_ids.empty() && start.set_ids.back() == obs.set) continue;
    const int sp = last.set_position(obs.set);
    if (sp >= 0) {
      start.set_ids.push_back(obs.set);
      start.master_from_board.push_back(last.master_from_board[static_cast<std::size_t>(sp)]);
      continue;
    }
    // The master's view when it has one, else the view PnP fitted best.
    const ViewPose* best = nullptr;
    for (const ViewPose& v : views) {
      if (v.set != obs.set) continue;
      const bool better =
          !best || (v.camera == problem.master && best->camera != problem.master) ||
          ((v.camera == problem.master) == (best->camera == problem.master) && v.rms_px < best->rms_px);
      if (better) best = &v;
    }
    if (!best) continue;  // no pose: the solve leaves the set out
    start.set_ids.push_back(obs.set);
    start.master_from_board.push_back(
        last.camera_from_master[static_cast<std::size_t>(best->camera)].inverse() * best->camera_from_board);
  }
  // Intrinsic views: the previous pose when the view was solved before, else PnP.
  const std::vector<RigObservation>& previous = problem_.intrinsic_observations;
  for (const RigObservation& obs : problem.intrinsic_observations) {
    Pose pose;
    pose.t.setConstant(std::numeric_limits<double>::quiet_NaN());
    bool found = false;
    for (std::size_t o = 0; o < previous.size() && o < last.intrinsic_camera_from_board.size(); ++o) {
      if (previous[o].set == obs.set && previous[o].camera == obs.camera) {
        pose = last.intrinsic_camera_from_board[o];
        found = pose.t.allFinite();
        break;
      }
    }
    if (!found) {
      RigProblem one = pnp;
      one.observations = {obs};
      const std::vector<ViewPose> v = pnp_views(one, &ignored);
      if (!v.empty()) pose = v[0].camera_from_board;
    }
    start.intrinsic_camera_from_board.push_back(pose);
  }
  return start;
}

LiveUncertainty LiveEstimator::update() {
  const auto t0 = std::chrono::steady_clock::now();
  RigProblem problem = build_problem();
  LiveUncertainty out = unsolved(rig_, problem);
  for (const auto& [key, set] : sets_) ++(key.second ? out.intrinsic_sets : out.global_sets);
  auto finish = [&](LiveUncertainty u) {
    u.solve_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    last_ = u;
    return u;
  };
  // Waiting: a camera with too few views (validate_rig_problem's minimum, said per camera).
  std::vector<int> views(problem.cameras.size(), 0);
  for (const RigObservation& o : problem.observations) ++views[static_cast<std::size_t>(o.camera)];
  for (std::size_t k = 0; k < problem.cameras.size(); ++k) {
    if (views[k] < kMinViews) {
      out.state = LiveState::kWaiting;
      out.message = problem.cameras[k].name + " has " + std::to_string(views[k]) + " usable view" +
                    (views[k] == 1 ? "" : "s") + " in global sets; it needs " + std::to_string(kMinViews);
      return finish(out);
    }
  }
  RigSolution solution;
  try {
    bool solved = false;
    if (solution_) {
      try {
        for (std::size_t k = 0; k < problem.cameras.size(); ++k) {
          problem.cameras[k].intrinsics = solution_->state.intrinsics[k];
        }
        solution = calibrate_rig(problem, options_, warm_start(problem));
        // A warm start that fails the gate may be the last solution's fault: start afresh.
        solved = solution.covariance.valid && check_rig_quality(problem, solution, rig_.quality).ok;
      } catch (const std::exception&) {
        solved = false;  // e.g. a new set that PnP could not place: start afresh below
      }
    }
    if (!solved) {
      const std::vector<CameraIntrinsicsStart> starts =
          initialize_intrinsics(problem, rig_intrinsics_init_options(rig_));
      for (std::size_t k = 0; k < problem.cameras.size(); ++k)
        problem.cameras[k].intrinsics = starts[k].intrinsics;
      solution = calibrate_rig(problem, options_);
    }
  } catch (const RigCalibrationError& e) {
    const bool more_sets = e.kind() == RigErrorKind::kTooFewViews ||
                           e.kind() == RigErrorKind::kDisconnected ||
                           e.kind() == RigErrorKind::kParallelViews;
    out.state = more_sets ? LiveState::kWaiting : LiveState::kFailed;
    out.message = e.what();
    return finish(out);
  } catch (const std::exception& e) {
    out.state = LiveState::kFailed;
    out.message = e.what();
    return finish(out);
  }
  // rigcal-run's gate: a solution that fails it shows no figures, only why and where to look, and
  // is not kept (neither warm start nor the base of a suggestion).
  const QualityVerdict verdict = check_rig_quality(problem, solution, rig_.quality);
  if (!verdict.ok) {
    out.state = LiveState::kRejected;
    out.message = verdict.reason;
    out.suspect_sets = verdict.sets;
    out.suspect_cameras = verdict.cameras;
    out.global_sets = static_cast<int>(solution.state.set_ids.size());
    out.rms_px = solution.final_rms_px;
    for (LiveCameraSigma& c : out.cameras) c.met = false;
    out.enough = false;
    out.limiting.clear();
    problem_ = RigProblem{};
    solution_.reset();
    return finish(out);
  }
  LiveUncertainty u = uncertainty_of(rig_, problem, solution.state, solution.covariance);
  u.global_sets = static_cast<int>(solution.state.set_ids.size());
  u.intrinsic_sets = out.intrinsic_sets;
  u.rms_px = solution.final_rms_px;
  if (!solution.covariance.valid) {
    u.message = "the geometry does not determine every parameter yet: add sets with more tilt";
  }
  // The views the solve took out: the figures stand without them, and the operator should know
  // which sets to look at (and retake or delete).
  for (const RejectedView& v : solution.rejected_views) {
    if (std::find(u.suspect_sets.begin(), u.suspect_sets.end(), v.set) == u.suspect_sets.end())
      u.suspect_sets.push_back(v.set);
    const std::string& name = problem.cameras[v.camera].name;
    if (std::find(u.suspect_cameras.begin(), u.suspect_cameras.end(), name) == u.suspect_cameras.end())
      u.suspect_cameras.push_back(name);
    u.message += (u.message.empty() ? "" : "; ") + std::string("view taken out: ") + v.reason;
  }
  std::sort(u.suspect_sets.begin(), u.suspect_sets.end());
  problem_ = std::move(problem);
  solution_ = std::move(solution);
  return finish(u);
}

RigCovariance LiveEstimator::predicted_global_covariance(const Pose& master_from_board) const {
  if (!solution_ || solution_->covariance.information.size() == 0) return {};
  const RigState& s = solution_->state;
  PlannedSet planned;
  planned.board = master_from_board;
  for (std::size_t k = 0; k < problem_.cameras.size(); ++k) {
    const Pose A = s.camera_from_master[k] * master_from_board;
    // The solve's own projection (refraction for a back camera); a camera sees the print only
    // from its own side of the glass, which it checks.
    const CameraIntrinsics& intr = s.intrinsics[k];
    const CameraFromBoard<double> cam = make_camera_from_board<double>(A.R, A.t);
    std::vector<int> ids;
    for (int id = 0; id < problem_.board.num_corners(); ++id) {
      Eigen::Vector2d px;
      if (!project_board_point<double>(intr.p.data(), cam, problem_.cameras[k].side, s.index,
                                       problem_.glass.thickness_mm, problem_.board.corner(id), &px)) {
        continue;
      }
      if (px.x() < 0 || px.y() < 0 || px.x() > intr.width - 1 || px.y() > intr.height - 1) continue;
      ids.push_back(id);
    }
    if (ids.size() >= 4) planned.views.emplace_back(static_cast<int>(k), std::move(ids));
  }
  return predicted_covariance(solution_->covariance,
                              added_information(problem_, options_, s, solution_->covariance, planned));
}

RigCovariance LiveEstimator::predicted_intrinsic_covariance(int camera, const Pose& camera_from_board) const {
  if (!solution_ || solution_->covariance.information.size() == 0) return {};
  if (camera < 0 || camera >= static_cast<int>(problem_.cameras.size())) return {};
  const RigState& s = solution_->state;
  PlannedSet planned;
  planned.intrinsic = true;
  planned.board = camera_from_board;
  const CameraIntrinsics& intr = s.intrinsics[static_cast<std::size_t>(camera)];
  std::vector<int> ids;
  for (int id = 0; id < problem_.board.num_corners(); ++id) {
    Eigen::Vector2d px;
    // The print faces the camera: a direct view.
    if (!project_print_point(intr, camera_from_board, 0, 1, problem_.board.corner(id).head<2>(), &px))
      continue;
    if (px.x() < 0 || px.y() < 0 || px.x() > intr.width - 1 || px.y() > intr.height - 1) continue;
    ids.push_back(id);
  }
  planned.views.emplace_back(camera, std::move(ids));
  return predicted_covariance(solution_->covariance,
                              added_information(problem_, options_, s, solution_->covariance, planned));
}

namespace {

// The simulator's rig at the current estimate, the board at rest where the sets were on the whole.
SimRig estimated_rig(const RigConfig& rig, const RigProblem& problem, const RigState& s) {
  SimRig sim;
  for (std::size_t k = 0; k < problem.cameras.size(); ++k) {
    sim.cameras.push_back(
        {problem.cameras[k].name, problem.cameras[k].side, s.intrinsics[k], s.camera_from_master[k]});
  }
  sim.master = problem.master;
  sim.cols = problem.board.cols;
  sim.rows = problem.board.rows;
  sim.square_mm = problem.board.square_mm;
  sim.margin_mm = RigGeneratorOptions{}.margin_squares * rig.board.square_mm;
  sim.thickness_mm = problem.glass.thickness_mm;
  sim.refractive_index = s.index;
  std::vector<Eigen::Matrix3d> rotations;
  std::vector<Eigen::Vector3d> translations;
  for (const Pose& p : s.master_from_board) {
    rotations.push_back(p.R);
    translations.push_back(p.t);
  }
  sim.rest_master_from_board.R = robust_rotation_mean(rotations);
  sim.rest_master_from_board.t = component_median(translations);
  return sim;
}

}  // namespace

PoseSuggestion LiveEstimator::suggest_global(int candidates, std::uint64_t seed) const {
  PoseSuggestion best;
  best.predicted.message = "no solution yet";
  if (!solution_ || solution_->covariance.information.size() == 0 || candidates <= 0) return best;
  const RigState& s = solution_->state;
  const SimRig sim = estimated_rig(rig_, problem_, s);
  SimRng rng(seed);
  std::vector<Pose> poses;
  try {
    poses = sample_global_board_poses(sim, candidates, rng, sampler_);
  } catch (const std::exception& e) {
    best.predicted.message = e.what();
    return best;
  }
  double best_score = std::numeric_limits<double>::infinity();
  for (const Pose& pose : poses) {
    const RigCovariance cov = predicted_global_covariance(pose);
    LiveUncertainty predicted = uncertainty_of(rig_, problem_, s, cov);
    predicted.global_sets = last_.global_sets + 1;
    predicted.intrinsic_sets = last_.intrinsic_sets;
    predicted.rms_px = last_.rms_px;
    const double score = global_score(rig_, predicted, solution_->covariance, cov);
    if (score < best_score) {
      best_score = score;
      best.valid = true;
      best.board_pose = pose;
      best.predicted = std::move(predicted);
      best.score = score;
    }
  }
  if (!best.valid) return best;
  best.outline.assign(problem_.cameras.size(), {});
  for (std::size_t k = 0; k < problem_.cameras.size(); ++k) {
    const Pose A = s.camera_from_master[k] * best.board_pose;
    const Side side = problem_.cameras[k].side;
    if (!print_fully_visible(sim, static_cast<int>(k), A, 0, 90, &side)) continue;
    for (const Eigen::Vector2d& xy : grid_outline(problem_.board)) {
      Eigen::Vector2d px;
      if (!project_print_point(s.intrinsics[k], A, sim.thickness_mm, sim.refractive_index, xy, &px)) {
        best.outline[k].clear();
        break;
      }
      best.outline[k].push_back(px);
    }
  }
  return best;
}

PoseSuggestion LiveEstimator::suggest_intrinsic(int camera, int candidates, std::uint64_t seed) const {
  PoseSuggestion best;
  best.intrinsic = true;
  best.camera = camera;
  best.predicted.message = "no solution yet";
  if (!solution_ || solution_->covariance.information.size() == 0 || candidates <= 0) return best;
  if (camera < 0 || camera >= static_cast<int>(problem_.cameras.size())) {
    best.predicted.message = "no camera index " + std::to_string(camera);
    return best;
  }
  const RigState& s = solution_->state;
  const SimRig sim = estimated_rig(rig_, problem_, s);
  SimRng rng(seed);
  std::vector<Pose> poses;
  try {
    poses = sample_intrinsic_board_poses(sim, camera, candidates, rng, sampler_);
  } catch (const std::exception& e) {
    best.predicted.message = e.what();
    return best;
  }
  const RigCovariance& current = solution_->covariance;
  const int in = current.intrinsics_offset[static_cast<std::size_t>(camera)];
  std::vector<int> rows;
  for (int i = 0; i < kNumIntrinsics && in >= 0; ++i) rows.push_back(in + i);
  double best_score = std::numeric_limits<double>::infinity();
  for (const Pose& pose : poses) {
    const Pose A = s.camera_from_master[static_cast<std::size_t>(camera)] * pose;
    const RigCovariance cov = predicted_intrinsic_covariance(camera, A);
    const double score = normalised_trace(current, cov, rows);
    if (score < best_score) {
      best_score = score;
      best.valid = true;
      best.board_pose = A;
      best.score = score;
      best.predicted = uncertainty_of(rig_, problem_, s, cov);
      best.predicted.global_sets = last_.global_sets;
      best.predicted.intrinsic_sets = last_.intrinsic_sets + 1;
      best.predicted.rms_px = last_.rms_px;
    }
  }
  if (!best.valid) return best;
  best.outline.assign(problem_.cameras.size(), {});
  const CameraIntrinsics& intr = s.intrinsics[static_cast<std::size_t>(camera)];
  for (const Eigen::Vector2d& xy : grid_outline(problem_.board)) {
    // The print faces the camera: a direct view, whichever side the camera is on.
    Eigen::Vector2d px;
    if (!project_print_point(intr, best.board_pose, 0, 1, xy, &px)) {
      best.outline[static_cast<std::size_t>(camera)].clear();
      break;
    }
    best.outline[static_cast<std::size_t>(camera)].push_back(px);
  }
  return best;
}

std::optional<Pose> LiveEstimator::locate_board(const std::vector<RigObservation>& views) const {
  if (!solution_) return std::nullopt;
  RigProblem pnp = problem_;
  for (std::size_t k = 0; k < pnp.cameras.size(); ++k)
    pnp.cameras[k].intrinsics = solution_->state.intrinsics[k];
  pnp.observations.clear();
  pnp.intrinsic_observations.clear();
  for (const RigObservation& v : views) {
    if (v.camera >= 0 && v.camera < static_cast<int>(pnp.cameras.size())) pnp.observations.push_back(v);
  }
  std::vector<std::string> ignored;
  const std::vector<ViewPose> poses = pnp_views(pnp, &ignored);
  const ViewPose* best = nullptr;
  for (const ViewPose& v : poses) {
    const bool better = !best || (v.camera == pnp.master && best->camera != pnp.master) ||
                        ((v.camera == pnp.master) == (best->camera == pnp.master) && v.rms_px < best->rms_px);
    if (better) best = &v;
  }
  if (!best) return std::nullopt;
  return solution_->state.camera_from_master[static_cast<std::size_t>(best->camera)].inverse() *
         best->camera_from_board;
}

std::vector<std::pair<int, Pose>> LiveEstimator::global_set_poses() const {
  std::vector<std::pair<int, Pose>> out;
  if (!solution_) return out;
  for (std::size_t k = 0; k < solution_->state.set_ids.size(); ++k) {
    out.emplace_back(solution_->state.set_ids[k], solution_->state.master_from_board[k]);
  }
  return out;
}

}  // namespace rigcal
