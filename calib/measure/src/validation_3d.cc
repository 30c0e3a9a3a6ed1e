#include "rigcal/calib/measure/validation_3d.h"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include <tbb/parallel_for.h>

#include "rigcal/calib/measure/triangulation.h"

namespace rigcal {

namespace {

// Sums behind one figure set: a pair's, or all pairs'.
struct Accumulator {
  std::set<int> sets;
  int lengths = 0;
  double length_sq = 0, length_max = 0, length_predicted_sq = 0;
  int points = 0;
  double shape_sq = 0, shape_max = 0, shape_predicted_sq = 0;
  std::vector<double> bin_sq, bin_predicted_sq, bin_count;

  void add_length(double error, double variance, std::size_t bin) {
    ++lengths;
    length_sq += error * error;
    length_max = std::max(length_max, std::abs(error));
    length_predicted_sq += variance;
    if (bin >= bin_count.size()) {
      bin_sq.resize(bin + 1, 0);
      bin_predicted_sq.resize(bin + 1, 0);
      bin_count.resize(bin + 1, 0);
    }
    bin_sq[bin] += error * error;
    bin_predicted_sq[bin] += variance;
    bin_count[bin] += 1;
  }

  void add(const Accumulator& o) {
    sets.insert(o.sets.begin(), o.sets.end());
    lengths += o.lengths;
    length_sq += o.length_sq;
    length_max = std::max(length_max, o.length_max);
    length_predicted_sq += o.length_predicted_sq;
    points += o.points;
    shape_sq += o.shape_sq;
    shape_max = std::max(shape_max, o.shape_max);
    shape_predicted_sq += o.shape_predicted_sq;
    const std::size_t bins = std::max(bin_count.size(), o.bin_count.size());
    bin_sq.resize(bins, 0);
    bin_predicted_sq.resize(bins, 0);
    bin_count.resize(bins, 0);
    for (std::size_t b = 0; b < o.bin_count.size(); ++b) {
      bin_sq[b] += o.bin_sq[b];
      bin_predicted_sq[b] += o.bin_predicted_sq[b];
      bin_count[b] += o.bin_count[b];
    }
  }

  Validation3dFigures figures() const {
    Validation3dFigures f;
    f.sets = static_cast<int>(sets.size());
    f.lengths = lengths;
    if (lengths > 0) {
      f.length_error_mm = {std::sqrt(length_sq / lengths), length_max,
                           std::sqrt(length_predicted_sq / lengths)};
    }
    if (points > 0) {
      f.shape_error_mm = {std::sqrt(shape_sq / points), shape_max, std::sqrt(shape_predicted_sq / points)};
    }
    return f;
  }

