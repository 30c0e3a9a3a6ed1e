#include "rigcal/calib/experiment/experiment.h"

#include <ceres/jet.h>
#include <ceres/rotation.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <stdexcept>

#include "rigcal/calib/formats/string_join.h"
#include "rigcal/calib/geometry/angles.h"
#include "rigcal/calib/geometry/camera_model.h"
#include "rigcal/calib/geometry/pose.h"
#include "rigcal/calib/geometry/refractive_projection.h"
#include "rigcal/calib/sim/sim_random.h"
#include "rigcal/calib/solve/rig_calibration.h"

namespace rigcal {
namespace {

constexpr int kWidth = 2592;
constexpr int kHeight = 2048;
constexpr int kCols = 14;
constexpr int kRows = 13;
constexpr double kSquareMm = 12.0;
constexpr double kThicknessMm = 4.0;
constexpr double kIndex = 1.5;
constexpr double kAttitudeSpreadDeg = 15.0;
constexpr double kMinDistanceMm = 300.0;
constexpr double kMaxDistanceMm = 400.0;
// Half baseline of a camera pair and the distance at which its optical axes meet.
constexpr double kHalfBaselineMm = 75.0;
constexpr double kConvergenceMm = 350.0;

enum class Kind { kOneBackFixedN, kOneBackEstimatedN, kTwoBack, kFourCameras, kPinholeBaseline };

struct Spec {
  const char* name;
  const char* description;
  Kind kind;
};

const Spec kSpecs[] = {
    {"one_back_fixed_n", "one back camera, n fixed at the truth (paper Fig. 6)", Kind::kOneBackFixedN},
    {"one_back_estimated_n", "one back camera, n estimated (paper Fig. 7)", Kind::kOneBackEstimatedN},
    {"two_back", "two back cameras, n estimated (paper Fig. 8)", Kind::kTwoBack},
    {"four_cameras", "two front and two back cameras, n estimated", Kind::kFourCameras},
    {"pinhole_baseline", "the four_cameras data solved with refraction ignored (d = 0)",
     Kind::kPinholeBaseline},
};

bool one_camera(Kind k) { return k == Kind::kOneBackFixedN || k == Kind::kOneBackEstimatedN; }
bool estimates_index(Kind k) { return k != Kind::kOneBackFixedN && k != Kind::kPinholeBaseline; }
bool models_refraction(Kind k) { return k != Kind::kPinholeBaseline; }
// pinhole_baseline solves exactly the four_cameras data.
std::uint64_t data_stream(Kind k) {
  return static_cast<std::uint64_t>(k == Kind::kPinholeBaseline ? Kind::kFourCameras : k);
}

Eigen::Matrix3d rot(const Eigen::Vector3d& axis, double deg) {
  return Eigen::AngleAxisd(deg * kDeg, axis).toRotationMatrix();
}

CameraIntrinsics paper_camera() {
  CameraIntrinsics c;
  c.p = {2604.0, 2604.0, 1296.5, 1024.5, 0, 0, 0, 0, 0, 0};
  c.width = kWidth;
  c.height = kHeight;
  return c;
}

// A camera at centre C (reference coordinates) with rotation R: X_cam = R (X_ref - C).
Pose camera_at(const Eigen::Vector3d& C, const Eigen::Matrix3d& R) { return {R, -(R * C)}; }

struct RigTruth {
  std::vector<RigCamera> cameras;
  std::vector<Pose> camera_from_master;
  Pose master_from_reference;  // the frame the board attitude is drawn in
  double nominal_alpha_deg = 180;
};

RigTruth make_rig(Kind kind) {
  RigTruth rig;
  const CameraIntrinsics K = paper_camera();
  std::vector<Pose> from_reference;
  std::vector<Side> sides;
  const double toe_in_deg = std::atan(kHalfBaselineMm / kConvergenceMm) / kDeg;
  if (one_camera(kind)) {
    from_reference = {Pose{}};
    sides = {Side::kBack};
  } else if (kind == Kind::kTwoBack) {
    // A horizontal pair, axes meeting at 350 mm, both looking through the glass.
    from_reference = {camera_at({-kHalfBaselineMm, 0, 0}, rot(Eigen::Vector3d::UnitY(), -toe_in_deg)),
                      camera_at({kHalfBaselineMm, 0, 0}, rot(Eigen::Vector3d::UnitY(), toe_in_deg))};
    sides = {Side::kBack, Side::kBack};
  } else {
    // A horizontal front pair and, facing it across the board, a vertical back pair (so that no
    // relative rotation is exactly 180 deg, where the angle-axis error is ill-defined).
    rig.nominal_alpha_deg = 0;
    const Pose back_from_front = camera_at({0, 0, 2 * kConvergenceMm}, rot(Eigen::Vector3d::UnitY(), 180));
    from_reference = {
        camera_at({-kHalfBaselineMm, 0, 0}, rot(Eigen::Vector3d::UnitY(), -toe_in_deg)),
        camera_at({kHalfBaselineMm, 0, 0}, rot(Eigen::Vector3d::UnitY(), toe_in_deg)),
        camera_at({0, -kHalfBaselineMm, 0}, rot(Eigen::Vector3d::UnitX(), toe_in_deg)) * back_from_front,
        camera_at({0, kHalfBaselineMm, 0}, rot(Eigen::Vector3d::UnitX(), -toe_in_deg)) * back_from_front};
    sides = {Side::kFront, Side::kFront, Side::kBack, Side::kBack};
  }
  for (size_t k = 0; k < from_reference.size(); ++k) {
    rig.cameras.push_back({"cam" + std::to_string(k + 1), sides[k], K});
    rig.camera_from_master.push_back(from_reference[k] * from_reference[0].inverse());
  }
  rig.master_from_reference = from_reference[0];
  return rig;
}

RigBoard paper_board() { return {kCols, kRows, kSquareMm}; }

bool project(const RigCamera& cam, const Pose& camera_from_board, bool refraction, const Eigen::Vector3d& P,
             Eigen::Vector2d* px) {
  const CameraFromBoard<double> b2c =
      make_camera_from_board<double>(camera_from_board.R, camera_from_board.t);
  return project_board_point<double>(cam.intrinsics.p.data(), b2c, cam.side, kIndex,
                                     refraction ? kThicknessMm : 0.0, P, px);
}

// The board attitude of section 4.1 in the reference frame (see experiment.h), centre on the
// optical axis (within ~2 deg) at 300-400 mm.
Pose draw_board_pose(SimRng& rng, double nominal_alpha_deg) {
  const double spread = kAttitudeSpreadDeg;
  const double alpha = nominal_alpha_deg + rng.uniform(-spread, spread);
  const double beta = 90.0 + rng.uniform(-spread, spread);
  const double gamma = rng.uniform(-spread, spread);
  const Eigen::Matrix3d R = rot(Eigen::Vector3d::UnitZ(), beta) * rot(Eigen::Vector3d::UnitY(), gamma) *
                            rot(Eigen::Vector3d::UnitX(), alpha);
  const double distance = rng.uniform(kMinDistanceMm, kMaxDistanceMm);
  const Eigen::Vector3d dir =
      Eigen::Vector3d(rng.uniform(-0.04, 0.04), rng.uniform(-0.04, 0.04), 1).normalized();
  const Eigen::Vector3d centre((kCols - 1) * kSquareMm / 2, (kRows - 1) * kSquareMm / 2, 0);
  return {R, distance * dir - R * centre};
}

struct TrialData {
  std::vector<Pose> master_from_board;               // per set
  std::vector<std::vector<Eigen::Vector2d>> pixels;  // [set * cameras + camera][corner], exact
};

TrialData make_trial(const RigTruth& rig, int views, SimRng& rng) {
  const RigBoard board = paper_board();
  TrialData data;
  int attempts = 0;
  while (static_cast<int>(data.master_from_board.size()) < views) {
    if (++attempts > 1000 * views)
      throw std::logic_error("experiment: cannot place the board in every camera's view");
    const Pose master_from_board = rig.master_from_reference * draw_board_pose(rng, rig.nominal_alpha_deg);
    std::vector<std::vector<Eigen::Vector2d>> set_pixels;
    bool visible = true;
    for (size_t k = 0; k < rig.cameras.size() && visible; ++k) {
      const Pose b2c = rig.camera_from_master[k] * master_from_board;
      std::vector<Eigen::Vector2d> px(board.num_corners());
      for (int id = 0; id < board.num_corners() && visible; ++id) {
        visible = project(rig.cameras[k], b2c, true, board.corner(id), &px[id]) && px[id](0) >= 0 &&
                  px[id](1) >= 0 && px[id](0) <= kWidth - 1 && px[id](1) <= kHeight - 1;
      }
      set_pixels.push_back(std::move(px));
    }
    if (!visible) continue;
    data.master_from_board.push_back(master_from_board);
    for (auto& px : set_pixels) data.pixels.push_back(std::move(px));
  }
  return data;
}

// Predicted covariance at the truth, per pixel of noise: the inverse of J^T J over all board
// poses, non-master camera poses and n, in the error coordinates used for the trials (rotation
// as a left perturbation R = exp(w) R_true, translation additive).
struct Prediction {
  bool valid = false;
  std::vector<double> rot_var;    // per error unit, trace of the rotation block (rad^2)
  std::vector<double> trans_var;  // per error unit, trace of the translation block (mm^2)
  double index_var = 0;
};

using Jet13 = ceres::Jet<double, 13>;

Prediction predict(const RigTruth& rig, const TrialData& data, bool refraction, bool estimate_n,
                   bool per_view) {
  const RigBoard board = paper_board();
  const int sets = static_cast<int>(data.master_from_board.size());
  const int ncam = static_cast<int>(rig.cameras.size());
  const int nparam = 6 * sets + 6 * (ncam - 1) + (estimate_n ? 1 : 0);
  Eigen::MatrixXd info = Eigen::MatrixXd::Zero(nparam, nparam);
  const auto perturbed = [](const Pose& p, int offset, Eigen::Matrix<Jet13, 3, 3>* R,
                            Eigen::Matrix<Jet13, 3, 1>* t) {
    Jet13 w[3];
    for (int i = 0; i < 3; ++i) w[i] = Jet13(0.0, offset + i);
    Eigen::Matrix<Jet13, 3, 3> dR;
    ceres::AngleAxisToRotationMatrix(w, ceres::ColumnMajorAdapter3x3(dR.data()));
    *R = dR * p.R.cast<Jet13>();
    for (int i = 0; i < 3; ++i) (*t)(i) = Jet13(p.t(i), offset + 3 + i);
  };
  for (int s = 0; s < sets; ++s) {
    Eigen::Matrix<Jet13, 3, 3> Rs;
    Eigen::Matrix<Jet13, 3, 1> ts;
    perturbed(data.master_from_board[s], 0, &Rs, &ts);
    for (int k = 0; k < ncam; ++k) {
      Eigen::Matrix<Jet13, 3, 3> Rk = rig.camera_from_master[k].R.cast<Jet13>();
      Eigen::Matrix<Jet13, 3, 1> tk = rig.camera_from_master[k].t.cast<Jet13>();
      if (k != 0) perturbed(rig.camera_from_master[k], 6, &Rk, &tk);
      const CameraFromBoard<Jet13> b2c = make_camera_from_board<Jet13>(Rk * Rs, Rk * ts + tk);
      Jet13 intr[kNumIntrinsics];
      for (int i = 0; i < kNumIntrinsics; ++i) intr[i] = Jet13(rig.cameras[k].intrinsics.p[i]);
      const Jet13 n(kIndex, 12);
      const Jet13 d(refraction ? kThicknessMm : 0.0);
      Eigen::Matrix<double, 13, 13> local = Eigen::Matrix<double, 13, 13>::Zero();
      for (int id = 0; id < board.num_corners(); ++id) {
        Eigen::Matrix<Jet13, 2, 1> px;
        if (!project_board_point<Jet13>(intr, b2c, rig.cameras[k].side, n, d, board.corner(id).cast<Jet13>(),
                                        &px)) {
          return {};
        }
        for (int r = 0; r < 2; ++r) local.selfadjointView<Eigen::Lower>().rankUpdate(px(r).v);
      }
      local = local.selfadjointView<Eigen::Lower>();
      std::vector<int> map(13, -1);
      for (int i = 0; i < 6; ++i) map[i] = 6 * s + i;
      if (k != 0) {
        for (int i = 0; i < 6; ++i) map[6 + i] = 6 * sets + 6 * (k - 1) + i;
      }
      if (estimate_n) map[12] = nparam - 1;
      for (int a = 0; a < 13; ++a) {
        if (map[a] < 0) continue;
        for (int b = 0; b < 13; ++b) {
          if (map[b] >= 0) info(map[a], map[b]) += local(a, b);
        }
      }
    }
  }
  const Eigen::LLT<Eigen::MatrixXd> llt(info);
  if (llt.info() != Eigen::Success) return {};
  const Eigen::MatrixXd cov = llt.solve(Eigen::MatrixXd::Identity(nparam, nparam));
  Prediction p;
  p.valid = cov.allFinite();
  const int units = per_view ? sets : ncam - 1;
  for (int u = 0; u < units; ++u) {
    const int o = per_view ? 6 * u : 6 * sets + 6 * u;
    p.rot_var.push_back(cov.block<3, 3>(o, o).trace());
    p.trans_var.push_back(cov.block<3, 3>(o + 3, o + 3).trace());
  }
  if (estimate_n) p.index_var = cov(nparam - 1, nparam - 1);
  return p;
}

// The Rodrigues vector of R closest to `near`: the angle-axis of R is ambiguous at pi.
Eigen::Vector3d rodrigues_near(const Eigen::Matrix3d& R, const Eigen::Vector3d& near) {
  const Eigen::Vector3d v = rotation_to_angle_axis(R);
  const double a = v.norm();
  if (a < 1e-12) return v;
  const Eigen::Vector3d alt = v - (2 * M_PI / a) * v;
  return (alt - near).norm() < (v - near).norm() ? alt : v;
}

struct UnitError {
  Eigen::Vector3d w = Eigen::Vector3d::Zero();   // log(R_est R_true^T), rad
  Eigen::Vector3d dt = Eigen::Vector3d::Zero();  // mm
  double rel_rot = 0;
  double rel_trans = 0;
};

struct LevelOutcome {
  bool ok = false;
  std::vector<UnitError> units;
  double dn = 0;
};

UnitError unit_error(const Pose& est, const Pose& truth) {
  UnitError e;
  e.w = rotation_to_angle_axis(est.R * truth.R.transpose());
  e.dt = est.t - truth.t;
  const Eigen::Vector3d v_true = rotation_to_angle_axis(truth.R);
  e.rel_rot = (rodrigues_near(est.R, v_true) - v_true).norm() / v_true.norm();
  e.rel_trans = e.dt.norm() / truth.t.norm();
  return e;
}

struct TrialOutcome {
  Prediction prediction;
  std::vector<LevelOutcome> levels;
};

TrialOutcome run_trial(Kind kind, const RigTruth& rig, const ExperimentOptions& opt, int trial) {
  const std::uint64_t trial_seed =
      mix_seed(mix_seed(opt.seed, data_stream(kind)), static_cast<std::uint64_t>(trial));
  SimRng geometry_rng(trial_seed);
  const TrialData data = make_trial(rig, opt.views, geometry_rng);
  const bool per_view = one_camera(kind);
  TrialOutcome out;
  out.prediction = predict(rig, data, models_refraction(kind), estimates_index(kind), per_view);

  RigProblem problem;
  problem.cameras = rig.cameras;
  problem.master = 0;
  problem.board = paper_board();
  problem.glass.thickness_mm = kThicknessMm;
  problem.glass.estimate_index = estimates_index(kind);
  problem.glass.index = estimates_index(kind) ? opt.index_start : kIndex;
  problem.glass.estimate_thickness = false;
  const int ncam = static_cast<int>(rig.cameras.size());
  RigSolveOptions so;
  so.model_refraction = models_refraction(kind);
  so.loss = RobustLossKind::kNone;
  so.outlier_sigmas = 0;  // Gaussian noise only: the plain maximum-likelihood estimate
  so.compute_covariance = false;
  so.num_threads = 1;
  // Where n is barely determined (one or two far-side cameras) the cost has a flat valley along
  // which Gauss-Newton converges only linearly (1 trial in ~900 needed over 100 iterations): let it
  // finish instead of counting the trial as failed.
  so.max_iterations = 1000;

  for (size_t level = 0; level < opt.noise_px.size(); ++level) {
    SimRng noise_rng(mix_seed(trial_seed, 1 + level));
    const double sigma = opt.noise_px[level];
    problem.observations.clear();
    for (int s = 0; s < opt.views; ++s) {
      for (int k = 0; k < ncam; ++k) {
        RigObservation obs;
        obs.set = s;
        obs.camera = k;
        for (int id = 0; id < problem.board.num_corners(); ++id) {
          obs.ids.push_back(id);
          const double du = noise_rng.normal(), dv = noise_rng.normal();
          obs.pixels.push_back(data.pixels[s * ncam + k][id] + sigma * Eigen::Vector2d(du, dv));
        }
        problem.observations.push_back(std::move(obs));
      }
    }
    LevelOutcome lo;
    try {
      const RigSolution sol = calibrate_rig(problem, so);
      lo.ok = sol.converged;
      if (per_view) {
        for (int s = 0; s < opt.views; ++s) {
          const int pos = sol.state.set_position(s);
          if (pos < 0) {
            lo.ok = false;
            break;
          }
          lo.units.push_back(unit_error(sol.state.master_from_board[pos], data.master_from_board[s]));
        }
      } else {
        for (int k = 1; k < ncam; ++k) {
          lo.units.push_back(unit_error(sol.state.camera_from_master[k], rig.camera_from_master[k]));
        }
      }
      lo.dn = estimates_index(kind) ? sol.state.index - kIndex : 0.0;
    } catch (const std::exception&) {
      lo.ok = false;
    }
    out.levels.push_back(std::move(lo));
  }
  return out;
}

ExperimentRow aggregate(const std::vector<TrialOutcome>& trials, size_t level, double sigma,
                        bool per_camera) {
  ExperimentRow row;
  row.noise_px = sigma;
  size_t units = 0;
  for (const auto& t : trials) units = std::max(units, t.levels[level].units.size());
  std::vector<Eigen::Vector3d> mean_w(units, Eigen::Vector3d::Zero()), mean_t(units, Eigen::Vector3d::Zero());
  double sum_w2 = 0, sum_t2 = 0, sum_dn2 = 0, sum_dn = 0, sum_rel_r = 0, sum_rel_t = 0;
  double pred_r = 0, pred_t = 0, pred_n = 0;
  int ok = 0, pred_count = 0;
  for (const auto& t : trials) {
    const LevelOutcome& lo = t.levels[level];
    if (!lo.ok || lo.units.size() != units) {
      ++row.failed_trials;
      continue;
    }
    ++ok;
    for (size_t u = 0; u < units; ++u) {
      const UnitError& e = lo.units[u];
      sum_w2 += e.w.squaredNorm();
      sum_t2 += e.dt.squaredNorm();
      sum_rel_r += e.rel_rot;
      sum_rel_t += e.rel_trans;
      mean_w[u] += e.w;
      mean_t[u] += e.dt;
    }
    sum_dn2 += lo.dn * lo.dn;
    sum_dn += lo.dn;
    if (t.prediction.valid) {
      ++pred_count;
      for (size_t u = 0; u < units && u < t.prediction.rot_var.size(); ++u) {
        pred_r += t.prediction.rot_var[u];
        pred_t += t.prediction.trans_var[u];
      }
      pred_n += t.prediction.index_var;
    }
  }
  if (ok == 0 || units == 0) return row;
  const double n_unit = static_cast<double>(ok) * static_cast<double>(units);
  row.rel_rot_err = sum_rel_r / n_unit;
  row.rel_trans_err = sum_rel_t / n_unit;
  row.rms = {std::sqrt(sum_w2 / n_unit) / kDeg, std::sqrt(sum_t2 / n_unit), std::sqrt(sum_dn2 / ok)};
  if (pred_count > 0) {
    const double n_pred = static_cast<double>(pred_count) * static_cast<double>(units);
    row.crb = {sigma * std::sqrt(pred_r / n_pred) / kDeg, sigma * std::sqrt(pred_t / n_pred),
               sigma * std::sqrt(pred_n / pred_count)};
  }
  double bias_w2 = 0, bias_t2 = 0;
  for (size_t u = 0; u < units; ++u) {
    bias_w2 += (mean_w[u] / ok).squaredNorm();
    bias_t2 += (mean_t[u] / ok).squaredNorm();
  }
  row.bias = {std::sqrt(bias_w2 / units) / kDeg, std::sqrt(bias_t2 / units), std::abs(sum_dn / ok)};
  if (per_camera) {
    for (size_t u = 0; u < units; ++u) {
      double w2 = 0, t2 = 0;
      for (const auto& t : trials) {
        const LevelOutcome& lo = t.levels[level];
        if (!lo.ok || lo.units.size() != units) continue;
        w2 += lo.units[u].w.squaredNorm();
        t2 += lo.units[u].dt.squaredNorm();
      }
      row.unit_rms.push_back({std::sqrt(w2 / ok) / kDeg, std::sqrt(t2 / ok), row.rms.n_err});
      row.unit_bias.push_back({(mean_w[u] / ok).norm() / kDeg, (mean_t[u] / ok).norm(), row.bias.n_err});
    }
  }
  return row;
}

const Spec& find_spec(const std::string& name) {
  for (const Spec& s : kSpecs) {
    if (name == s.name) return s;
  }
  throw std::invalid_argument("unknown experiment scenario '" + name +
                              "' (known: " + join(experiment_scenario_names()) + ")");
}

}  // namespace

std::vector<std::string> experiment_scenario_names() {
  std::vector<std::string> names;
  for (const Spec& s : kSpecs) names.emplace_back(s.name);
  return names;
}

ExperimentResult run_experiment(const ExperimentOptions& options) {
  if (options.trials < 1) throw std::invalid_argument("experiment: --trials must be >= 1");
  if (options.views < 3) throw std::invalid_argument("experiment: --views must be >= 3");
  if (options.threads < 0) throw std::invalid_argument("experiment: --threads must be >= 0");
  if (options.noise_px.empty()) throw std::invalid_argument("experiment: no noise levels");
  for (double s : options.noise_px) {
    if (!(s >= 0) || !std::isfinite(s))
      throw std::invalid_argument("experiment: noise levels must be finite and >= 0");
  }
  const std::vector<std::string> names =
      options.scenarios.empty() ? experiment_scenario_names() : options.scenarios;
  std::vector<const Spec*> specs;
  for (const auto& n : names) specs.push_back(&find_spec(n));

  const auto start = std::chrono::steady_clock::now();
  ExperimentResult result;
  result.trials = options.trials;
  result.views = options.views;
  result.seed = options.seed;
  tbb::task_arena arena(options.threads > 0 ? options.threads : tbb::task_arena::automatic);
  for (const Spec* spec : specs) {
    const auto t0 = std::chrono::steady_clock::now();
    const RigTruth rig = make_rig(spec->kind);
    std::vector<TrialOutcome> trials(options.trials);
    arena.execute([&] {
      tbb::parallel_for(tbb::blocked_range<int>(0, options.trials, 1), [&](const tbb::blocked_range<int>& r) {
        for (int t = r.begin(); t != r.end(); ++t) trials[t] = run_trial(spec->kind, rig, options, t);
      });
    });
    ExperimentScenario sc;
    sc.name = spec->name;
    sc.description = spec->description;
    sc.cameras = static_cast<int>(rig.cameras.size());
    sc.refraction_modelled = models_refraction(spec->kind);
    sc.index_estimated = estimates_index(spec->kind);
    if (!one_camera(spec->kind)) {
      for (size_t k = 1; k < rig.cameras.size(); ++k) sc.units.push_back(rig.cameras[k].name);
    }
    for (size_t level = 0; level < options.noise_px.size(); ++level) {
      sc.rows.push_back(aggregate(trials, level, options.noise_px[level], !one_camera(spec->kind)));
    }
    sc.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    result.scenarios.push_back(std::move(sc));
  }
  result.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

std::string experiment_table(const ExperimentScenario& sc) {
  std::string out;
  char line[512];
  std::snprintf(line, sizeof(line), "%s: %s (%d camera%s; %.1f s)\n", sc.name.c_str(), sc.description.c_str(),
                sc.cameras, sc.cameras == 1 ? "" : "s", sc.wall_s);
  out += line;
  std::snprintf(line, sizeof(line), "%6s %10s %10s | %9s %9s %9s | %9s %9s %9s | %9s %9s %9s | %4s\n",
                "noise", "rel_rot", "rel_trans", "rms_rot", "crb_rot", "bias_rot", "rms_t", "crb_t", "bias_t",
                "rms_n", "crb_n", "bias_n", "fail");
  out += line;
  std::snprintf(line, sizeof(line), "%6s %10s %10s | %9s %9s %9s | %9s %9s %9s | %9s %9s %9s | %4s\n", "px",
                "", "", "deg", "deg", "deg", "mm", "mm", "mm", "", "", "", "");
  out += line;
  for (const auto& r : sc.rows) {
    char n_part[64];
    if (sc.index_estimated) {
      std::snprintf(n_part, sizeof(n_part), "%9.2e %9.2e %9.2e", r.rms.n_err, r.crb.n_err, r.bias.n_err);
    } else {
      std::snprintf(n_part, sizeof(n_part), "%9s %9s %9s", "-", "-", "-");
    }
    std::snprintf(line, sizeof(line),
                  "%6.2f %10.3e %10.3e | %9.2e %9.2e %9.2e | %9.2e %9.2e %9.2e | %s | %4d\n", r.noise_px,
                  r.rel_rot_err, r.rel_trans_err, r.rms.rot_err_deg, r.crb.rot_err_deg, r.bias.rot_err_deg,
                  r.rms.trans_err_mm, r.crb.trans_err_mm, r.bias.trans_err_mm, n_part, r.failed_trials);
    out += line;
  }
  if (!sc.units.empty()) {
    out += "  per camera, translation rms / bias (mm):\n";
    for (const auto& r : sc.rows) {
      std::snprintf(line, sizeof(line), "%6.2f", r.noise_px);
      out += line;
      for (size_t u = 0; u < r.unit_rms.size() && u < sc.units.size(); ++u) {
        std::snprintf(line, sizeof(line), "  %s %9.2e / %9.2e", sc.units[u].c_str(),
                      r.unit_rms[u].trans_err_mm, r.unit_bias[u].trans_err_mm);
        out += line;
      }
      out += "\n";
    }
  }
  return out;
}

nlohmann::json experiment_to_json(const ExperimentResult& result) {
  nlohmann::json scenarios = nlohmann::json::array();
  for (const auto& sc : result.scenarios) {
    const bool has_n = sc.refraction_modelled;
    const auto errors = [&](const ExperimentErrors& e) {
      nlohmann::json j = {{"rot_err_deg", e.rot_err_deg}, {"trans_err_mm", e.trans_err_mm}};
      j["n_err"] = has_n ? nlohmann::json(e.n_err) : nlohmann::json(nullptr);
      return j;
    };
    nlohmann::json rows = nlohmann::json::array();
    for (const auto& r : sc.rows) {
      rows.push_back({{"noise_px", r.noise_px},
                      {"rel_rot_err", r.rel_rot_err},
                      {"rel_trans_err", r.rel_trans_err},
                      {"rms", errors(r.rms)},
                      {"crb", errors(r.crb)},
                      {"bias", errors(r.bias)},
                      {"failed_trials", r.failed_trials}});
      if (!r.unit_rms.empty()) {
        nlohmann::json per_camera = nlohmann::json::array();
        for (size_t u = 0; u < r.unit_rms.size() && u < sc.units.size(); ++u) {
          per_camera.push_back(
              {{"camera", sc.units[u]}, {"rms", errors(r.unit_rms[u])}, {"bias", errors(r.unit_bias[u])}});
        }
        rows.back()["per_camera"] = per_camera;
      }
    }
    scenarios.push_back({{"name", sc.name},
                         {"description", sc.description},
                         {"cameras", sc.cameras},
                         {"index_estimated", sc.index_estimated},
                         {"refraction_modelled", sc.refraction_modelled},
                         {"wall_s", sc.wall_s},
                         {"rows", rows}});
  }
  return {{"trials", result.trials},
          {"views", result.views},
          {"seed", result.seed},
          {"wall_s", result.wall_s},
          {"scenarios", scenarios}};
}

}  // namespace rigcal
