#include "rigcal/calib/solve/rig_initialization.h"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <opencv2/calib3d.hpp>
#include <queue>
#include <set>
#include <sstream>

#include "rigcal/calib/formats/string_join.h"

namespace rigcal {
namespace {

Eigen::Matrix3d project_to_rotation(const Eigen::Matrix3d& M) {
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0) D(2, 2) = -1;
  return svd.matrixU() * D * svd.matrixV().transpose();
}

Eigen::Matrix3d chordal_mean(const std::vector<Eigen::Matrix3d>& rotations) {
  Eigen::Matrix3d sum = Eigen::Matrix3d::Zero();
  for (const auto& R : rotations) sum += R;
  return project_to_rotation(sum);
}

// A robustly averaged relative pose, from the per-set estimates of one camera pair.
Pose robust_pose_mean(const std::vector<Pose>& poses) {
  std::vector<Eigen::Matrix3d> rotations;
  std::vector<Eigen::Vector3d> translations;
  for (const Pose& p : poses) {
    rotations.push_back(p.R);
    translations.push_back(p.t);
  }
  return {robust_rotation_mean(rotations), component_median(translations)};
}

}  // namespace

Eigen::Matrix3d robust_rotation_mean(const std::vector<Eigen::Matrix3d>& rotations) {
  if (rotations.empty()) return Eigen::Matrix3d::Identity();
  const Eigen::Matrix3d first = chordal_mean(rotations);
  std::vector<double> dist;
  for (const auto& R : rotations) dist.push_back(rotation_distance_deg(first, R));
  const double m = median(dist);
  std::vector<double> dev;
  for (double x : dist) dev.push_back(std::abs(x - m));
  const double mad = median(dev);
  std::vector<Eigen::Matrix3d> kept;
  for (std::size_t k = 0; k < rotations.size(); ++k) {
    if (std::abs(dist[k] - m) <= 3 * mad + 1e-12) kept.push_back(rotations[k]);
  }
  return chordal_mean(kept);
}

double median(std::vector<double> v) {
  const std::size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + mid, v.end());
  double m = v[mid];
  if (v.size() % 2 == 0) m = 0.5 * (m + *std::max_element(v.begin(), v.begin() + mid));
  return m;
}

Eigen::Vector3d component_median(std::vector<Eigen::Vector3d> vectors) {
  if (vectors.empty()) return Eigen::Vector3d::Zero();
  Eigen::Vector3d out;
  for (int c = 0; c < 3; ++c) {
    std::vector<double> v;
    for (const auto& x : vectors) v.push_back(x(c));
    out(c) = median(v);
  }
  return out;
}

