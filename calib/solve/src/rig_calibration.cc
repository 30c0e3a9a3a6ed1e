#include "rigcal/calib/solve/rig_calibration.h"

#include <ceres/ceres.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <set>
#include <sstream>

#include "rigcal/calib/formats/string_join.h"
#include "rigcal/calib/geometry/refractive_projection.h"
#include "rigcal/calib/solve/camera_move_detection.h"
#include "rigcal/calib/solve/closed_form_reprojection_cost.h"
#include "rigcal/calib/solve/rig_initialization.h"
#include "rigcal/calib/solve/view_consistency.h"
#include "rigcal/calib/solve/view_error_field.h"

namespace rigcal {

const char* to_string(RigErrorKind kind) {
  switch (kind) {
    case RigErrorKind::kInvalidInput:
      return "invalid input";
    case RigErrorKind::kBadCorner:
      return "bad corner";
    case RigErrorKind::kTooFewViews:
      return "too few views";
    case RigErrorKind::kDisconnected:
      return "disconnected cameras";
    case RigErrorKind::kParallelViews:
      return "parallel views";
    case RigErrorKind::kInitialisationFailed:
      return "initialisation failed";
    case RigErrorKind::kSolveFailed:
      return "solve failed";
  }
  return "unknown";
}

int RigState::set_position(int set_id) const {
  const auto it = std::lower_bound(set_ids.begin(), set_ids.end(), set_id);
  if (it == set_ids.end() || *it != set_id) return -1;
  return static_cast<int>(it - set_ids.begin());
}

Eigen::Matrix<double, 6, 6> RigCovariance::camera_pose(int camera) const {
  if (camera < 0 || camera >= static_cast<int>(camera_offset.size()) || camera_offset[camera] < 0 ||
      matrix.rows() == 0) {
    return Eigen::Matrix<double, 6, 6>::Zero();
  }
  return matrix.block<6, 6>(camera_offset[camera], camera_offset[camera]);
}

namespace {

bool through_glass(const RigProblem& problem, const RigSolveOptions& options, int camera) {
  return sees_through_glass(problem, camera, options.model_refraction);
}

CameraFromBoard<double> view_transform(const RigState& state, int camera, int set_position) {
  const Pose A = state.camera_from_master[camera] * state.master_from_board[set_position];
  return make_camera_from_board<double>(A.R, A.t);
}

// Ceres' mutable copy of a state, every block in one buffer in a fixed order: board poses (by
// set), intrinsic-set poses, camera poses, intrinsics (by camera), n, d. Ceres orders the blocks
// of an elimination group by address, so separate allocations would make the solve's sums (and
// its last digits) depend on where the heap put them, i.e. on whatever ran before.
class Params {
 public:
  explicit Params(const RigState& s)
      : num_board_(s.master_from_board.size()),
        num_intrinsic_board_(s.intrinsic_camera_from_board.size()),
        num_cameras_(s.camera_from_master.size()),
        num_intrinsics_(s.intrinsics.size()),
        buffer_(6 * (num_board_ + num_intrinsic_board_ + num_cameras_) + kNumIntrinsics * num_intrinsics_ +
                2) {
    read(s);
  }
  Params(const Params&) = delete;
  Params& operator=(const Params&) = delete;

  // Every block from a state of the same rig.
  void read(const RigState& s) {
    for (std::size_t k = 0; k < num_board_; ++k) set_pose(board(k), s.master_from_board[k]);
    for (std::size_t k = 0; k < num_intrinsic_board_; ++k) {
      const Pose& p = s.intrinsic_camera_from_board[k];
      if (p.t.allFinite()) set_pose(intrinsic_board(k), p);
    }
    for (std::size_t k = 0; k < num_cameras_; ++k) set_pose(camera(k), s.camera_from_master[k]);
    for (std::size_t k = 0; k < num_intrinsics_; ++k)
      std::copy_n(s.intrinsics[k].p.data(), kNumIntrinsics, intrinsics(k));
    *n() = s.index;
    *d() = s.thickness_mm;
  }

  double* board(std::size_t k) { return buffer_.data() + 6 * k; }
  double* intrinsic_board(std::size_t k) { return board(num_board_ + k); }
  double* camera(std::size_t k) { return board(num_board_ + num_intrinsic_board_ + k); }
  double* intrinsics(std::size_t k) { return camera(num_cameras_) + kNumIntrinsics * k; }
  std::array<double, kNumIntrinsics> intrinsics_value(std::size_t k) {
    std::array<double, kNumIntrinsics> out;
    std::copy_n(intrinsics(k), kNumIntrinsics, out.data());
    return out;
  }
  double* n() { return intrinsics(num_intrinsics_); }
  double* d() { return n() + 1; }
  std::size_t num_board() const { return num_board_; }
  std::size_t num_intrinsic_board() const { return num_intrinsic_board_; }

  void write(RigState* s) {
    for (std::size_t k = 0; k < num_board_; ++k) s->master_from_board[k] = params_to_pose(board(k));
    for (std::size_t k = 0; k < num_cameras_; ++k) s->camera_from_master[k] = params_to_pose(camera(k));
    for (std::size_t k = 0; k < num_intrinsics_; ++k)
      std::copy_n(intrinsics(k), kNumIntrinsics, s->intrinsics[k].p.data());
    for (std::size_t k = 0; k < num_intrinsic_board_; ++k) {
      if (s->intrinsic_camera_from_board[k].t.allFinite()) {
        s->intrinsic_camera_from_board[k] = params_to_pose(intrinsic_board(k));
      }
    }
    s->index = *n();
    s->thickness_mm = *d();
  }