  LengthErrorCurve curve(double square_mm) const {
    LengthErrorCurve c;
    for (std::size_t b = 0; b < bin_count.size(); ++b) {
      if (bin_count[b] == 0) continue;
      c.nominal_mm.push_back((static_cast<double>(b) + 0.5) * square_mm);
      c.rms_mm.push_back(std::sqrt(bin_sq[b] / bin_count[b]));
      c.predicted_rms_mm.push_back(std::sqrt(bin_predicted_sq[b] / bin_count[b]));
    }
    return c;
  }
};

Eigen::Matrix3d cross_matrix(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

// A factor L with L L^T = Sigma for a positive semi-definite Sigma (fixed parameters make it
// singular, so no Cholesky).
Eigen::MatrixXd covariance_factor(const Eigen::MatrixXd& sigma) {
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(sigma);
  return eig.eigenvectors() * eig.eigenvalues().cwiseMax(0).cwiseSqrt().asDiagonal();
}

// The corners both cameras saw, triangulated; their nominal positions on the print beside them.
struct PairPoints {
  std::vector<int> ids;
  std::vector<TriangulatedPoint> points;
  std::vector<Eigen::MatrixXd> W;  // S_i L
};

PairPoints triangulate_pair(const MeasurementRig& rig, const BoardGrid& board, const BoardSet& set,
                            const CameraCorners& a, const CameraCorners& b,
                            const Validation3dOptions& options, int* failed) {
  std::map<int, Eigen::Vector2d> in_b;
  for (std::size_t k = 0; k < b.ids.size(); ++k) in_b[b.ids[k]] = b.pixels[k];
  PairPoints out;
  const GlassPlate plate{set.master_from_board.inverse(), rig.thickness_mm, rig.index, true};
  TriangulationOptions topt;
  topt.pixel_sigma_px = options.pixel_sigma_px;
  topt.calibration_uncertainty = options.calibration_uncertainty;
  topt.calibration_covariance = false;  // the figures combine the points' sensitivities themselves
  topt.plate = &plate;
  for (std::size_t k = 0; k < a.ids.size(); ++k) {
    const auto it = in_b.find(a.ids[k]);
    if (it == in_b.end()) continue;
    const int id = a.ids[k];
    // The solved board pose puts the corner within a fraction of a millimetre: a start from which
    // the solve converges in two or three steps.
    const Eigen::Vector3d start =
        set.master_from_board *
        Eigen::Vector3d((id % board.cols) * board.square_mm, (id / board.cols) * board.square_mm, 0);
    topt.start = &start;
    try {
      out.points.push_back(triangulate_point(rig, {{a.camera, a.pixels[k]}, {b.camera, it->second}}, topt));
      out.ids.push_back(id);
    } catch (const TriangulationError&) {
      ++*failed;
    }
  }
  if (!out.points.empty() && out.points.front().has_calibration_term) {
    const std::vector<int>& params = out.points.front().parameters;
    const Eigen::Index p = static_cast<Eigen::Index>(params.size());
    Eigen::MatrixXd sub(p, p);
    for (Eigen::Index i = 0; i < p; ++i) {
      for (Eigen::Index j = 0; j < p; ++j) sub(i, j) = rig.covariance(params[i], params[j]);
    }
    const Eigen::MatrixXd L = covariance_factor(sub);
    for (const TriangulatedPoint& pt : out.points) out.W.push_back(pt.sensitivity * L);
  }
  return out;
}

void add_lengths(const BoardGrid& board, const PairPoints& pp, Accumulator* acc) {
  const bool calibration = !pp.W.empty();
  for (std::size_t i = 0; i < pp.ids.size(); ++i) {
    const int ci = pp.ids[i] % board.cols, ri = pp.ids[i] / board.cols;
    for (std::size_t j = i + 1; j < pp.ids.size(); ++j) {
      const int dc = pp.ids[j] % board.cols - ci, dr = pp.ids[j] / board.cols - ri;
      if (!(dc == 0 || dr == 0 || std::abs(dc) == std::abs(dr))) continue;
      const double nominal = board.square_mm * std::sqrt(static_cast<double>(dc * dc + dr * dr));
      const Eigen::Vector3d delta = pp.points[i].X_mm - pp.points[j].X_mm;
      const double length = delta.norm();
      const Eigen::Vector3d g = delta / length;
      double variance = g.dot((pp.points[i].covariance_pixel + pp.points[j].covariance_pixel) * g);
      if (calibration) {
        const Eigen::MatrixXd& Wi = pp.W[i];
        const Eigen::MatrixXd& Wj = pp.W[j];
        for (Eigen::Index c = 0; c < Wi.cols(); ++c) {
          const double v =
              g(0) * (Wi(0, c) - Wj(0, c)) + g(1) * (Wi(1, c) - Wj(1, c)) + g(2) * (Wi(2, c) - Wj(2, c));
          variance += v * v;
        }
      }
      acc->add_length(length - nominal, variance, static_cast<std::size_t>(nominal / board.square_mm));
    }
  }
}

// The rigid best fit of the nominal corners to the triangulated ones (Kabsch), its residuals, and
// the sum of squared residuals the covariance predicts.
void add_shape(const BoardGrid& board, const PairPoints& pp, Accumulator* acc) {
  const std::size_t N = pp.ids.size();
  if (N < 3) return;
  std::vector<Eigen::Vector3d> nominal(N);
  Eigen::Vector3d p_mean = Eigen::Vector3d::Zero(), x_mean = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < N; ++i) {
    nominal[i] = {(pp.ids[i] % board.cols) * board.square_mm, (pp.ids[i] / board.cols) * board.square_mm, 0};
    p_mean += nominal[i];
    x_mean += pp.points[i].X_mm;
  }
  p_mean /= static_cast<double>(N);
  x_mean /= static_cast<double>(N);
  Eigen::Matrix3d cross = Eigen::Matrix3d::Zero();
  for (std::size_t i = 0; i < N; ++i)
    cross += (nominal[i] - p_mean) * (pp.points[i].X_mm - x_mean).transpose();
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(cross, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  D(2, 2) = (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0 ? -1 : 1;
  const Eigen::Matrix3d R = svd.matrixV() * D * svd.matrixU().transpose();

  const bool calibration = !pp.W.empty();
  Eigen::Matrix<double, 6, 6> M = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 6> projected_pixel = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::MatrixXd GtW = Eigen::MatrixXd::Zero(6, calibration ? pp.W.front().cols() : 0);
  double trace = 0;
  for (std::size_t i = 0; i < N; ++i) {
    const Eigen::Vector3d r = pp.points[i].X_mm - (R * (nominal[i] - p_mean) + x_mean);
    acc->shape_sq += r.squaredNorm();
    acc->shape_max = std::max(acc->shape_max, r.norm());
    Eigen::Matrix<double, 3, 6> G;
    G << Eigen::Matrix3d::Identity(), -cross_matrix(pp.points[i].X_mm - x_mean);
    M += G.transpose() * G;
    projected_pixel += G.transpose() * pp.points[i].covariance_pixel * G;
    trace += pp.points[i].covariance_pixel.trace();
    if (calibration) {
      GtW += G.transpose() * pp.W[i];
      trace += pp.W[i].squaredNorm();
    }
  }
  const Eigen::Matrix<double, 6, 6> M_inv = M.inverse();
  double projected = (M_inv * projected_pixel).trace();
  if (calibration) projected += (M_inv * GtW * GtW.transpose()).trace();
  acc->shape_predicted_sq += std::max(0.0, trace - projected);
  acc->points += static_cast<int>(N);
}

}  // namespace

Validation3dResult validate_3d(const MeasurementRig& rig, const BoardGrid& board,
                               const std::vector<BoardSet>& sets, const Validation3dOptions& options) {
  // One task per set and pair of its views, measured in parallel and summed in task order, so that
  // the figures do not depend on the thread count.
  struct Task {
    const BoardSet* set;
    const CameraCorners* a;
    const CameraCorners* b;
    Accumulator acc;
    bool used = false;
    int failed = 0;
  };
  std::vector<Task> tasks;
  for (const BoardSet& set : sets) {
    for (std::size_t va = 0; va < set.views.size(); ++va) {
      for (std::size_t vb = va + 1; vb < set.views.size(); ++vb) {
        const CameraCorners* a = &set.views[va];
        const CameraCorners* b = &set.views[vb];
        if (a->camera > b->camera) std::swap(a, b);
        tasks.push_back({&set, a, b, {}, false, 0});
      }
    }
  }
  tbb::parallel_for(std::size_t{0}, tasks.size(), [&](std::size_t i) {
    Task& t = tasks[i];
    const PairPoints pp =
        triangulate_pair(t.set->rig ? *t.set->rig : rig, board, *t.set, *t.a, *t.b, options, &t.failed);
    if (static_cast<int>(pp.ids.size()) < options.min_common_corners) return;
    t.used = true;
    t.acc.sets.insert(t.set->set);
    add_lengths(board, pp, &t.acc);
    add_shape(board, pp, &t.acc);
  });
  std::map<std::pair<int, int>, Accumulator> per_pair;
  int failed = 0;
  for (const Task& t : tasks) {
    failed += t.failed;
    if (t.used) per_pair[{t.a->camera, t.b->camera}].add(t.acc);
  }
  Validation3dResult out;
  Accumulator all;
  for (const auto& [cameras, acc] : per_pair) {
    out.figures.pairs.push_back({rig.cameras[static_cast<std::size_t>(cameras.first)].name,
                                 rig.cameras[static_cast<std::size_t>(cameras.second)].name, acc.figures()});
    out.curves.push_back(acc.curve(board.square_mm));
    all.add(acc);
  }
  out.figures.all = all.figures();
  out.all = all.curve(board.square_mm);
  out.failed_points = failed;
  return out;
}

}  // namespace rigcal