namespace {

// Step 1 for one view; false (with a warning) when PnP fails.
bool pnp_view(const RigProblem& problem, const RigObservation& obs, const std::string& set_name,
              ViewPose* out, std::vector<std::string>* warnings) {
  const RigCamera& cam = problem.cameras[obs.camera];
  std::vector<cv::Point3d> object;
  std::vector<cv::Point2d> normalized;
  bool undistorted = true;
  for (std::size_t k = 0; k < obs.ids.size(); ++k) {
    const Eigen::Vector3d P = problem.board.corner(obs.ids[k]);
    Eigen::Vector2d xn;
    if (!pixel_to_normalized(cam.intrinsics.p.data(), obs.pixels[k], &xn)) {
      undistorted = false;
      break;
    }
    object.emplace_back(P.x(), P.y(), P.z());
    normalized.emplace_back(xn.x(), xn.y());
  }
  std::ostringstream where;
  where << set_name << " " << obs.set << ", camera " << cam.name;
  if (!undistorted) {
    if (warnings) warnings->push_back(where.str() + ": corners could not be undistorted; view skipped");
    return false;
  }
  // Planar target: both IPPE solutions (one of them can be a mirror-like wrong pose, e.g. for a
  // symmetric view), scored by the pixel residual; Levenberg-Marquardt only when neither fits,
  // since it costs seven times IPPE and the bundle adjustment refines anyway.
  const cv::Mat I = cv::Mat::eye(3, 3, CV_64F);
  std::vector<Pose> candidates;
  auto add_candidates = [&](const std::vector<cv::Mat>& rvecs, const std::vector<cv::Mat>& tvecs) {
    for (std::size_t c = 0; c < rvecs.size(); ++c) {
      const cv::Mat r = rvecs[c].reshape(1, 3), t = tvecs[c].reshape(1, 3);
      Pose pose{angle_axis_to_rotation(Eigen::Vector3d(r.at<double>(0), r.at<double>(1), r.at<double>(2))),
                Eigen::Vector3d(t.at<double>(0), t.at<double>(1), t.at<double>(2))};
      if (pose.R.allFinite() && pose.t.allFinite()) candidates.push_back(pose);
    }
  };
  auto pixel_rms = [&](const Pose& pose) {
    double sum = 0;
    int count = 0;
    for (std::size_t k = 0; k < obs.ids.size(); ++k) {
      Eigen::Vector2d px;
      if (!project_camera_point<double>(cam.intrinsics.p.data(), pose * problem.board.corner(obs.ids[k]),
                                        &px)) {
        return std::numeric_limits<double>::infinity();
      }
      sum += (px - obs.pixels[k]).squaredNorm();
      ++count;
    }
    return std::sqrt(sum / count);
  };
  ViewPose view;
  view.set = obs.set;
  view.camera = obs.camera;
  view.rms_px = std::numeric_limits<double>::infinity();
  auto pick = [&]() {
    for (const Pose& c : candidates) {
      const double rms = pixel_rms(c);
      if (rms < view.rms_px) {
        view.rms_px = rms;
        view.camera_from_board = c;
      }
    }
  };
  try {
    std::vector<cv::Mat> rvecs, tvecs;
    cv::solvePnPGeneric(object, normalized, I, cv::noArray(), rvecs, tvecs, false, cv::SOLVEPNP_IPPE);
    add_candidates(rvecs, tvecs);
    pick();
    if (!(view.rms_px < 5.0)) {
      std::vector<cv::Mat> rv, tv;
      cv::solvePnPGeneric(object, normalized, I, cv::noArray(), rv, tv, false, cv::SOLVEPNP_ITERATIVE);
      for (std::size_t c = 0; c < rv.size(); ++c)
        cv::solvePnPRefineLM(object, normalized, I, cv::noArray(), rv[c], tv[c]);
      candidates.clear();
      add_candidates(rv, tv);
      pick();
    }
  } catch (const cv::Exception&) {
    candidates.clear();
  }
  if (!std::isfinite(view.rms_px)) {
    if (warnings)
      warnings->push_back(where.str() + ": PnP failed or put the board behind the camera; view skipped");
    return false;
  }
  *out = view;
  return true;
}

}  // namespace

std::vector<ViewPose> pnp_views(const RigProblem& problem, std::vector<std::string>* warnings) {
  std::vector<ViewPose> views;
  for (const RigObservation& obs : problem.observations) {
    ViewPose view;
    if (obs.ids.size() >= 4 && pnp_view(problem, obs, "set", &view, warnings)) views.push_back(view);
  }
  return views;
}