 private:
  static void set_pose(double* out, const Pose& p) {
    const std::array<double, 6> v = pose_to_params(p);
    std::copy(v.begin(), v.end(), out);
  }
  std::size_t num_board_, num_intrinsic_board_, num_cameras_, num_intrinsics_;
  std::vector<double> buffer_;
};

// One observation's parameter blocks in the order of its error term (closed_form_reprojection_cost.h):
// intrinsics, board pose, [camera pose,] [n, d]. The intrinsics are always a block (constant when
// fixed, so Ceres asks for no derivatives), which lets the covariance see their Jacobian.
std::vector<double*> observation_blocks(Params& params, int camera, int set_position, bool cam_block,
                                        bool glass) {
  std::vector<double*> blocks{params.intrinsics(camera), params.board(set_position)};
  if (cam_block) blocks.push_back(params.camera(camera));
  if (glass) {
    blocks.push_back(params.n());
    blocks.push_back(params.d());
  }
  return blocks;
}

// What a parameter block is to the covariance: eliminated (a board pose: `eliminate` is its
// elimination group), a global parameter (`col`, its first column among the global parameters,
// in the tangent space `basis` maps to when it is not empty), or a fixed parameter whose
// first-order effect is wanted (`extra`, its first column there), or nothing.
struct BlockRole {
  int eliminate = -1;
  int col = -1;
  int extra = -1;
  Eigen::MatrixXd basis;  // ambient x tangent; empty: the identity
};

// The normal equations J^T J of the problem's residual blocks, reduced to the global parameters by
// eliminating every board pose, as the solve's Schur complement does: with
//   J^T J = [A C; C^T D]  (A block diagonal, one 6x6 block per eliminated pose),
// H = D - C^T A^-1 C. Also the cross term to the `extra` columns, reduced the same way,
// B = B_g - C^T A^-1 B_b. Each pose's block couples only the few global blocks its residuals
// touch, so the cost is linear in the number of poses. With a robust loss each residual block
// (one corner) is weighted by sqrt(rho'), the weight of the final Gauss-Newton step.
//
// With `view_fields`, also what the views' error fields (view_error_field.h) weigh, reduced the same
// way: a view's field coefficients c_v enter the gradient through G_v = B_v^T J_v = [G_g G_b],
// which after the elimination of its board pose b is G~_v = G_g - G_b A_b^-1 C_b, and
// M = sum_v G~_v^T G~_v, so that the global parameters' covariance is sigma^2 H^-1 + tau^2 H^-1 M
// H^-1. The residual blocks of one view share their parameter blocks.
struct ReducedNormalEquations {
  Eigen::MatrixXd H;
  Eigen::MatrixXd B;
  Eigen::MatrixXd M;  // zero without view_fields
  bool ok = true;     // false: an eliminated pose is not determined by its residuals
};

ReducedNormalEquations reduce_normal_equations(const ceres::Problem& problem,
                                               const std::map<const double*, BlockRole>& roles,
                                               int num_eliminated, int num_global, int num_extra,
                                               bool view_fields) {
  using Mat = Eigen::MatrixXd;
  using RowMat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  // Per eliminated pose: A, and its coupling to every global / extra block it touches.
  struct Coupling {
    int col;
    Mat block;  // 6 x size
  };
  struct Eliminated {
    Mat A = Mat::Zero(6, 6);
    std::vector<Coupling> global;
    std::vector<Coupling> extra;
    Mat A_inv_C;               // A^-1 C over `columns`, once eliminated
    std::vector<int> columns;  // the global columns C couples
  };
  auto add_coupling = [](std::vector<Coupling>* list, int col, const Mat& value) {
    for (Coupling& c : *list) {
      if (c.col == col) {
        c.block += value;
        return;
      }
    }
    list->push_back({col, value});
  };
  std::vector<Eliminated> elim(static_cast<std::size_t>(num_eliminated));
  ReducedNormalEquations out;
  out.H = Mat::Zero(num_global, num_global);
  out.B = Mat::Zero(num_global, num_extra);
  out.M = Mat::Zero(num_global, num_global);
  // Per view, B_v^T J_v over [its eliminated pose (6), then its global blocks' columns in the order
  // of `global`]: a view's residual blocks share their parameter blocks, so their columns.
  struct ViewField {
    int eliminated = -1;
    std::vector<std::pair<int, Eigen::Index>> global;  // first column, width
    ViewFieldProduct G;
  };
  std::map<std::vector<double*>, ViewField> views;

  std::vector<ceres::ResidualBlockId> residual_blocks;
  problem.GetResidualBlocks(&residual_blocks);
  for (ceres::ResidualBlockId id : residual_blocks) {
    const ceres::CostFunction* cost = problem.GetCostFunctionForResidualBlock(id);
    const ceres::LossFunction* loss = problem.GetLossFunctionForResidualBlock(id);
    std::vector<double*> blocks;
    problem.GetParameterBlocksForResidualBlock(id, &blocks);
    const int rows = cost->num_residuals();
    const std::vector<int32_t>& sizes = cost->parameter_block_sizes();
    std::vector<RowMat> jac(sizes.size());
    std::vector<double*> jac_ptr(sizes.size(), nullptr);
    for (std::size_t b = 0; b < sizes.size(); ++b) {
      if (roles.count(blocks[b]) == 0) continue;  // e.g. fixed intrinsics without a covariance
      jac[b].resize(rows, sizes[b]);
      jac_ptr[b] = jac[b].data();
    }
    Eigen::VectorXd residual(rows);
    if (!cost->Evaluate(blocks.data(), residual.data(), jac_ptr.data())) continue;
    double weight = 1;
    if (loss) {
      double rho[3];
      loss->Evaluate(residual.squaredNorm(), rho);
      weight = std::sqrt(std::max(rho[1], 0.0));
    }
    // The block's Jacobians in the columns that matter.
    int e = -1;
    Mat J_e;
    std::vector<std::pair<int, Mat>> J_g, J_x;
    for (std::size_t b = 0; b < blocks.size(); ++b) {
      const auto it = roles.find(blocks[b]);
      if (it == roles.end()) continue;
      const BlockRole& role = it->second;
      if (role.eliminate >= 0) {
        e = role.eliminate;
        J_e = weight * jac[b];
      } else if (role.col >= 0) {
        J_g.emplace_back(role.col,
                         role.basis.size() ? Mat(weight * jac[b] * role.basis) : Mat(weight * jac[b]));
      } else if (role.extra >= 0) {
        J_x.emplace_back(role.extra, weight * jac[b]);
      }
    }
    const auto* closed_form = dynamic_cast<const ClosedFormReprojectionCost*>(cost);
    if (view_fields && closed_form) {
      Eigen::Index width = 6;
      std::vector<std::pair<int, Eigen::Index>> global;
      for (const auto& [c, J] : J_g) {
        global.emplace_back(c, J.cols());
        width += J.cols();
      }
      ViewField& v = views.try_emplace(blocks, ViewField{e, global, ViewFieldProduct(width)}).first->second;
      Eigen::RowVectorXd x_row = Eigen::RowVectorXd::Zero(width), y_row = x_row;
      const std::vector<Eigen::Vector2d>& pixels = closed_form->pixels();
      for (std::size_t j = 0; j < pixels.size(); ++j) {
        const Eigen::Index row = 2 * static_cast<Eigen::Index>(j);
        if (e >= 0) {
          x_row.head(6) = J_e.row(row);
          y_row.head(6) = J_e.row(row + 1);
        }
        Eigen::Index at = 6;
        for (const auto& [c, J] : J_g) {
          x_row.segment(at, J.cols()) = J.row(row);
          y_row.segment(at, J.cols()) = J.row(row + 1);
          at += J.cols();
        }
        v.G.add(pixels[j], x_row, y_row);
      }
    }
    for (const auto& [ci, Ji] : J_g) {
      for (const auto& [cj, Jj] : J_g) out.H.block(ci, cj, Ji.cols(), Jj.cols()) += Ji.transpose() * Jj;
      for (const auto& [xj, Jj] : J_x) out.B.block(ci, xj, Ji.cols(), Jj.cols()) += Ji.transpose() * Jj;
    }
    if (e < 0) continue;
    Eliminated& el = elim[static_cast<std::size_t>(e)];
    el.A += J_e.transpose() * J_e;
    for (const auto& [c, J] : J_g) add_coupling(&el.global, c, J_e.transpose() * J);
    for (const auto& [x, J] : J_x) add_coupling(&el.extra, x, J_e.transpose() * J);
  }

  for (Eliminated& el : elim) {
    if (el.global.empty() && el.extra.empty()) continue;  // couples nothing (or has no residuals)
    const Eigen::LLT<Mat> A(el.A);
    if (A.info() != Eigen::Success) {
      out.ok = false;
      continue;
    }
    std::vector<int> gi, xi;
    for (const Coupling& c : el.global) {
      for (int k = 0; k < c.block.cols(); ++k) gi.push_back(c.col + k);
    }
    for (const Coupling& c : el.extra) {
      for (int k = 0; k < c.block.cols(); ++k) xi.push_back(c.col + k);
    }
    Mat C(6, static_cast<Eigen::Index>(gi.size())), Bb(6, static_cast<Eigen::Index>(xi.size()));
    Eigen::Index at = 0;
    for (const Coupling& c : el.global) {
      C.middleCols(at, c.block.cols()) = c.block;
      at += c.block.cols();
    }
    at = 0;
    for (const Coupling& c : el.extra) {
      Bb.middleCols(at, c.block.cols()) = c.block;
      at += c.block.cols();
    }
    const Mat AiC = A.solve(C);
    out.H(gi, gi) -= C.transpose() * AiC;
    if (!xi.empty()) out.B(gi, xi) -= AiC.transpose() * Bb;
    el.A_inv_C = AiC;
    el.columns = gi;
  }
  for (const auto& [blocks, v] : views) {
    const Mat G = v.G.product();
    if (G.size() == 0) continue;
    Mat reduced = Mat::Zero(6, num_global);
    Eigen::Index at = 6;
    for (const auto& [c, width] : v.global) {
      reduced.middleCols(c, width) = G.middleCols(at, width);
      at += width;
    }
    if (v.eliminated >= 0) {
      const Eliminated& el = elim[static_cast<std::size_t>(v.eliminated)];
      if (!el.columns.empty()) reduced(Eigen::all, el.columns) -= G.leftCols(6) * el.A_inv_C;
    }
    out.M += reduced.transpose() * reduced;
  }
  return out;
}

class ProgressCallback : public ceres::IterationCallback {
 public:
  ProgressCallback(const std::function<bool(const SolveProgress&)>& fn, int round, int corners)
      : fn_(fn), round_(round), corners_(corners) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
    SolveProgress p;
    p.round = round_;
    p.iteration = s.iteration;
    p.cost = s.cost;
    p.rms_px = corners_ > 0 ? std::sqrt(2 * s.cost / corners_) : 0;
    p.step_norm = s.step_norm;
    return fn_(p) ? ceres::SOLVER_CONTINUE : ceres::SOLVER_TERMINATE_SUCCESSFULLY;
  }

 private:
  const std::function<bool(const SolveProgress&)>& fn_;
  int round_;
  int corners_;
};

double median_of(std::vector<double> v) {
  if (v.empty()) return 0;
  const std::size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + mid, v.end());
  return v[mid];
}

double board_normal_spread_deg(const std::vector<Pose>& poses) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const Pose& p : poses) mean += p.R.col(2);
  if (mean.norm() == 0) return 180;
  mean.normalize();
  double spread = 0;
  for (const Pose& p : poses) {
    spread = std::max(spread, std::acos(std::clamp(p.R.col(2).dot(mean), -1.0, 1.0)) * 180 / M_PI);
  }
  return spread;
}

}  // namespace

Eigen::MatrixXd symmetric_inverse(const Eigen::MatrixXd& H, bool* regular) {
  const Eigen::Index n = H.rows();
  Eigen::VectorXd scale(n);
  for (Eigen::Index i = 0; i < n; ++i) scale(i) = H(i, i) > 0 ? 1 / std::sqrt(H(i, i)) : 1.0;
  const Eigen::MatrixXd Hs = scale.asDiagonal() * H * scale.asDiagonal();
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(Hs);
  const Eigen::VectorXd& values = eig.eigenvalues();
  const double largest = n > 0 ? values.cwiseAbs().maxCoeff() : 0;
  const double cutoff = 1e-14 * largest;
  *regular = n == 0 || values.minCoeff() > cutoff;
  Eigen::VectorXd inv(n);
  for (Eigen::Index i = 0; i < n; ++i) inv(i) = values(i) > cutoff ? 1 / values(i) : 0;
  const Eigen::MatrixXd V = eig.eigenvectors();
  return scale.asDiagonal() * (V * inv.asDiagonal() * V.transpose()) * scale.asDiagonal();
}

void sort_observations(RigProblem* problem) {
  auto by = [](auto key) {
    return [key](const RigObservation& a, const RigObservation& b) { return key(a) < key(b); };
  };
  std::stable_sort(problem->observations.begin(), problem->observations.end(),
                   by([](const RigObservation& o) { return std::make_pair(o.set, o.camera); }));
  std::stable_sort(problem->intrinsic_observations.begin(), problem->intrinsic_observations.end(),
                   by([](const RigObservation& o) { return std::make_pair(o.camera, o.set); }));
}

