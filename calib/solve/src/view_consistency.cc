#include "rigcal/calib/solve/view_consistency.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <tuple>

#include "rigcal/calib/solve/rig_calibration.h"
#include "rigcal/calib/solve/rig_initialization.h"
#include "rigcal/calib/solve/set_pose_fit.h"

namespace rigcal {
namespace {

struct ViewFigures {
  double rms = 0;
  double median = 0;
  int corners = 0;
};

ViewFigures view_figures(const ObservationResiduals& r) {
  ViewFigures f;
  std::vector<double> norms;
  double sum2 = 0;
  for (std::size_t k = 0; k < r.after.size(); ++k) {
    if (!r.projected[k]) continue;
    norms.push_back(r.after[k].norm());
    sum2 += r.after[k].squaredNorm();
  }
  f.corners = static_cast<int>(norms.size());
  if (f.corners == 0) return f;
  f.rms = std::sqrt(sum2 / f.corners);
  f.median = median(norms);
  return f;
}

// The largest distance between the board's four outer corners placed by two poses.
double board_disagreement_mm(const RigBoard& board, const Pose& a, const Pose& b) {
  const int ids[4] = {0, board.cols - 1, board.cols * (board.rows - 1), board.cols * board.rows - 1};
  double worst = 0;
  for (int id : ids) worst = std::max(worst, (a * board.corner(id) - b * board.corner(id)).norm());
  return worst;
}

std::string fmt(double x, int precision = 3) {
  std::ostringstream s;
  s.precision(precision);
  s << x;
  return s.str();
}

// Why a rejected global view disagrees, from its fit alone (set_pose_fit.h).
void explain_global(const RigProblem& problem, const RigState& state, bool model_refraction, int o,
                    const ViewConsistencyOptions& options, RejectedView* v) {
  const RigObservation& obs = problem.observations[static_cast<std::size_t>(o)];
  const std::string& cam = problem.cameras[obs.camera].name;
  std::ostringstream why;
  why << "set " << obs.set << " " << cam << ": its corners are off by " << fmt(v->median_px)
      << " px (median) where its camera's views show " << fmt(v->typical_px) << " px";
  int others = 0;
  for (const RigObservation& other : problem.observations) {
    others += other.set == obs.set && other.camera != obs.camera;
  }
  const SetPoseFit alone = fit_set_pose(problem, state, model_refraction, {o}, -1);
  if (!others || !alone.ok) {
    why << "; they do not fit the camera's model: a wrong detection, or a board that moved during the "
           "exposure?";
    v->reason = why.str();
    return;
  }
  v->fit_rms_px = alone.rms_px;
  // The master-frame board this view alone implies, against the one the set's other views agree on.
  const int sp = state.set_position(obs.set);
  v->disagreement_mm =
      board_disagreement_mm(problem.board, alone.master_from_board, state.master_from_board[sp]);
  // A view that fits one pose has an RMS of about sqrt(2) sigma, its median 1.1774 sigma.
  const double fits_alone =
      std::max(options.max_ratio * v->typical_px * std::sqrt(2.0) / 1.1774, options.min_px);
  if (alone.rms_px <= fits_alone) {
    why << "; its board pose disagrees with the other cameras' by " << fmt(v->disagreement_mm)
        << " mm: a frame of another trigger?";
    // With one other view the set's pose is that view's: which of the two is wrong, nothing says.
    if (others == 1) why << " (only one other camera saw the set: its frame may be the wrong one)";
  } else {
    why << "; they fit no board pose (RMS " << fmt(alone.rms_px)
        << " px fitted alone): a wrong detection, or a board that moved during the exposure?";
  }
  v->reason = why.str();
}

void explain_intrinsic(const RigProblem& problem, const RigObservation& obs, RejectedView* v) {
  std::ostringstream why;
  why << "intrinsic set " << obs.set << " " << problem.cameras[obs.camera].name << ": its corners are off by "
      << fmt(v->median_px) << " px (median) where the camera's other intrinsic views show "
      << fmt(v->typical_px)
      << " px; they do not fit the camera's model: a wrong detection, or a board that moved during "
         "the exposure?";
  v->reason = why.str();
}

// The views of one kind whose median exceeds the test's bound, per camera, unless the camera has
// too many of them (then a warning says so).
std::vector<int> inconsistent(const RigProblem& problem, const std::vector<ObservationResiduals>& residuals,
                              bool intrinsic, const std::vector<int>& spared,
                              const ViewConsistencyOptions& options, std::vector<RejectedView>* out,
                              std::vector<std::string>* warnings) {
  const int num_cameras = static_cast<int>(problem.cameras.size());
  std::vector<std::vector<double>> camera_norms(static_cast<std::size_t>(num_cameras));
  std::vector<int> views(static_cast<std::size_t>(num_cameras), 0);
  for (const ObservationResiduals& r : residuals) {
    bool any = false;
    for (std::size_t k = 0; k < r.after.size(); ++k) {
      if (!r.projected[k]) continue;
      camera_norms[static_cast<std::size_t>(r.camera)].push_back(r.after[k].norm());
      any = true;
    }
    if (any) ++views[static_cast<std::size_t>(r.camera)];
  }
  std::vector<double> typical(static_cast<std::size_t>(num_cameras));
  for (int c = 0; c < num_cameras; ++c) typical[c] = camera_norms[c].empty() ? 0 : median(camera_norms[c]);

  std::vector<std::vector<int>> flagged(static_cast<std::size_t>(num_cameras));
  for (std::size_t o = 0; o < residuals.size(); ++o) {
    const ObservationResiduals& r = residuals[o];
    if (std::find(spared.begin(), spared.end(), r.camera) != spared.end()) continue;
    const ViewFigures f = view_figures(r);
    if (f.corners == 0) continue;
    const double bound = std::max(options.max_ratio * typical[r.camera], options.min_px);
    if (f.median > bound) flagged[r.camera].push_back(static_cast<int>(o));
  }
  std::vector<int> rejected;
  for (int c = 0; c < num_cameras; ++c) {
    const std::vector<int>& f = flagged[c];
    if (f.empty()) continue;
    if (f.size() > 1 && f.size() > options.max_share * views[c]) {
      warnings->push_back(problem.cameras[c].name + ": " + std::to_string(f.size()) + " of " +
                          std::to_string(views[c]) + (intrinsic ? " intrinsic" : " global") +
                          " views disagree with the rest by more than " + fmt(options.max_ratio) +
                          "x its typical residual (" + fmt(typical[c]) +
                          " px): too many to be bad frames; a camera that moved, a lens model that does not "
                          "fit, or a wrong rig file? They are kept");
      continue;
    }
    for (int o : f) {
      const ViewFigures fig = view_figures(residuals[static_cast<std::size_t>(o)]);
      RejectedView v;
      v.set = residuals[static_cast<std::size_t>(o)].set;
      v.camera = c;
      v.intrinsic = intrinsic;
      v.corners = fig.corners;
      v.rms_px = fig.rms;
      v.median_px = fig.median;
      v.typical_px = typical[c];
      out->push_back(v);
      rejected.push_back(o);
    }
  }
  return rejected;
}

}  // namespace

ViewScreen screen_views(const RigProblem& problem, const RigState& state, bool model_refraction,
                        bool intrinsic_views, const std::vector<int>& spared,
                        const ViewConsistencyOptions& options) {
  ViewScreen screen;
  screen.global_rejected.assign(problem.observations.size(), false);
  screen.intrinsic_rejected.assign(problem.intrinsic_observations.size(), false);

  const std::vector<ObservationResiduals> global = rig_residuals(problem, state, model_refraction);
  std::vector<RejectedView> global_views;
  const std::vector<int> g =
      inconsistent(problem, global, false, spared, options, &global_views, &screen.warnings);
  for (std::size_t i = 0; i < g.size(); ++i) {
    screen.global_rejected[static_cast<std::size_t>(g[i])] = true;
    explain_global(problem, state, model_refraction, g[i], options, &global_views[i]);
  }
  std::vector<RejectedView> intrinsic_views_out;
  if (intrinsic_views) {
    const std::vector<ObservationResiduals> intrinsic = rig_intrinsic_residuals(problem, state);
    const std::vector<int> in =
        inconsistent(problem, intrinsic, true, spared, options, &intrinsic_views_out, &screen.warnings);
    for (std::size_t i = 0; i < in.size(); ++i) {
      screen.intrinsic_rejected[static_cast<std::size_t>(in[i])] = true;
      explain_intrinsic(problem, problem.intrinsic_observations[static_cast<std::size_t>(in[i])],
                        &intrinsic_views_out[i]);
    }
  }
  screen.rejected = std::move(global_views);
  screen.rejected.insert(screen.rejected.end(), intrinsic_views_out.begin(), intrinsic_views_out.end());
  std::sort(screen.rejected.begin(), screen.rejected.end(), [](const RejectedView& a, const RejectedView& b) {
    return std::tie(a.intrinsic, a.set, a.camera) < std::tie(b.intrinsic, b.set, b.camera);
  });
  return screen;
}

}  // namespace rigcal
