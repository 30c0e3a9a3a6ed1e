#include "rigcal/calib/pipeline/measurement_from_solution.h"

#include <algorithm>
#include <map>

#include "rigcal/calib/measure/uncertainty_map.h"

namespace rigcal {

std::optional<ParameterCovariance> measurement_covariance(
    const RigSolution& solution, const std::vector<std::string>& camera_names,
    const std::vector<Eigen::MatrixXd>& fixed_intrinsics_covariance, bool intrinsics_refined) {
  const RigCovariance& cov = solution.covariance;
  if (!cov.valid || cov.matrix.size() == 0) return std::nullopt;
  ParameterCovariance out;
  out.noise_px = cov.noise_px;
  out.view_field_px = cov.view_field_px;
  out.parameters = cov.names;
  out.matrix = cov.matrix;
  out.includes_intrinsics = intrinsics_refined;
  if (intrinsics_refined || !cov.includes_intrinsics) return out;
  static const char* kNames[kNumIntrinsics] = {"fx", "fy", "cx", "cy", "skew", "k1", "k2", "p1", "p2", "k3"};
  const Eigen::Index dim = static_cast<Eigen::Index>(cov.names.size());
  std::vector<std::size_t> cameras;
  for (std::size_t k = 0; k < cov.fixed_intrinsics_cross.size(); ++k) {
    if (cov.fixed_intrinsics_cross[k].size() > 0 && k < fixed_intrinsics_covariance.size())
      cameras.push_back(k);
  }
  const Eigen::Index size = dim + kNumIntrinsics * static_cast<Eigen::Index>(cameras.size());
  out.matrix = Eigen::MatrixXd::Zero(size, size);
  out.matrix.topLeftCorner(dim, dim) = cov.matrix;
  Eigen::Index row = dim;
  for (std::size_t k : cameras) {
    for (const char* n : kNames) out.parameters.push_back(camera_names[k] + "." + n);
    out.matrix.block(0, row, dim, kNumIntrinsics) = cov.fixed_intrinsics_cross[k];
    out.matrix.block(row, 0, kNumIntrinsics, dim) = cov.fixed_intrinsics_cross[k].transpose();
    out.matrix.block(row, row, kNumIntrinsics, kNumIntrinsics) = fixed_intrinsics_covariance[k];
    row += kNumIntrinsics;
  }
  out.includes_intrinsics = true;
  return out;
}

std::vector<BoardSet> board_sets(const RigProblem& problem, const RigSolution& solution) {
  std::map<int, std::size_t> index;
  std::vector<BoardSet> sets;
  for (std::size_t s = 0; s < solution.state.set_ids.size(); ++s) {
    index[solution.state.set_ids[s]] = sets.size();
    sets.push_back({solution.state.set_ids[s], solution.state.master_from_board[s], {}});
  }
  for (std::size_t i = 0; i < problem.observations.size(); ++i) {
    const RigObservation& o = problem.observations[i];
    const auto it = index.find(o.set);
    if (it == index.end()) continue;
    CameraCorners view;
    view.camera = o.camera;
    for (std::size_t k = 0; k < o.ids.size(); ++k) {
      if (i < solution.residuals.size() && solution.residuals[i].outlier[k]) continue;
      view.ids.push_back(o.ids[k]);
      view.pixels.push_back(o.pixels[k]);
    }
    if (!view.ids.empty()) sets[it->second].views.push_back(std::move(view));
  }
  return sets;
}

HeldOutSets held_out_sets(const CalibrationResult& calibration, const RigProblem& problem,
                          const RigSolution& full, const CrossValidation& validation) {
  HeldOutSets out;
  const std::vector<BoardSet> all = board_sets(problem, full);
  const double folds = validation.folds;
  for (const RigState& fold : validation.fold_states) {
    CalibrationResult cal = calibration;
    for (std::size_t k = 0; k < cal.cameras.size(); ++k) {
      if (!fold.intrinsics.empty()) {
        cal.cameras[k].K = fold.intrinsics[k].K();
        cal.cameras[k].dist = fold.intrinsics[k].dist();
      }
      cal.cameras[k].R = fold.camera_from_master[k].R;
      cal.cameras[k].t_mm = fold.camera_from_master[k].t;
    }
    cal.refractive_index.value = fold.index;
    cal.thickness_mm.value = fold.thickness_mm;
    if (cal.covariance) cal.covariance->matrix *= folds / (folds - 1);
    out.rigs.push_back(std::make_unique<MeasurementRig>(measurement_rig(cal, "a fold of the validation")));
    for (std::size_t s = 0; s < fold.set_ids.size(); ++s) {
      for (const BoardSet& b : all) {
        if (b.set != fold.set_ids[s]) continue;
        out.sets.push_back(b);
        out.sets.back().master_from_board = fold.master_from_board[s];
        out.sets.back().rig = out.rigs.back().get();
      }
    }
  }
  return out;
}

void add_uncertainty_maps(ReportInput* report) {
  const CalibrationResult& cal = report->calibration;
  if (cal.sets.empty() || !cal.validation_3d) return;
  const MeasurementRig rig = measurement_rig(cal, "the solution");
  const Eigen::Vector3d centre((report->board_cols - 1) * report->square_mm / 2,
                               (report->board_rows - 1) * report->square_mm / 2, 0);
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const SetResult& s : cal.sets) mean += s.board_R * centre + s.board_t_mm;
  mean /= static_cast<double>(cal.sets.size());
  const SetResult* central = &cal.sets.front();
  for (const SetResult& s : cal.sets) {
    if ((s.board_R * centre + s.board_t_mm - mean).norm() <
        (central->board_R * centre + central->board_t_mm - mean).norm())
      central = &s;
  }
  const Pose master_from_plane{central->board_R, central->board_t_mm};
  // The swept volume in the central board's frame: every board's outline.
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = Eigen::Vector3d::Constant(-1e300);
  const double w = (report->board_cols + 1) * report->square_mm,
               h = (report->board_rows + 1) * report->square_mm;
  for (const SetResult& s : cal.sets) {
    for (const Eigen::Vector3d& corner :
         {Eigen::Vector3d(-report->square_mm, -report->square_mm, 0),
          Eigen::Vector3d(w, -report->square_mm, 0), Eigen::Vector3d(-report->square_mm, h, 0),
          Eigen::Vector3d(w, h, 0)}) {
      const Eigen::Vector3d p = master_from_plane.inverse() * (s.board_R * corner + s.board_t_mm);
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
  }
  double spread = 0;
  for (const SetResult& s : cal.sets) {
    const double z = (master_from_plane.inverse() * (s.board_R * centre + s.board_t_mm)).z();
    spread += z * z;
  }
  spread = std::max(5.0, std::sqrt(spread / static_cast<double>(cal.sets.size())));
  std::vector<Validation3dPair> pairs = cal.validation_3d->pairs;
  std::stable_sort(pairs.begin(), pairs.end(), [](const Validation3dPair& a, const Validation3dPair& b) {
    return a.figures.lengths > b.figures.lengths;
  });
  if (pairs.size() > 12) pairs.resize(12);
  for (const Validation3dPair& p : pairs) {
    ReportInput::PairMaps maps{p.a, p.b, {}, {}};
    for (double offset : {-spread, 0.0, spread}) {
      Pose plane = master_from_plane;
      plane.t = master_from_plane * Eigen::Vector3d(0, 0, offset);
      maps.planes.push_back(pair_uncertainty_map(rig, rig.camera_index(p.a), rig.camera_index(p.b), plane,
                                                 lo.x(), hi.x(), lo.y(), hi.y(), 16));
      maps.offsets_mm.push_back(offset);
    }
    report->pair_maps.push_back(std::move(maps));
  }
  for (std::size_t k = 0; k < rig.cameras.size(); ++k) {
    const Eigen::Vector3d camera_centre =
        params_to_pose(rig.cameras[k].camera_from_master.data()).inverse().t;
    double distance = 0;
    for (const SetResult& s : cal.sets)
      distance += (s.board_R * centre + s.board_t_mm - camera_centre).norm();
    distance /= static_cast<double>(cal.sets.size());
    report->projection_maps.push_back(projection_uncertainty(rig, static_cast<int>(k), distance, 32, 24));
    report->projection_distance_mm.push_back(distance);
  }
}

}  // namespace rigcal