void validate_rig_problem(const RigProblem& problem) {
  const int num_cameras = static_cast<int>(problem.cameras.size());
  if (num_cameras == 0) throw RigCalibrationError(RigErrorKind::kInvalidInput, "the rig has no cameras");
  if (problem.master < 0 || problem.master >= num_cameras) {
    throw RigCalibrationError(RigErrorKind::kInvalidInput, "master index " + std::to_string(problem.master) +
                                                               " is not a camera of the rig");
  }
  if (problem.board.cols < 2 || problem.board.rows < 2 || !(problem.board.square_mm > 0)) {
    throw RigCalibrationError(RigErrorKind::kInvalidInput,
                              "board needs at least 2x2 inner corners and square_mm > 0");
  }
  const RigGlass& g = problem.glass;
  if (!std::isfinite(g.thickness_mm) || g.thickness_mm < 0 || !std::isfinite(g.index) || !(g.index >= 1)) {
    throw RigCalibrationError(RigErrorKind::kInvalidInput,
                              "glass needs thickness_mm >= 0 and refractive index >= 1");
  }
  if (g.estimate_thickness && !(g.thickness_mm > 0)) {
    throw RigCalibrationError(RigErrorKind::kInvalidInput,
                              "estimating the glass thickness needs a starting value thickness_mm > 0");
  }
  for (const RigCamera& cam : problem.cameras) {
    const auto& p = cam.intrinsics.p;
    for (double v : p) {
      if (!std::isfinite(v)) {
        throw RigCalibrationError(RigErrorKind::kInvalidInput,
                                  "camera " + cam.name + ": non-finite intrinsics", {cam.name});
      }
    }
    if (!(p[kFx] > 0) || !(p[kFy] > 0)) {
      throw RigCalibrationError(RigErrorKind::kInvalidInput,
                                "camera " + cam.name + ": focal lengths must be > 0", {cam.name});
    }
  }

  std::set<std::pair<int, int>> seen, seen_intrinsic;
  std::vector<int> views(num_cameras, 0);
  std::map<int, std::vector<int>> cameras_of_set;
  auto check = [&](const RigObservation& obs, bool intrinsic) {
    const std::string set_name = (intrinsic ? "intrinsic set " : "set ") + std::to_string(obs.set);
    if (obs.camera < 0 || obs.camera >= num_cameras) {
      throw RigCalibrationError(
          RigErrorKind::kInvalidInput,
          set_name + ": observation of unknown camera index " + std::to_string(obs.camera));
    }
    const RigCamera& cam = problem.cameras[obs.camera];
    const std::string where = set_name + ", camera " + cam.name;
    if (obs.ids.size() != obs.pixels.size()) {
      throw RigCalibrationError(RigErrorKind::kInvalidInput,
                                where + ": " + std::to_string(obs.ids.size()) + " ids but " +
                                    std::to_string(obs.pixels.size()) + " pixels",
                                {cam.name});
    }
    if (!(intrinsic ? seen_intrinsic : seen).insert({obs.set, obs.camera}).second) {
      throw RigCalibrationError(RigErrorKind::kInvalidInput, where + ": observed twice", {cam.name});
    }
    std::set<int> ids;
    for (std::size_t k = 0; k < obs.ids.size(); ++k) {
      const int id = obs.ids[k];
      if (id < 0 || id >= problem.board.num_corners() || !ids.insert(id).second) {
        throw RigCalibrationError(
            RigErrorKind::kInvalidInput,
            where + ": corner id " + std::to_string(id) + " is out of range or repeated", {cam.name});
      }
      const Eigen::Vector2d& px = obs.pixels[k];
      const int w = cam.intrinsics.width, h = cam.intrinsics.height;
      const bool inside = px.allFinite() && (w <= 0 || (px.x() >= -0.5 && px.x() <= w - 0.5)) &&
                          (h <= 0 || (px.y() >= -0.5 && px.y() <= h - 0.5));
      if (!inside) {
        std::ostringstream msg;
        msg << where << ": corner " << id << " at (" << px.x() << ", " << px.y() << ") is "
            << (px.allFinite() ? "outside the " + std::to_string(w) + "x" + std::to_string(h) + " image"
                               : "not a number");
        throw RigCalibrationError(RigErrorKind::kBadCorner, msg.str(), {cam.name});
      }
    }
    if (!intrinsic && obs.ids.size() >= 4) {
      ++views[obs.camera];
      cameras_of_set[obs.set].push_back(obs.camera);
    }
  };
  for (const RigObservation& obs : problem.observations) check(obs, false);
  for (const RigObservation& obs : problem.intrinsic_observations) check(obs, true);

  std::vector<std::string> few, detail;
  for (int k = 0; k < num_cameras; ++k) {
    if (views[k] < 3) {
      few.push_back(problem.cameras[k].name);
      detail.push_back(problem.cameras[k].name + " (" + std::to_string(views[k]) + ")");
    }
  }
  if (!few.empty()) {
    throw RigCalibrationError(
        RigErrorKind::kTooFewViews,
        "every camera needs at least 3 views of the board with 4 or more corners; too few: " + join(detail),
        few);
  }

  // Co-visibility: cameras are linked when they saw the same set; all must reach the master.
  std::vector<bool> reached(num_cameras, false);
  reached[problem.master] = true;
  for (bool grew = true; grew;) {
    grew = false;
    for (const auto& [set, cams] : cameras_of_set) {
      const bool any = std::any_of(cams.begin(), cams.end(), [&](int c) { return reached[c]; });
      if (!any) continue;
      for (int c : cams) {
        if (!reached[c]) reached[c] = grew = true;
      }
    }
  }
  std::vector<std::string> cut;
  for (int k = 0; k < num_cameras; ++k) {
    if (!reached[k]) cut.push_back(problem.cameras[k].name);
  }
  if (!cut.empty()) {
    throw RigCalibrationError(RigErrorKind::kDisconnected,
                              "camera(s) " + join(cut) +
                                  " never see the board in a set together with master " +
                                  problem.cameras[problem.master].name +
                                  " or a camera connected to it; capture sets that they share",
                              cut);
  }
}

std::vector<ObservationResiduals> rig_residuals(const RigProblem& problem, const RigState& state,
                                                bool model_refraction) {
  RigSolveOptions options;
  options.model_refraction = model_refraction;
  std::vector<ObservationResiduals> out;
  for (const RigObservation& obs : problem.observations) {
    ObservationResiduals r;
    r.set = obs.set;
    r.camera = obs.camera;
    r.ids = obs.ids;
    r.after.assign(obs.ids.size(), Eigen::Vector2d::Zero());
    r.outlier.assign(obs.ids.size(), false);
    r.projected.assign(obs.ids.size(), false);
    const int sp = state.set_position(obs.set);
    if (sp >= 0) {
      const CameraFromBoard<double> A = view_transform(state, obs.camera, sp);
      const bool glass = through_glass(problem, options, obs.camera);
      const double n = glass ? state.index : 1.0;
      const double d = glass ? state.thickness_mm : 0.0;
      const double* intr = state.intrinsics[obs.camera].p.data();
      for (std::size_t k = 0; k < obs.ids.size(); ++k) {
        Eigen::Vector2d px;
        if (project_board_point<double>(intr, A, problem.cameras[obs.camera].side, n, d,
                                        problem.board.corner(obs.ids[k]), &px)) {
          r.after[k] = obs.pixels[k] - px;
          r.projected[k] = true;
        }
      }
    }
    out.push_back(std::move(r));
  }
  return out;
}

std::vector<ObservationResiduals> rig_intrinsic_residuals(const RigProblem& problem, const RigState& state) {
  std::vector<ObservationResiduals> out;
  for (std::size_t o = 0; o < problem.intrinsic_observations.size(); ++o) {
    const RigObservation& obs = problem.intrinsic_observations[o];
    ObservationResiduals r;
    r.set = obs.set;
    r.camera = obs.camera;
    r.ids = obs.ids;
    r.after.assign(obs.ids.size(), Eigen::Vector2d::Zero());
    r.outlier.assign(obs.ids.size(), false);
    r.projected.assign(obs.ids.size(), false);
    if (o < state.intrinsic_camera_from_board.size() && state.intrinsic_camera_from_board[o].t.allFinite()) {
      const Pose& A = state.intrinsic_camera_from_board[o];
      const double* intr = state.intrinsics[obs.camera].p.data();
      for (std::size_t k = 0; k < obs.ids.size(); ++k) {
        Eigen::Vector2d px;
        if (project_camera_point<double>(intr, A * problem.board.corner(obs.ids[k]), &px)) {
          r.after[k] = obs.pixels[k] - px;
          r.projected[k] = true;
        }
      }
    }
    out.push_back(std::move(r));
  }
  return out;
}

RigSolution calibrate_rig(const RigProblem& problem, const RigSolveOptions& options) {
  std::vector<std::string> warnings;
  const RigState start = initialize_rig(problem, &warnings);
  RigSolution solution = calibrate_rig(problem, options, start);
  solution.warnings.insert(solution.warnings.begin(), warnings.begin(), warnings.end());
  return solution;
}

