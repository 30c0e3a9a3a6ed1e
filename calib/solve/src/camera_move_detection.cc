#include "rigcal/calib/solve/camera_move_detection.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "rigcal/calib/solve/rig_initialization.h"
#include "rigcal/calib/solve/set_pose_fit.h"

namespace rigcal {
namespace {

using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat6 = Eigen::Matrix<double, 6, 6>;

constexpr double kMedianChi2Of6 = 5.348;

// x = [log(R R0^T), t - t0] of a pose, and the Jacobian of its rotation part with respect to the
// pose's angle-axis parameters (central differences: the map is smooth away from 180 deg turns
// between the two, which a camera's per-set estimates never are).
Eigen::Vector3d log_rotation(const Eigen::Vector3d& aa, const Eigen::Matrix3d& R0) {
  return rotation_to_angle_axis(angle_axis_to_rotation(aa) * R0.transpose());
}

SetCameraPose tangent_measurement(int set, const Pose& pose, const Mat6& covariance, const Pose& reference) {
  SetCameraPose m;
  m.set = set;
  const Eigen::Vector3d aa = rotation_to_angle_axis(pose.R);
  m.x.head<3>() = log_rotation(aa, reference.R);
  m.x.tail<3>() = pose.t - reference.t;
  Mat6 J = Mat6::Identity();
  const double h = 1e-7;
  for (int i = 0; i < 3; ++i) {
    Eigen::Vector3d plus = aa, minus = aa;
    plus(i) += h;
    minus(i) -= h;
    J.block<3, 1>(0, i) = (log_rotation(plus, reference.R) - log_rotation(minus, reference.R)) / (2 * h);
  }
  m.covariance = J * covariance * J.transpose();
  return m;
}

struct SplitSide {
  Vec6 mean = Vec6::Zero();
  Mat6 information = Mat6::Zero();
  int count = 0;
};

SplitSide weighted_mean(const std::vector<SetCameraPose>& seq, const std::vector<Mat6>& W, std::size_t begin,
                        std::size_t end, const std::vector<bool>& dropped) {
  SplitSide side;
  Vec6 sum = Vec6::Zero();
  for (std::size_t s = begin; s < end; ++s) {
    if (dropped[s]) continue;
    side.information += W[s];
    sum += W[s] * seq[s].x;
    ++side.count;
  }
  if (side.count > 0) side.mean = side.information.ldlt().solve(sum);
  return side;
}

double chi2(const SetCameraPose& m, const Mat6& W, const Vec6& mean) {
  const Vec6 d = m.x - mean;
  return d.dot(W * d);
}

struct Split {
  double statistic = 0;
  SplitSide left, right;
};

// A start for a side's mean that its wild sets cannot pull: the measurement whose (min_sets - 1)-th
// nearest neighbour in the side (by the chi-square of their difference) is nearest. Any
// min_sets mutually consistent sets beat every wild set, however many of those there are.
Vec6 robust_centre(const std::vector<SetCameraPose>& seq, const Eigen::MatrixXd& distance, std::size_t begin,
                   std::size_t end, int min_sets) {
  const std::size_t n = end - begin;
  if (n < 2) return seq[begin].x;
  const std::size_t k = std::min<std::size_t>(static_cast<std::size_t>(std::max(min_sets - 1, 1)), n - 1);
  double best = std::numeric_limits<double>::infinity();
  Vec6 centre = seq[begin].x;
  std::vector<double> d;
  for (std::size_t a = begin; a < end; ++a) {
    d.clear();
    for (std::size_t b = begin; b < end; ++b) {
      if (a != b) d.push_back(distance(static_cast<Eigen::Index>(a), static_cast<Eigen::Index>(b)));
    }
    std::nth_element(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(k - 1), d.end());
    if (d[k - 1] < best) {
      best = d[k - 1];
      centre = seq[a].x;
    }
  }
  return centre;
}

// The chi-square of every pair's difference, for robust_centre.
Eigen::MatrixXd pair_distances(const std::vector<SetCameraPose>& seq) {
  const Eigen::Index S = static_cast<Eigen::Index>(seq.size());
  Eigen::MatrixXd D = Eigen::MatrixXd::Zero(S, S);
  for (Eigen::Index a = 0; a < S; ++a) {
    for (Eigen::Index b = a + 1; b < S; ++b) {
      const Vec6 diff = seq[static_cast<std::size_t>(a)].x - seq[static_cast<std::size_t>(b)].x;
      D(a, b) = D(b, a) =
          diff.dot((seq[static_cast<std::size_t>(a)].covariance + seq[static_cast<std::size_t>(b)].covariance)
                       .ldlt()
                       .solve(diff));
    }
  }
  return D;
}

// T of the split at m (docs in the header). The sets that are outliers alone are found from the
// sides' robust centres first, then from their weighted means without them, until that set no longer
// changes.
Split test_split(const std::vector<SetCameraPose>& seq, const std::vector<Mat6>& W, const Eigen::MatrixXd& D,
                 std::size_t m, const CameraMoveOptions& options) {
  const std::size_t S = seq.size();
  std::vector<bool> dropped(S, false);
  Split split;
  split.left.mean = robust_centre(seq, D, 0, m, options.min_sets);
  split.right.mean = robust_centre(seq, D, m, S, options.min_sets);
  double v = 1;
  for (int pass = 0; pass < 5; ++pass) {
    std::vector<double> c(S);
    for (std::size_t s = 0; s < S; ++s) c[s] = chi2(seq[s], W[s], s < m ? split.left.mean : split.right.mean);
    v = std::max(1.0, median(c) / kMedianChi2Of6);
    std::vector<bool> next(S);
    for (std::size_t s = 0; s < S; ++s) next[s] = c[s] / v > options.threshold;
    const bool settled = pass > 0 && next == dropped;
    dropped = next;
    split.left = weighted_mean(seq, W, 0, m, dropped);
    split.right = weighted_mean(seq, W, m, S, dropped);
    if (settled) break;
  }
  if (split.left.count < options.min_sets || split.right.count < options.min_sets) {
    split.statistic = 0;
    return split;
  }
  // A step the sets themselves take: at least own_side_fraction of each side's sets lie nearer their
  // own side's mean than the other's. A pose-dependent bias that a few sets share (the board turned
  // one way) gives a large T at a split that puts them together with sets of the other side's
  // mean; a real move, large enough to pass the threshold, puts nine in ten sets on their own side
  // (at T = 40 over ten sets a side the step is 2.8 of one set's sigma).
  int own_left = 0, own_right = 0;
  for (std::size_t s = 0; s < S; ++s) {
    if (dropped[s]) continue;
    const double to_left = chi2(seq[s], W[s], split.left.mean),
                 to_right = chi2(seq[s], W[s], split.right.mean);
    if (s < m && to_left <= to_right) ++own_left;
    if (s >= m && to_right <= to_left) ++own_right;
  }
  if (own_left < options.own_side_fraction * split.left.count ||
      own_right < options.own_side_fraction * split.right.count) {
    split.statistic = 0;
    return split;
  }
  const Mat6 cov = split.left.information.inverse() + split.right.information.inverse();
  const Vec6 d = split.right.mean - split.left.mean;
  split.statistic = d.dot(cov.ldlt().solve(d)) / v;
  return split;
}

Pose tangent_pose(const Vec6& x, const Pose& reference) {
  return {angle_axis_to_rotation(x.head<3>()) * reference.R, reference.t + x.tail<3>()};
}

// The views a set's measurement of `camera` is fitted from: its own and at most kBoardViews
// others, the master's first, then those with the most corners. The board's pose is as well
// determined by a few views as by twenty (its 6 parameters against hundreds of corners each), and a
// 20-camera rig's 100 sets then cost 4 views a fit instead of 20.
constexpr std::size_t kBoardViews = 3;

void keep_board_views(const RigProblem& problem, int camera, std::vector<int>* views) {
  auto rank = [&](int o) {
    const RigObservation& obs = problem.observations[static_cast<std::size_t>(o)];
    if (obs.camera == camera) return std::numeric_limits<std::size_t>::max();
    if (obs.camera == problem.master) return std::numeric_limits<std::size_t>::max() - 1;
    return obs.ids.size();
  };
  std::stable_sort(views->begin(), views->end(), [&](int a, int b) { return rank(a) > rank(b); });
  if (views->size() > kBoardViews + 1) views->resize(kBoardViews + 1);
}

}  // namespace

CameraMove find_camera_step(const std::vector<SetCameraPose>& sequence, const Pose& reference,
                            const CameraMoveOptions& options) {
  CameraMove best;
  const std::size_t S = sequence.size();
  if (S < static_cast<std::size_t>(2 * options.min_sets)) return best;
  std::vector<Mat6> W(S);
  for (std::size_t s = 0; s < S; ++s) W[s] = sequence[s].covariance.ldlt().solve(Mat6::Identity());
  const Eigen::MatrixXd D = pair_distances(sequence);
  Split top;
  std::size_t top_m = 0;
  for (std::size_t m = static_cast<std::size_t>(options.min_sets); m + options.min_sets <= S; ++m) {
    const Split split = test_split(sequence, W, D, m, options);
    if (split.statistic > top.statistic) {
      top = split;
      top_m = m;
    }
  }
  if (top_m == 0) return best;
  // A set at the step can be left out as an outlier of the side it was tested on, which makes
  // neighbouring splits equal; the boundary goes where the sets themselves change sides.
  auto closer_to_right = [&](std::size_t s) {
    return chi2(sequence[s], W[s], top.right.mean) < chi2(sequence[s], W[s], top.left.mean);
  };
  std::size_t m = top_m;
  while (m > 1 && closer_to_right(m - 1)) --m;
  while (m + 1 < S && !closer_to_right(m)) ++m;
  best.last_set_before = sequence[m - 1].set;
  best.first_set_after = sequence[m].set;
  best.sets_before = top.left.count;
  best.sets_after = top.right.count;
  best.statistic = top.statistic;
  const Pose before = tangent_pose(top.left.mean, reference), after = tangent_pose(top.right.mean, reference);
  best.translation_mm = (before.inverse().t - after.inverse().t).norm();
  best.rotation_deg = rotation_distance_deg(before.R, after.R);
  return best;
}

std::vector<SetCameraPose> set_camera_poses(const RigProblem& problem, const RigState& state,
                                            bool model_refraction, int camera, const PixelErrorModel& errors,
                                            const std::vector<bool>& skip_view) {
  std::vector<SetCameraPose> out;
  const Pose& reference = state.camera_from_master[camera];
  std::vector<std::vector<int>> views_of_set(state.set_ids.size());
  for (std::size_t o = 0; o < problem.observations.size(); ++o) {
    const RigObservation& obs = problem.observations[o];
    const int sp = state.set_position(obs.set);
    if (sp < 0 || (obs.camera != camera && !skip_view.empty() && skip_view[o])) continue;
    views_of_set[static_cast<std::size_t>(sp)].push_back(static_cast<int>(o));
  }
  for (std::size_t sp = 0; sp < views_of_set.size(); ++sp) {
    std::vector<int> views = views_of_set[sp];
    const auto own = std::find_if(views.begin(), views.end(), [&](int o) {
      return problem.observations[static_cast<std::size_t>(o)].camera == camera;
    });
    if (own == views.end() || views.size() < 2) continue;
    keep_board_views(problem, camera, &views);
    const SetPoseFit fit = fit_set_pose(problem, state, model_refraction, views, camera);
    if (!fit.ok) continue;
    const double sigma = errors.noise_px, tau = errors.view_field_px;
    out.push_back(tangent_measurement(
        state.set_ids[sp], fit.camera_from_master,
        sigma * sigma * fit.camera_covariance + tau * tau * fit.camera_covariance_field, reference));
  }
  return out;
}

std::vector<CameraMove> detect_camera_moves(const RigProblem& problem, const RigState& state,
                                            bool model_refraction, const PixelErrorModel& errors,
                                            const std::vector<bool>& skip_view,
                                            const CameraMoveOptions& options) {
  std::vector<CameraMove> moves;
  std::vector<bool> skip = skip_view;
  skip.resize(problem.observations.size(), false);
  std::vector<bool> moved(problem.cameras.size(), false);
  for (;;) {
    CameraMove top;
    for (int c = 0; c < static_cast<int>(problem.cameras.size()); ++c) {
      if (c == problem.master || moved[static_cast<std::size_t>(c)]) continue;
      const std::vector<SetCameraPose> seq =
          set_camera_poses(problem, state, model_refraction, c, errors, skip);
      CameraMove step = find_camera_step(seq, state.camera_from_master[c], options);
      if (step.statistic > top.statistic) {
        top = step;
        top.camera = c;
      }
    }
    if (top.statistic <= options.threshold) break;
    moves.push_back(top);
    moved[static_cast<std::size_t>(top.camera)] = true;
    for (std::size_t o = 0; o < problem.observations.size(); ++o) {
      if (problem.observations[o].camera == top.camera) skip[o] = true;
    }
  }
  std::sort(moves.begin(), moves.end(),
            [](const CameraMove& a, const CameraMove& b) { return a.camera < b.camera; });
  return moves;
}

std::string describe_camera_move(const RigProblem& problem, const CameraMove& move) {
  char text[256];
  std::snprintf(text, sizeof text,
                "%s moved between sets %d and %d: %.3f mm, %.3f deg (T = %.0f; %d sets before, %d after)",
                problem.cameras[move.camera].name.c_str(), move.last_set_before, move.first_set_after,
                move.translation_mm, move.rotation_deg, move.statistic, move.sets_before, move.sets_after);
  return text;
}

}  // namespace rigcal