RigState initialize_rig(const RigProblem& problem, std::vector<std::string>* warnings) {
  validate_rig_problem(problem);
  const int num_cameras = static_cast<int>(problem.cameras.size());
  const std::vector<ViewPose> views = pnp_views(problem, warnings);

  // views_of[camera][set] = board -> camera
  std::vector<std::map<int, Pose>> views_of(num_cameras);
  std::vector<std::map<int, double>> rms_of(num_cameras);
  for (const ViewPose& v : views) {
    views_of[v.camera][v.set] = v.camera_from_board;
    rms_of[v.camera][v.set] = v.rms_px;
  }
  std::vector<std::string> no_views;
  for (int k = 0; k < num_cameras; ++k) {
    if (views_of[k].empty()) no_views.push_back(problem.cameras[k].name);
  }
  if (!no_views.empty()) {
    throw RigCalibrationError(RigErrorKind::kInitialisationFailed,
                              "PnP failed for every view of camera(s) " + join(no_views), no_views);
  }

  // Relative pose of every camera pair with common sets: eq. (12), and eq. (13) with R' = I,
  // T' = 0 (rig_initialization.h): X_b = T_b,i T_a,i^-1 X_a for every common set i.
  struct Edge {
    int a, b;
    std::vector<Pose> b_from_a;
  };
  std::vector<Edge> edges;
  for (int a = 0; a < num_cameras; ++a) {
    for (int b = 0; b < num_cameras; ++b) {
      if (a == b) continue;
      Edge e{a, b, {}};
      for (const auto& [set, Ta] : views_of[a]) {
        const auto it = views_of[b].find(set);
        if (it != views_of[b].end()) e.b_from_a.push_back(it->second * Ta.inverse());
      }
      if (!e.b_from_a.empty()) edges.push_back(std::move(e));
    }
  }

  // Spanning tree from the master, most co-observed pairs first (Prim on the set counts).
  RigState state;
  state.camera_from_master.assign(num_cameras, Pose{});
  std::vector<bool> placed(num_cameras, false);
  placed[problem.master] = true;
  for (int added = 1; added < num_cameras; ++added) {
    const Edge* best = nullptr;
    for (const Edge& e : edges) {
      if (placed[e.a] && !placed[e.b] && (!best || e.b_from_a.size() > best->b_from_a.size())) best = &e;
    }
    if (!best) break;  // validate_rig_problem has ruled this out; PnP failures may still cut the graph
    state.camera_from_master[best->b] = robust_pose_mean(best->b_from_a) * state.camera_from_master[best->a];
    placed[best->b] = true;
  }
  std::vector<std::string> unplaced;
  for (int k = 0; k < num_cameras; ++k) {
    if (!placed[k]) unplaced.push_back(problem.cameras[k].name);
  }
  if (!unplaced.empty()) {
    throw RigCalibrationError(
        RigErrorKind::kDisconnected,
        "after PnP, camera(s) " + join(unplaced) + " share no usable set with the rest of the rig", unplaced);
  }

  // Board pose per set: from the master when it saw the set, else from the camera that saw it
  // with the lowest PnP residual, carried into the master frame.
  std::set<int> set_ids;
  for (const RigObservation& obs : problem.observations) set_ids.insert(obs.set);
  for (int set : set_ids) {
    int best = -1;
    double best_rms = 0;
    for (int k = 0; k < num_cameras; ++k) {
      const auto it = views_of[k].find(set);
      if (it == views_of[k].end()) continue;
      const double rms = rms_of[k][set];
      if (k == problem.master) {
        best = k;
        break;
      }
      if (best < 0 || rms < best_rms) {
        best = k;
        best_rms = rms;
      }
    }
    if (best < 0) {
      if (warnings)
        warnings->push_back("set " + std::to_string(set) + ": no camera has a usable view; set skipped");
      continue;
    }
    state.set_ids.push_back(set);
    state.master_from_board.push_back(state.camera_from_master[best].inverse() * views_of[best][set]);
  }
  state.index = problem.glass.index;
  state.thickness_mm = problem.glass.thickness_mm;
  for (const RigCamera& cam : problem.cameras) state.intrinsics.push_back(cam.intrinsics);
  // Intrinsic sets: their own board -> camera, no rig involved.
  for (const RigObservation& obs : problem.intrinsic_observations) {
    ViewPose view;
    const bool ok = obs.ids.size() >= 4 && pnp_view(problem, obs, "intrinsic set", &view, warnings);
    state.intrinsic_camera_from_board.push_back(
        ok ? view.camera_from_board
           : Pose{Eigen::Matrix3d::Identity(),
                  Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN())});
  }
  return state;
}

}  // namespace rigcal