namespace {

// The options' own inputs: the fixed intrinsics' covariances, when given, are one finite 10x10
// matrix per camera, because they enter the reported covariance camera by camera.
void check_options(const RigProblem& problem, const RigSolveOptions& options) {
  if (options.intrinsics_covariance.empty()) return;
  if (options.intrinsics_covariance.size() != problem.cameras.size()) {
    throw RigCalibrationError(RigErrorKind::kInvalidInput,
                              "intrinsics_covariance has " +
                                  std::to_string(options.intrinsics_covariance.size()) + " matrices for " +
                                  std::to_string(problem.cameras.size()) + " cameras");
  }
  for (std::size_t k = 0; k < problem.cameras.size(); ++k) {
    const Eigen::MatrixXd& C = options.intrinsics_covariance[k];
    if (C.rows() != kNumIntrinsics || C.cols() != kNumIntrinsics || !C.allFinite()) {
      throw RigCalibrationError(
          RigErrorKind::kInvalidInput,
          "camera " + problem.cameras[k].name + ": intrinsics covariance must be a finite 10x10 matrix",
          {problem.cameras[k].name});
    }
  }
}

// The start must describe this rig, since the solve refines it block by block: a pose and
// intrinsics per camera, a board pose per set and, when the intrinsic views take part, a board
// pose per intrinsic observation.
void check_start(const RigProblem& problem, const RigState& start, bool intrinsic_views) {
  const int num_cameras = static_cast<int>(problem.cameras.size());
  if (static_cast<int>(start.camera_from_master.size()) != num_cameras ||
      static_cast<int>(start.intrinsics.size()) != num_cameras ||
      start.set_ids.size() != start.master_from_board.size()) {
    throw RigCalibrationError(RigErrorKind::kInvalidInput, "start state does not match the rig");
  }
  if (intrinsic_views && start.intrinsic_camera_from_board.size() != problem.intrinsic_observations.size()) {
    throw RigCalibrationError(RigErrorKind::kInvalidInput,
                              "start state has " + std::to_string(start.intrinsic_camera_from_board.size()) +
                                  " intrinsic-set poses for " +
                                  std::to_string(problem.intrinsic_observations.size()) +
                                  " intrinsic observations");
  }
}

// Which of the glass's parameters the solve estimates: only a camera that sees the print through
// glass informs n and d, so without one a requested n is left at its value (and said so).
struct GlassUnknowns {
  bool index = false;
  bool thickness = false;
};

GlassUnknowns glass_unknowns(const RigProblem& problem, const RigSolveOptions& options,
                             std::vector<std::string>* warnings) {
  bool any_glass = false;
  for (int k = 0; k < static_cast<int>(problem.cameras.size()); ++k) {
    any_glass = any_glass || through_glass(problem, options, k);
  }
  const GlassUnknowns glass{any_glass && problem.glass.estimate_index,
                            any_glass && problem.glass.estimate_thickness};
  if (problem.glass.estimate_index && options.model_refraction && !any_glass) {
    warnings->push_back(
        "n was requested but no back camera sees the print through glass of thickness > 0: "
        "n is not estimated");
  }
  return glass;
}

// The camera whose views (global and, when they take part, intrinsic) spread the least in
// orientation, and that spread.
struct FlattestCamera {
  std::string name;
  double spread_deg = 180;
};

FlattestCamera flattest_camera(const RigProblem& problem, const RigState& start, bool intrinsic_views) {
  FlattestCamera flat;
  for (int k = 0; k < static_cast<int>(problem.cameras.size()); ++k) {
    std::vector<Pose> views;
    for (const RigObservation& obs : problem.observations) {
      const int sp = start.set_position(obs.set);
      if (obs.camera == k && sp >= 0)
        views.push_back(start.camera_from_master[k] * start.master_from_board[sp]);
    }
    if (intrinsic_views) {
      for (std::size_t o = 0; o < problem.intrinsic_observations.size(); ++o) {
        const Pose& A = start.intrinsic_camera_from_board[o];
        if (problem.intrinsic_observations[o].camera == k && A.t.allFinite()) views.push_back(A);
      }
    }
    const double camera_spread = board_normal_spread_deg(views);
    if (camera_spread < flat.spread_deg) {
      flat.spread_deg = camera_spread;
      flat.name = problem.cameras[k].name;
    }
  }
  return flat;
}

// Parallel views cannot determine what needs tilt: n and d need it between the global sets, a
// camera's intrinsics between its views. An error when those are estimated, a warning otherwise.
void check_view_spread(const RigProblem& problem, const RigSolveOptions& options, const RigState& start,
                       bool intrinsic_views, const GlassUnknowns& glass, std::vector<std::string>* warnings) {
  const double spread = board_normal_spread_deg(start.master_from_board);
  const FlattestCamera flat =
      options.refine_intrinsics ? flattest_camera(problem, start, intrinsic_views) : FlattestCamera{};
  const bool flat_glass = spread < options.min_view_spread_deg;
  const bool flat_intrinsics = options.refine_intrinsics && flat.spread_deg < options.min_view_spread_deg;
  if (!flat_glass && !flat_intrinsics) return;
  const bool glass_undetermined = flat_glass && (glass.index || glass.thickness);
  std::ostringstream msg;
  msg.precision(3);
  if (flat_intrinsics && !glass_undetermined) {
    msg << "all views of camera " << flat.name << " lie within " << flat.spread_deg << " deg of one another";
  } else {
    msg << "all board orientations lie within " << spread << " deg of one another";
  }
  if (glass_undetermined || flat_intrinsics) {
    msg << ": parallel views cannot determine " << (flat_intrinsics ? "the intrinsics" : "n or d")
        << "; tilt the board between sets (by " << options.min_view_spread_deg << " deg or more)";
    throw RigCalibrationError(
        RigErrorKind::kParallelViews, msg.str(),
        flat_intrinsics ? std::vector<std::string>{flat.name} : std::vector<std::string>{});
  }
  warnings->push_back(msg.str() + " (parallel views)");
}

// The residuals at the start (`before`) and their RMS, which the report sets beside the solution's.
void record_start_residuals(const RigProblem& problem, const RigSolveOptions& options, const RigState& start,
                            bool intrinsic_views, RigSolution* sol) {
  sol->residuals = rig_residuals(problem, start, options.model_refraction);
  for (auto& r : sol->residuals) r.before = r.after;
  if (intrinsic_views) {
    sol->intrinsic_residuals = rig_intrinsic_residuals(problem, start);
    for (auto& r : sol->intrinsic_residuals) r.before = r.after;
  }
  double sum = 0;
  int count = 0;
  for (const auto& r : sol->residuals) {
    for (std::size_t k = 0; k < r.before.size(); ++k) {
      if (!r.projected[k]) continue;
      sum += r.before[k].squaredNorm();
      ++count;
    }
  }
  sol->initial_rms_px = count ? std::sqrt(sum / count) : 0;
}

// Corners the outlier rounds have set aside, per observation and corner, of the global and of the
// intrinsic observations.
struct ExcludedCorners {
  std::vector<std::vector<bool>> global;
  std::vector<std::vector<bool>> intrinsic;
  // Views taken out whole (view_consistency.h), per observation: every corner of theirs is set
  // aside above too, but they are not corner outliers.
  std::vector<bool> global_view;
  std::vector<bool> intrinsic_view;
};

ExcludedCorners no_corners_excluded(const RigProblem& problem) {
  ExcludedCorners excluded;
  for (const RigObservation& obs : problem.observations) excluded.global.emplace_back(obs.ids.size(), false);
  for (const RigObservation& obs : problem.intrinsic_observations) {
    excluded.intrinsic.emplace_back(obs.ids.size(), false);
  }
  excluded.global_view.assign(problem.observations.size(), false);
  excluded.intrinsic_view.assign(problem.intrinsic_observations.size(), false);
  return excluded;
}

// What the rounds share: the parameters Ceres moves, the loss and the lens manifold it borrows
// (each round builds a Ceres problem of its own, so the problem does not own them), and the last
// round's problem, which the covariance reads.
struct BundleAdjustment {
  BundleAdjustment(const RigState& start, const RigSolveOptions& options)
      : params(start), loss(robust_loss(options)), lens_manifold(options.lens) {}

  static std::unique_ptr<ceres::LossFunction> robust_loss(const RigSolveOptions& options) {
    if (options.loss == RobustLossKind::kHuber)
      return std::make_unique<ceres::HuberLoss>(options.loss_scale_px);
    if (options.loss == RobustLossKind::kCauchy)
      return std::make_unique<ceres::CauchyLoss>(options.loss_scale_px);
    return nullptr;
  }

  Params params;
  std::unique_ptr<ceres::LossFunction> loss;
  LensModelManifold lens_manifold;
  std::unique_ptr<ceres::Problem> problem;
  std::shared_ptr<ceres::ParameterBlockOrdering> ordering;
  int num_corners = 0;  // residual corners of the current round
  // > 0: the view-level robust pass (screen_views), each view one block under a Cauchy loss of
  // this scale (px) on its RMS; the losses of the current round.
  double view_loss_px = 0;
  std::vector<std::unique_ptr<ceres::LossFunction>> view_losses;
};

// One view's corners as residual blocks of the closed-form error term (closed_form_reprojection_cost.h):
// one block per view, or one per corner with a robust loss, which must see each corner's residual
// alone. In the view-level robust pass one block per view again, under a Cauchy loss on its sum of
// squares s = N rms^2 with a = sqrt(N) c: rho = N c^2 log(1 + rms^2 / c^2), quadratic for a view
// whose RMS is within c, flat for one far beyond it, whatever its number of corners N. False when
// every corner of the view is set aside (it adds nothing).
bool add_view(const RigBoard& board, const RigObservation& obs, const std::vector<bool>& excluded,
              const std::vector<double*>& blocks, bool cam_block, bool glass, Side side,
              BundleAdjustment* ba) {
  const bool per_view = ba->view_loss_px > 0;
  std::vector<Eigen::Vector3d> points;
  std::vector<Eigen::Vector2d> pixels;
  auto add = [&]() {
    if (points.empty()) return;
    ceres::LossFunction* loss = ba->loss.get();
    if (per_view) {
      ba->view_losses.push_back(std::make_unique<ceres::CauchyLoss>(
          std::sqrt(static_cast<double>(points.size())) * ba->view_loss_px));
      loss = ba->view_losses.back().get();
    }
    ba->num_corners += static_cast<int>(points.size());
    ba->problem->AddResidualBlock(
        new ClosedFormReprojectionCost(true, cam_block, glass, std::move(points), std::move(pixels), side,
                                       ba->params.intrinsics_value(obs.camera)),
        loss, blocks);
    points.clear();
    pixels.clear();
  };
  for (std::size_t k = 0; k < obs.ids.size(); ++k) {
    if (excluded[k]) continue;
    points.push_back(board.corner(obs.ids[k]));
    pixels.push_back(obs.pixels[k]);
    if (ba->loss && !per_view) add();
  }
  add();
  return std::find(excluded.begin(), excluded.end(), false) != excluded.end();
}

// The global views. The board poses form the first elimination group (the Schur complement
// eliminates them); the camera poses, intrinsics, n and d are the reduced system.
void add_global_views(const RigProblem& problem, const RigSolveOptions& options, const RigState& start,
                      const ExcludedCorners& excluded, BundleAdjustment* ba) {
  Params& params = ba->params;
  for (std::size_t o = 0; o < problem.observations.size(); ++o) {
    const RigObservation& obs = problem.observations[o];
    const int sp = start.set_position(obs.set);
    if (sp < 0) continue;
    const bool glass = through_glass(problem, options, obs.camera);
    const bool cam_block = obs.camera != problem.master;
    if (!add_view(problem.board, obs, excluded.global[o],
                  observation_blocks(params, obs.camera, sp, cam_block, glass), cam_block, glass,
                  problem.cameras[obs.camera].side, ba)) {
      continue;
    }
    ba->ordering->AddElementToGroup(params.board(sp), 0);
    ba->ordering->AddElementToGroup(params.intrinsics(obs.camera), 1);
    if (cam_block) ba->ordering->AddElementToGroup(params.camera(obs.camera), 1);
    if (glass) {
      ba->ordering->AddElementToGroup(params.n(), 1);
      ba->ordering->AddElementToGroup(params.d(), 1);
    }
  }
}

// The intrinsic views. The print faces the camera: a direct view with a board pose of its own
// (board -> camera). A back camera's detector numbers the corners as if it looked through the
// glass, so its pose puts it beyond the print (z > 0): without glass either side projects
// directly, and the side only says where the camera must stay.
void add_intrinsic_views(const RigProblem& problem, const RigState& start, const ExcludedCorners& excluded,
                         BundleAdjustment* ba) {
  Params& params = ba->params;
  for (std::size_t o = 0; o < problem.intrinsic_observations.size(); ++o) {
    const RigObservation& obs = problem.intrinsic_observations[o];
    const Pose& A = start.intrinsic_camera_from_board[o];
    if (!A.t.allFinite()) continue;
    const std::vector<double*> blocks{params.intrinsics(obs.camera), params.intrinsic_board(o)};
    if (!add_view(problem.board, obs, excluded.intrinsic[o], blocks, false, false,
                  A.inverse().t.z() < 0 ? Side::kFront : Side::kBack, ba)) {
      continue;
    }
    ba->ordering->AddElementToGroup(params.intrinsic_board(o), 0);
    ba->ordering->AddElementToGroup(params.intrinsics(obs.camera), 1);
  }
}

// What may move: the intrinsics on the lens model's manifold when refined (fixed otherwise), n and
// d only when estimated, and then within physics (n >= 1, d > 0).
void constrain_blocks(const RigSolveOptions& options, int num_cameras, const GlassUnknowns& glass,
                      BundleAdjustment* ba) {
  Params& params = ba->params;
  ceres::Problem& p = *ba->problem;
  for (int k = 0; k < num_cameras; ++k) {
    double* intr = params.intrinsics(k);
    if (!p.HasParameterBlock(intr)) continue;
    if (options.refine_intrinsics) {
      p.SetManifold(intr, &ba->lens_manifold);
    } else {
      p.SetParameterBlockConstant(intr);
    }
  }
  if (p.HasParameterBlock(params.n()) && !glass.index) p.SetParameterBlockConstant(params.n());
  if (p.HasParameterBlock(params.d()) && !glass.thickness) p.SetParameterBlockConstant(params.d());
  if (p.HasParameterBlock(params.n())) p.SetParameterLowerBound(params.n(), 0, 1.0);
  if (p.HasParameterBlock(params.d())) p.SetParameterLowerBound(params.d(), 0, 1e-6);
}

// A round's Ceres problem from the current parameters, without the corners set aside so far.
void build_problem(const RigProblem& problem, const RigSolveOptions& options, const RigState& start,
                   bool intrinsic_views, const GlassUnknowns& glass, const ExcludedCorners& excluded,
                   BundleAdjustment* ba) {
  ceres::Problem::Options popts;
  popts.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  popts.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ba->problem = std::make_unique<ceres::Problem>(popts);
  ba->ordering = std::make_shared<ceres::ParameterBlockOrdering>();
  ba->num_corners = 0;
  ba->view_losses.clear();
  add_global_views(problem, options, start, excluded, ba);
  if (intrinsic_views) add_intrinsic_views(problem, start, excluded, ba);
  constrain_blocks(options, static_cast<int>(problem.cameras.size()), glass, ba);
}

// The solver: the Schur complement of the board poses, dense while the reduced system is small.
ceres::Solver::Options solver_options(const RigSolveOptions& options, int num_cameras,
                                      const std::shared_ptr<ceres::ParameterBlockOrdering>& ordering) {
  ceres::Solver::Options sopts;
  sopts.linear_solver_type = ceres::DENSE_SCHUR;
  const int reduced =
      6 * (num_cameras - 1) + 2 + (options.refine_intrinsics ? kNumIntrinsics * num_cameras : 0);
  if (reduced > 200) sopts.linear_solver_type = ceres::SPARSE_SCHUR;
  sopts.linear_solver_ordering = ordering;
  sopts.max_num_iterations = options.max_iterations;
  sopts.function_tolerance = options.function_tolerance;
  sopts.parameter_tolerance = options.parameter_tolerance;
  sopts.gradient_tolerance = options.gradient_tolerance;
  sopts.num_threads = options.num_threads;
  sopts.logging_type = ceres::SILENT;
  // Start as Gauss-Newton: from PnP (and Zhang) starts the default radius (1e4) accepts every
  // step with a ratio of 1 while it only triples, so the solve would take several times the
  // iterations to the same minimum. A step that does not pay still shrinks it.
  sopts.initial_trust_region_radius = 1e8;
  return sopts;
}

// One round's bundle adjustment: throws when Ceres fails; counts the iterations, and warns when it
// stopped at the iteration limit.
void solve_round(const RigSolveOptions& options, int num_cameras, int round, BundleAdjustment* ba,
                 RigSolution* sol) {
  ceres::Solver::Options sopts = solver_options(options, num_cameras, ba->ordering);
  ProgressCallback callback(options.progress, round, ba->num_corners);
  if (options.progress) sopts.callbacks.push_back(&callback);
  ceres::Solver::Summary summary;
  ceres::Solve(sopts, ba->problem.get(), &summary);
  if (summary.termination_type == ceres::FAILURE) {
    throw RigCalibrationError(RigErrorKind::kSolveFailed, "bundle adjustment failed: " + summary.message);
  }
  sol->iterations += static_cast<int>(summary.iterations.size()) - 1;
  sol->converged =
      summary.termination_type == ceres::CONVERGENCE || summary.termination_type == ceres::USER_SUCCESS;
  if (summary.termination_type == ceres::NO_CONVERGENCE) {
    sol->warnings.push_back("bundle adjustment stopped at the iteration limit (" +
                            std::to_string(options.max_iterations) + ") before converging");
  }
}

// Residuals of every corner at a round's solution: of the global and of the intrinsic views.
struct RoundResiduals {
  std::vector<ObservationResiduals> global;
  std::vector<ObservationResiduals> intrinsic;
};

RoundResiduals round_residuals(const RigProblem& problem, const RigSolveOptions& options,
                               bool intrinsic_views, const RigState& state) {
  RoundResiduals r;
  r.global = rig_residuals(problem, state, options.model_refraction);
  if (intrinsic_views) r.intrinsic = rig_intrinsic_residuals(problem, state);
  return r;
}

// The residual norms of the corners still in the solve (and projecting), global views first.
std::vector<double> inlier_norms(const RoundResiduals& residuals, const ExcludedCorners& excluded) {
  std::vector<double> norms;
  auto collect = [&](const std::vector<ObservationResiduals>& rs, const std::vector<std::vector<bool>>& out) {
    for (std::size_t o = 0; o < rs.size(); ++o) {
      for (std::size_t k = 0; k < rs[o].after.size(); ++k) {
        if (!out[o][k] && rs[o].projected[k]) norms.push_back(rs[o].after[k].norm());
      }
    }
  };
  collect(residuals.global, excluded.global);
  collect(residuals.intrinsic, excluded.intrinsic);
  return norms;
}

// Sets aside every corner whose residual norm exceeds outlier_sigmas sigma (at least
// outlier_min_px), sigma from the median of `norms`, which the outliers themselves barely move
// (Rayleigh: median = 1.1774 sigma). True when it set a corner aside.
bool reject_outliers(const RoundResiduals& residuals, const std::vector<double>& norms,
                     const RigSolveOptions& options, ExcludedCorners* excluded) {
  const double sigma = median_of(norms) / std::sqrt(2 * std::log(2.0));
  const double threshold = std::max(options.outlier_sigmas * sigma, options.outlier_min_px);
  bool found = false;
  auto reject = [&](const std::vector<ObservationResiduals>& rs, std::vector<std::vector<bool>>* out) {
    for (std::size_t o = 0; o < rs.size(); ++o) {
      for (std::size_t k = 0; k < rs[o].after.size(); ++k) {
        if ((*out)[o][k] || !rs[o].projected[k] || rs[o].after[k].norm() <= threshold) continue;
        (*out)[o][k] = true;
        found = true;
      }
    }
  };
  reject(residuals.global, &excluded->global);
  reject(residuals.intrinsic, &excluded->intrinsic);
  return found;
}

// Rayleigh: the median of 2-D residual norms is sqrt(2 ln 2) sigma, whatever the outliers do.
double robust_sigma(const std::vector<double>& norms) {
  return median_of(norms) / std::sqrt(2 * std::log(2.0));
}

// The RMS of a view's projecting corners; -1 when none projects.
double view_rms(const ObservationResiduals& v) {
  double sum = 0;
  int n = 0;
  for (std::size_t k = 0; k < v.after.size(); ++k) {
    if (!v.projected[k]) continue;
    sum += v.after[k].squaredNorm();
    ++n;
  }
  return n > 0 ? std::sqrt(sum / n) : -1;
}

// The largest RMS of a view: a pass at a scale beyond it would be a plain least squares.
double largest_view_rms(const RoundResiduals& r) {
  double largest = 0;
  for (const auto* views : {&r.global, &r.intrinsic}) {
    for (const ObservationResiduals& v : *views) largest = std::max(largest, view_rms(v));
  }
  return largest;
}

// The start (rig_initialization.h: every pose a robust mean of per-set PnP) has one global view far
// worse than the rest: its RMS beyond kStartRatio times the median view's. On 12 clean synthetic
// sessions of the paper rig (0.1 and 0.3 px) the worst start view was 1.3-2.0 times the median;
// with one frame of another trigger 16-72 times.
constexpr double kStartRatio = 5;

bool start_has_a_wrong_view(const RigProblem& problem, const RigSolveOptions& options,
                            const RigState& start) {
  std::vector<double> rms;
  for (const ObservationResiduals& v : rig_residuals(problem, start, options.model_refraction)) {
    const double r = view_rms(v);
    if (r >= 0) rms.push_back(r);
  }
  if (rms.size() < 3) return false;
  const double worst = *std::max_element(rms.begin(), rms.end());
  return worst > kStartRatio * std::max(median_of(rms), options.view_consistency.min_px);
}

// RigSolveOptions::screen_views, from sol->state (the start, or the first round's plain least
// squares; ba->params holds the same). View-level robust passes (add_view) from it while some
// view's RMS lies beyond c (none in a clean session: then that state is the robust one), the first
// with c = 3 sigma of its residuals, each next one with 3 sigma of the last pass's while that
// halves c (at most three); then the views that
// contradict the rest are taken out whole (view_consistency.h) and the cameras' poses searched for a step
// (camera_move_detection.h). A camera that moved keeps its views: they disagree because of the move, which is
// named instead. True when a view was taken out or a camera moved: the rounds then start again from the
// robust solution (in ba->params); false leaves ba->params at the robust solution too, and the caller puts
// back the first round's.
bool screen_views_from(const RigProblem& problem, const RigSolveOptions& options, const RigState& start,
                       bool intrinsic_views, const GlassUnknowns& glass, BundleAdjustment* ba,
                       ExcludedCorners* excluded, RigSolution* sol) {
  const int num_cameras = static_cast<int>(problem.cameras.size());
  const double min_px = options.view_consistency.min_px;
  RigState state = sol->state;
  RoundResiduals residuals = round_residuals(problem, options, intrinsic_views, state);
  double sigma = robust_sigma(inlier_norms(residuals, *excluded));
  double scale = 0;
  for (int pass = 0; pass < 3; ++pass) {
    const double c = std::max(3 * sigma, min_px);
    // No view beyond c: the robust pass would be the least squares already solved.
    if (largest_view_rms(residuals) < c) break;
    if (scale > 0 && c > 0.5 * scale) break;
    scale = c;
    ba->view_loss_px = c;
    build_problem(problem, options, start, intrinsic_views, glass, *excluded, ba);
    solve_round(options, num_cameras, 0, ba, sol);
    ba->params.write(&state);
    residuals = round_residuals(problem, options, intrinsic_views, state);
    sigma = robust_sigma(inlier_norms(residuals, *excluded));
  }
  ba->view_loss_px = 0;

  const bool refraction = options.model_refraction;
  ViewScreen screen = screen_views(problem, state, refraction, intrinsic_views, {}, options.view_consistency);
  // The per-set poses' covariance scales with sigma; a floor keeps noise-free data from dividing
  // the solver's last digits by zero.
  PixelErrorModel errors;
  errors.noise_px = std::max(sigma, 0.01);
  errors.view_field_px =
      estimate_view_field_px(problem, residuals.global, excluded->global, screen.global_rejected, sigma);
  sol->camera_moves =
      detect_camera_moves(problem, state, refraction, errors, screen.global_rejected, options.camera_moves);
  // A moved camera pulls the robust solution (intrinsics, n, the other poses) towards a compromise
  // of its two poses, which biases every per-set measurement a little: at most twice, re-solve
  // without the moved cameras' views after their move (the rig as it was before) and measure again.
  for (int pass = 0; pass < 2 && !sol->camera_moves.empty(); ++pass) {
    ExcludedCorners before_moves = *excluded;
    for (std::size_t o = 0; o < problem.observations.size(); ++o) {
      const RigObservation& obs = problem.observations[o];
      for (const CameraMove& m : sol->camera_moves) {
        if (obs.camera != m.camera || obs.set < m.first_set_after) continue;
        std::fill(before_moves.global[o].begin(), before_moves.global[o].end(), true);
      }
    }
    ba->view_loss_px = scale;
    build_problem(problem, options, start, intrinsic_views, glass, before_moves, ba);
    solve_round(options, num_cameras, 0, ba, sol);
    ba->params.write(&state);
    ba->view_loss_px = 0;
    residuals = round_residuals(problem, options, intrinsic_views, state);
    errors.view_field_px =
        estimate_view_field_px(problem, residuals.global, before_moves.global, screen.global_rejected, sigma);
    const std::size_t found = sol->camera_moves.size();
    sol->camera_moves =
        detect_camera_moves(problem, state, refraction, errors, screen.global_rejected, options.camera_moves);
    if (sol->camera_moves.size() <= found) break;
  }
  if (!sol->camera_moves.empty()) {
    std::vector<int> spared;
    for (const CameraMove& m : sol->camera_moves) spared.push_back(m.camera);
    screen = screen_views(problem, state, refraction, intrinsic_views, spared, options.view_consistency);
  }
  for (std::size_t o = 0; o < screen.global_rejected.size(); ++o) {
    if (!screen.global_rejected[o]) continue;
    excluded->global_view[o] = true;
    std::fill(excluded->global[o].begin(), excluded->global[o].end(), true);
  }
  for (std::size_t o = 0; o < screen.intrinsic_rejected.size(); ++o) {
    if (!screen.intrinsic_rejected[o]) continue;
    excluded->intrinsic_view[o] = true;
    std::fill(excluded->intrinsic[o].begin(), excluded->intrinsic[o].end(), true);
  }
  sol->rejected_views = std::move(screen.rejected);
  for (const RejectedView& v : sol->rejected_views) sol->warnings.push_back("view taken out: " + v.reason);
  for (const CameraMove& m : sol->camera_moves) sol->warnings.push_back(describe_camera_move(problem, m));
  sol->warnings.insert(sol->warnings.end(), screen.warnings.begin(), screen.warnings.end());
  return !sol->rejected_views.empty() || !sol->camera_moves.empty();
}

// The global views' residuals at the solution into the solution, with their statistics (eqs
// 15-16) per camera, per set and overall, outliers apart and listed, largest first. Returns the
// number of corners the statistics count.
int summarise_global_residuals(const RigProblem& problem,
                               const std::vector<ObservationResiduals>& final_residuals,
                               const std::vector<std::vector<bool>>& excluded,
                               const std::vector<bool>& rejected_view, RigSolution* sol) {
  const int num_cameras = static_cast<int>(problem.cameras.size());
  std::vector<std::vector<double>> cam_norms(num_cameras), set_norms(sol->state.set_ids.size());
  std::vector<int> cam_out(num_cameras, 0), set_out(sol->state.set_ids.size(), 0);
  std::vector<double> all_norms;
  int all_out = 0;
  for (std::size_t o = 0; o < final_residuals.size(); ++o) {
    ObservationResiduals& r = sol->residuals[o];
    r.after = final_residuals[o].after;
    r.projected = final_residuals[o].projected;
    const int sp = sol->state.set_position(r.set);
    for (std::size_t k = 0; k < r.after.size(); ++k) {
      r.outlier[k] = excluded[o][k];
      if (!r.projected[k] || rejected_view[o]) continue;
      const double norm = r.after[k].norm();
      if (excluded[o][k]) {
        sol->outliers.push_back({r.set, r.camera, r.ids[k], norm});
        ++cam_out[r.camera];
        if (sp >= 0) ++set_out[sp];
        ++all_out;
        continue;
      }
      cam_norms[r.camera].push_back(norm);
      if (sp >= 0) set_norms[sp].push_back(norm);
      all_norms.push_back(norm);
    }
  }
  std::sort(sol->outliers.begin(), sol->outliers.end(),
            [](const RigOutlier& a, const RigOutlier& b) { return a.residual_px > b.residual_px; });
  sol->overall = residual_stats(all_norms, all_out);
  sol->final_rms_px = sol->overall.rms_px;
  for (int k = 0; k < num_cameras; ++k) sol->per_camera.push_back(residual_stats(cam_norms[k], cam_out[k]));
  for (std::size_t s = 0; s < set_norms.size(); ++s)
    sol->per_set.push_back(residual_stats(set_norms[s], set_out[s]));
  return static_cast<int>(all_norms.size());
}

// The same for the intrinsic views, per camera (their outliers are flagged, not listed).
int summarise_intrinsic_residuals(const RigProblem& problem,
                                  const std::vector<ObservationResiduals>& final_residuals,
                                  const std::vector<std::vector<bool>>& excluded,
                                  const std::vector<bool>& rejected_view, RigSolution* sol) {
  const int num_cameras = static_cast<int>(problem.cameras.size());
  std::vector<std::vector<double>> intr_norms(num_cameras);
  std::vector<int> intr_out(num_cameras, 0);
  for (std::size_t o = 0; o < final_residuals.size(); ++o) {
    ObservationResiduals& r = sol->intrinsic_residuals[o];
    r.after = final_residuals[o].after;
    r.projected = final_residuals[o].projected;
    for (std::size_t k = 0; k < r.after.size(); ++k) {
      r.outlier[k] = excluded[o][k];
      if (!r.projected[k] || rejected_view[o]) continue;
      if (excluded[o][k]) {
        ++intr_out[r.camera];
      } else {
        intr_norms[r.camera].push_back(r.after[k].norm());
      }
    }
  }
  int count = 0;
  for (int k = 0; k < num_cameras; ++k) {
    sol->per_camera_intrinsic.push_back(residual_stats(intr_norms[k], intr_out[k]));
    count += static_cast<int>(intr_norms[k].size());
  }
  return count;
}

// Where each parameter block sits in the covariance. The global blocks have columns in the solve's
// tangent space (`tangent` of them) and rows in the reported (ambient) layout, cov.names; the
// intrinsics' basis maps one to the other. Board poses are eliminated; fixed intrinsics that come
// with a covariance are `extra` columns, whose uncertainty is carried to first order.
struct CovarianceLayout {
  std::map<const double*, BlockRole> roles;
  int tangent = 0;
  std::vector<std::pair<int, int>> tangent_to_ambient;  // per global block: (tangent col, ambient row)
  std::vector<Eigen::MatrixXd> block_basis;
  bool intrinsics_term = false;  // fixed intrinsics with a covariance
  int num_extra = 0;
  std::vector<int> extra_col;  // per camera, -1: none
  int num_eliminated = 0;
};

CovarianceLayout lay_out_covariance(const RigProblem& problem, const RigSolveOptions& options,
                                    const GlassUnknowns& glass, BundleAdjustment* ba, RigCovariance* cov) {
  const int num_cameras = static_cast<int>(problem.cameras.size());
  Params& params = ba->params;
  const ceres::Problem& ceres_problem = *ba->problem;
  cov->camera_offset.assign(num_cameras, -1);
  cov->intrinsics_offset.assign(num_cameras, -1);
  cov->camera_tangent.assign(num_cameras, -1);
  cov->intrinsics_tangent.assign(num_cameras, -1);
  CovarianceLayout layout;
  const Eigen::MatrixXd lens_basis = lens_model_basis(options.lens);
  auto add_global = [&](const double* p, int size, const std::vector<std::string>& names,
                        const Eigen::MatrixXd& basis) {
    BlockRole role;
    role.col = layout.tangent;
    role.basis = basis;
    layout.roles[p] = role;
    layout.tangent_to_ambient.emplace_back(layout.tangent, static_cast<int>(cov->names.size()));
    layout.block_basis.push_back(basis.size() ? basis : Eigen::MatrixXd::Identity(size, size));
    layout.tangent += basis.size() ? static_cast<int>(basis.cols()) : size;
    cov->names.insert(cov->names.end(), names.begin(), names.end());
  };
  for (int k = 0; k < num_cameras; ++k) {
    if (k == problem.master || !ceres_problem.HasParameterBlock(params.camera(k))) continue;
    cov->camera_offset[k] = static_cast<int>(cov->names.size());
    cov->camera_tangent[k] = layout.tangent;
    const std::string& c = problem.cameras[k].name;
    add_global(params.camera(k), 6, {c + ".rx", c + ".ry", c + ".rz", c + ".tx", c + ".ty", c + ".tz"}, {});
  }
  if (glass.index) {
    cov->index_offset = static_cast<int>(cov->names.size());
    cov->index_tangent = layout.tangent;
    add_global(params.n(), 1, {"n"}, {});
  }
  if (glass.thickness) {
    cov->thickness_offset = static_cast<int>(cov->names.size());
    cov->thickness_tangent = layout.tangent;
    add_global(params.d(), 1, {"d"}, {});
  }
  static const char* kNames[kNumIntrinsics] = {"fx", "fy", "cx", "cy", "skew", "k1", "k2", "p1", "p2", "k3"};
  layout.intrinsics_term = !options.refine_intrinsics && !options.intrinsics_covariance.empty();
  layout.extra_col.assign(num_cameras, -1);
  for (int k = 0; k < num_cameras; ++k) {
    const double* intr = params.intrinsics(k);
    if (!ceres_problem.HasParameterBlock(intr)) continue;
    if (options.refine_intrinsics) {
      cov->intrinsics_offset[k] = static_cast<int>(cov->names.size());
      cov->intrinsics_tangent[k] = layout.tangent;
      std::vector<std::string> names;
      for (const char* n : kNames) names.push_back(problem.cameras[k].name + "." + n);
      add_global(intr, kNumIntrinsics, names, lens_basis);
    } else if (layout.intrinsics_term) {
      BlockRole role;
      role.extra = layout.extra_col[k] = layout.num_extra;
      layout.roles[intr] = role;
      layout.num_extra += kNumIntrinsics;
    }
  }
  for (std::size_t k = 0; k < params.num_board(); ++k) {
    if (ceres_problem.HasParameterBlock(params.board(k))) {
      layout.roles[params.board(k)].eliminate = layout.num_eliminated++;
    }
  }
  for (std::size_t k = 0; k < params.num_intrinsic_board(); ++k) {
    double* b = params.intrinsic_board(k);
    if (ceres_problem.HasParameterBlock(b)) layout.roles[b].eliminate = layout.num_eliminated++;
  }
  return layout;
}

// p of the noise estimate's 2N - p: the tangent size of every parameter the solve moves.
int free_parameter_count(const ceres::Problem& problem) {
  std::vector<double*> all;
  problem.GetParameterBlocks(&all);
  int num_free = 0;
  for (double* p : all) {
    if (!problem.IsParameterBlockConstant(p)) num_free += problem.ParameterBlockTangentSize(p);
  }
  return num_free;
}

// What the fixed intrinsics' uncertainty adds: d theta / d I = -(J_theta^T J_theta)^-1 J_theta^T
// J_I, reduced to the global rows; the cameras' intrinsics are independent estimates, so Sigma_I is
// block diagonal. Carried into cov.matrix only when the system is regular.
void add_fixed_intrinsics_term(const RigSolveOptions& options, const CovarianceLayout& layout,
                               const Eigen::MatrixXd& T, const Eigen::MatrixXd& H_inv,
                               const Eigen::MatrixXd& B, bool regular, RigCovariance* cov,
                               std::vector<std::string>* warnings) {
  const int dim = static_cast<int>(cov->names.size());
  const Eigen::MatrixXd S = -(T * H_inv * B);
  Eigen::MatrixXd term = Eigen::MatrixXd::Zero(dim, dim);
  std::vector<Eigen::MatrixXd> cross(layout.extra_col.size());
  for (std::size_t k = 0; k < layout.extra_col.size(); ++k) {
    if (layout.extra_col[k] < 0) continue;
    const auto S_k = S.middleCols<kNumIntrinsics>(layout.extra_col[k]);
    term += S_k * options.intrinsics_covariance[k] * S_k.transpose();
    cross[k] = S_k * options.intrinsics_covariance[k];
  }
  if (term.allFinite() && regular) {
    cov->matrix += term;
    cov->includes_intrinsics = true;
    cov->fixed_intrinsics_cross = std::move(cross);
  } else {
    warnings->push_back(
        "the intrinsics' uncertainty could not be carried into the 1 sigma (singular system)");
  }
}

// Every estimated parameter's 1 sigma from the covariance's diagonal, and a warning when n is
// poorly determined per pixel of noise.
void record_sigmas(const RigSolveOptions& options, const Eigen::VectorXd& unit_var, RigSolution* sol) {
  const RigCovariance& cov = sol->covariance;
  const Eigen::VectorXd sd = cov.matrix.diagonal().cwiseMax(0).cwiseSqrt();
  for (std::size_t k = 0; k < cov.camera_offset.size(); ++k) {
    if (cov.camera_offset[k] >= 0) {
      sol->camera_sigma[k].rotation_deg = sd.segment<3>(cov.camera_offset[k]) * 180 / M_PI;
      sol->camera_sigma[k].t_mm = sd.segment<3>(cov.camera_offset[k] + 3);
    }
    if (cov.intrinsics_offset[k] >= 0) {
      for (int i = 0; i < kNumIntrinsics; ++i)
        sol->camera_sigma[k].intrinsics[i] = sd(cov.intrinsics_offset[k] + i);
    }
  }
  if (cov.index_offset >= 0) sol->index.sigma = sd(cov.index_offset);
  if (cov.thickness_offset >= 0) sol->thickness_mm.sigma = sd(cov.thickness_offset);
  if (cov.index_offset >= 0) {
    const double per_px = std::sqrt(std::max(0.0, unit_var(cov.index_offset)));
    if (!cov.valid || per_px > options.index_sigma_warn_per_px) {
      std::ostringstream msg;
      msg.precision(3);
      msg << "n is poorly determined by this geometry: 1 sigma " << per_px << " per px of noise ("
          << sol->index.sigma << " at " << cov.noise_px
          << " px); add far-side cameras or tilt the board more";
      sol->warnings.push_back(msg.str());
    }
  }
}

// The largest correlations, n-d first when both are free (the pair the glass model is about).
std::vector<Correlation> largest_correlations(const RigCovariance& cov) {
  const int dim = static_cast<int>(cov.names.size());
  std::vector<Correlation> all;
  for (int i = 0; i < dim; ++i) {
    for (int j = i + 1; j < dim; ++j) {
      const double denom = std::sqrt(cov.matrix(i, i) * cov.matrix(j, j));
      if (!(denom > 0)) continue;
      all.push_back({cov.names[i], cov.names[j], cov.matrix(i, j) / denom});
    }
  }
  std::stable_sort(all.begin(), all.end(), [](const Correlation& a, const Correlation& b) {
    const bool an = a.a == "n" && a.b == "d", bn = b.a == "n" && b.b == "d";
    if (an != bn) return an;
    return std::abs(a.value) > std::abs(b.value);
  });
  if (all.size() > 10) all.resize(10);
  return all;
}

// The covariance of the global parameters from the reduced normal equations (board poses
// marginalised, not held fixed), at noise_px, and what follows from it: sigmas, correlations and
// the warnings of a singular or weak geometry.
void covariance_from_normal_equations(const RigSolveOptions& options, const CovarianceLayout& layout,
                                      const ceres::Problem& ceres_problem, const GlassUnknowns& glass,
                                      RigSolution* sol) {
  RigCovariance& cov = sol->covariance;
  const int dim = static_cast<int>(cov.names.size());
  const ReducedNormalEquations normal =
      reduce_normal_equations(ceres_problem, layout.roles, layout.num_eliminated, layout.tangent,
                              layout.num_extra, cov.view_field_px > 0);
  bool regular = false;
  const Eigen::MatrixXd H_inv = symmetric_inverse(normal.H, &regular);
  // Tangent -> reported (ambient) layout.
  Eigen::MatrixXd T = Eigen::MatrixXd::Zero(dim, layout.tangent);
  for (std::size_t b = 0; b < layout.tangent_to_ambient.size(); ++b) {
    const auto [tc, ar] = layout.tangent_to_ambient[b];
    T.block(ar, tc, layout.block_basis[b].rows(), layout.block_basis[b].cols()) = layout.block_basis[b];
  }
  const Eigen::MatrixXd unit = T * H_inv * T.transpose();
  cov.information = normal.H;
  cov.tangent_to_layout = T;
  cov.valid = regular && normal.ok && unit.allFinite();
  const bool ok = unit.allFinite();
  if (!cov.valid) {
    sol->warnings.push_back(
        "the Jacobian is rank deficient: the geometry does not determine every parameter" +
        std::string(ok ? " (sigmas from the pseudo-inverse)" : ""));
  }
  if (!ok) {
    cov.matrix.resize(0, 0);
    if (glass.index) {
      sol->index.sigma = std::numeric_limits<double>::infinity();
      sol->warnings.push_back("n cannot be determined by this geometry (covariance singular)");
    }
    return;
  }
  cov.matrix = unit * (cov.noise_px * cov.noise_px);
  if (cov.view_field_px > 0) {
    const Eigen::MatrixXd field = T * H_inv * normal.M * H_inv * T.transpose();
    if (field.allFinite()) cov.matrix += field * (cov.view_field_px * cov.view_field_px);
  }
  if (layout.intrinsics_term)
    add_fixed_intrinsics_term(options, layout, T, H_inv, normal.B, regular, &cov, &sol->warnings);
  record_sigmas(options, unit.diagonal(), sol);
  sol->correlations = largest_correlations(cov);
}

// The uncertainty of the estimate: every estimated parameter's sigma and the covariance of the
// global parameters, at the pixel noise given or estimated from the residuals (sqrt(SSR / dof)),
// with the views' error fields estimated from the same residuals (view_error_field.h).
void compute_covariance(const RigProblem& problem, const RigSolveOptions& options, const GlassUnknowns& glass,
                        const RoundResiduals& residuals, const ExcludedCorners& excluded,
                        int num_residual_corners, double cost, BundleAdjustment* ba, RigSolution* sol) {
  sol->camera_sigma.assign(problem.cameras.size(), CameraSigma{});
  sol->index = {sol->state.index, 0, glass.index};
  sol->thickness_mm = {sol->state.thickness_mm, 0, glass.thickness};
  RigCovariance& cov = sol->covariance;
  const CovarianceLayout layout = lay_out_covariance(problem, options, glass, ba, &cov);
  const int dof = 2 * num_residual_corners - free_parameter_count(*ba->problem);
  cov.noise_px = options.noise_px > 0 ? options.noise_px : (dof > 0 ? std::sqrt(2 * cost / dof) : 0);
  cov.view_field_px = options.view_error_fields
                          ? estimate_view_field_px(problem, residuals.global, excluded.global,
                                                   excluded.global_view, cov.noise_px)
                          : 0;
  if (options.compute_covariance && !cov.names.empty()) {
    covariance_from_normal_equations(options, layout, *ba->problem, glass, sol);
  }
}

}  // namespace

RigSolution calibrate_rig(const RigProblem& problem, const RigSolveOptions& options, const RigState& start) {
  check_options(problem, options);
  validate_rig_problem(problem);
  // Intrinsic views inform only the intrinsics: with them fixed they are left out.
  const bool intrinsic_views = options.refine_intrinsics && !problem.intrinsic_observations.empty();
  check_start(problem, start, intrinsic_views);
  RigSolution sol;
  sol.initial = start;
  sol.state = start;
  const GlassUnknowns glass = glass_unknowns(problem, options, &sol.warnings);
  check_view_spread(problem, options, start, intrinsic_views, glass, &sol.warnings);
  record_start_residuals(problem, options, start, intrinsic_views, &sol);

  // The bundle adjustment, re-solved without the outliers each round finds.
  const int num_cameras = static_cast<int>(problem.cameras.size());
  BundleAdjustment ba(start, options);
  ExcludedCorners excluded = no_corners_excluded(problem);
  RoundResiduals residuals;
  double cost = 0;
  const auto t0 = std::chrono::steady_clock::now();
  bool screen = options.screen_views && options.max_iterations > 0;
  // A start that already shows a wrong view is screened before any least squares: with few
  // cameras a plain solve can spread one wrong view over every set (two cameras, five sets: 3 px
  // everywhere) where nothing stands out any more.
  if (screen && start_has_a_wrong_view(problem, options, start)) {
    screen = false;
    screen_views_from(problem, options, start, intrinsic_views, glass, &ba, &excluded, &sol);
  }
  for (int round = 0;; ++round) {
    build_problem(problem, options, start, intrinsic_views, glass, excluded, &ba);
    if (options.max_iterations > 0) {
      solve_round(options, num_cameras, round, &ba, &sol);
    } else {
      sol.converged = true;
    }
    ba.params.write(&sol.state);
    if (screen) {
      // Otherwise once, after the first solve. A clean session goes on from that solve, unchanged;
      // one with views taken out (or a camera that moved) starts the rounds again from the robust
      // solution.
      screen = false;
      const bool converged = sol.converged;
      if (screen_views_from(problem, options, start, intrinsic_views, glass, &ba, &excluded, &sol)) {
        round = -1;
        continue;
      }
      ba.params.read(sol.state);
      sol.converged = converged;
    }
    residuals = round_residuals(problem, options, intrinsic_views, sol.state);
    const std::vector<double> norms = inlier_norms(residuals, excluded);
    cost = 0;
    for (double x : norms) cost += 0.5 * x * x;
    if (options.outlier_sigmas <= 0) break;
    if (!reject_outliers(residuals, norms, options, &excluded) || round >= options.max_outlier_rounds) break;
  }
  sol.solve_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();

  int num_residual_corners =
      summarise_global_residuals(problem, residuals.global, excluded.global, excluded.global_view, &sol);
  if (intrinsic_views) {
    num_residual_corners += summarise_intrinsic_residuals(problem, residuals.intrinsic, excluded.intrinsic,
                                                          excluded.intrinsic_view, &sol);
  }
  compute_covariance(problem, options, glass, residuals, excluded, num_residual_corners, cost, &ba, &sol);
  return sol;
}

ResidualStats residual_stats(const std::vector<double>& norms, int outliers) {
  ResidualStats s;
  s.count = static_cast<int>(norms.size());
  s.outliers = outliers;
  if (norms.empty()) return s;
  double sum = 0, sum2 = 0;
  for (double x : norms) {
    sum += x;
    sum2 += x * x;
  }
  s.mean_px = sum / s.count;  // eq. (15)
  s.rms_px = std::sqrt(sum2 / s.count);
  double var = 0;
  for (double x : norms) var += (x - s.mean_px) * (x - s.mean_px);
  s.std_px = std::sqrt(var / s.count);  // eq. (16)
  return s;
}

}  // namespace rigcal
