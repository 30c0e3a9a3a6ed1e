#include "rigcal/calib/solve/zhang_calibration.h"

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <sstream>

namespace rigcal {
namespace {

// Smallest angle between the vanishing lines of two views below which the planes count as
// parallel: parallel planes share their line at infinity, and then give Zhang's closed form no
// new constraint.
constexpr double kMinVanishingLineAngleDeg = 0.5;
constexpr int kMinPointsPerView = 6;

// Similarity taking the points to centroid 0 and mean distance sqrt(2) (Hartley's normalisation).
Eigen::Matrix3d normalising_transform(const std::vector<Eigen::Vector2d>& pts) {
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto& p : pts) mean += p;
  mean /= static_cast<double>(pts.size());
  double dist = 0;
  for (const auto& p : pts) dist += (p - mean).norm();
  dist /= static_cast<double>(pts.size());
  const double s = dist > 0 ? std::sqrt(2.0) / dist : 1.0;
  Eigen::Matrix3d T;
  T << s, 0, -s * mean(0), 0, s, -s * mean(1), 0, 0, 1;
  return T;
}

// Zhang's v_ij (eq. 8 of his paper): h_i^T B h_j = v_ij^T b with b = [B11 B12 B22 B13 B23 B33].
Eigen::Matrix<double, 6, 1> zhang_v(const Eigen::Matrix3d& H, int i, int j) {
  const Eigen::Vector3d hi = H.col(i), hj = H.col(j);
  Eigen::Matrix<double, 6, 1> v;
  v << hi(0) * hj(0), hi(0) * hj(1) + hi(1) * hj(0), hi(1) * hj(1), hi(2) * hj(0) + hi(0) * hj(2),
      hi(2) * hj(1) + hi(1) * hj(2), hi(2) * hj(2);
  return v;
}

// Pixel normalisation that keeps zero skew and unit aspect: K' = N K stays upper triangular.
Eigen::Matrix3d image_normalisation(int width, int height) {
  const double s = 1.0 / std::max(width, height);
  Eigen::Matrix3d N;
  N << s, 0, -0.5 * s * width, 0, s, -0.5 * s * height, 0, 0, 1;
  return N;
}

std::string view_context(const std::string& camera, size_t view) {
  std::ostringstream os;
  os << camera << ": view " << view;
  return os.str();
}

void validate(const std::vector<PlanarView>& views, int width, int height, const std::string& camera) {
  if (width <= 0 || height <= 0) {
    throw CalibrationInputError(camera + ": image size must be positive, got " + std::to_string(width) + "x" +
                                std::to_string(height));
  }
  if (views.size() < 3) {
    throw CalibrationInputError(camera + ": Zhang calibration needs at least 3 views of the board, got " +
                                std::to_string(views.size()));
  }
  for (size_t v = 0; v < views.size(); ++v) {
    const PlanarView& view = views[v];
    if (view.board.size() != view.pixels.size()) {
      throw CalibrationInputError(view_context(camera, v) + ": " + std::to_string(view.board.size()) +
                                  " board points but " + std::to_string(view.pixels.size()) + " pixels");
    }
    if (view.board.size() < kMinPointsPerView) {
      throw CalibrationInputError(view_context(camera, v) + ": needs at least " +
                                  std::to_string(kMinPointsPerView) + " points, got " +
                                  std::to_string(view.board.size()));
    }
    for (size_t k = 0; k < view.board.size(); ++k) {
      if (!view.board[k].allFinite() || !view.pixels[k].allFinite()) {
        throw CalibrationInputError(view_context(camera, v) + ", point " + std::to_string(k) +
                                    ": non-finite coordinate");
      }
      if (std::abs(view.board[k](2)) > 1e-9) {
        throw CalibrationInputError(view_context(camera, v) + ", point " + std::to_string(k) +
                                    ": board point is off the print plane z = 0");
      }
    }
  }
}

void check_not_parallel(const std::vector<Eigen::Matrix3d>& Hn, const std::string& camera) {
  std::vector<Eigen::Vector3d> lines;
  for (const auto& H : Hn) lines.push_back((H.inverse().transpose() * Eigen::Vector3d::UnitZ()).normalized());
  double max_angle = 0;
  for (size_t a = 0; a < lines.size(); ++a) {
    for (size_t b = a + 1; b < lines.size(); ++b) {
      const double c = std::min(1.0, std::abs(lines[a].dot(lines[b])));
      max_angle = std::max(max_angle, std::acos(c) * 180.0 / M_PI);
    }
  }
  if (max_angle < kMinVanishingLineAngleDeg) {
    std::ostringstream os;
    os << camera << ": all " << Hn.size() << " views are parallel (their vanishing lines differ by at most "
       << max_angle << " deg); tilt the board differently between views";
    throw CalibrationInputError(os.str());
  }
}

struct ZhangResidual {
  Eigen::Vector3d X;
  Eigen::Vector2d uv;
  bool tie_aspect;

  template <typename T>
  bool operator()(const T* intr, const T* pose, T* residual) const {
    T in[kNumIntrinsics];
    std::copy(intr, intr + kNumIntrinsics, in);
    if (tie_aspect) in[kFy] = in[kFx];
    const T Xb[3] = {T(X(0)), T(X(1)), T(X(2))};
    T Xr[3];
    ceres::AngleAxisRotatePoint(pose, Xb, Xr);
    const Eigen::Matrix<T, 3, 1> Xc(Xr[0] + pose[3], Xr[1] + pose[4], Xr[2] + pose[5]);
    Eigen::Matrix<T, 2, 1> px;
    if (!project_camera_point(in, Xc, &px)) return false;
    residual[0] = px(0) - T(uv(0));
    residual[1] = px(1) - T(uv(1));
    return true;
  }
};

}  // namespace

Eigen::Matrix3d estimate_homography(const std::vector<Eigen::Vector3d>& board,
                                    const std::vector<Eigen::Vector2d>& pixels) {
  if (board.size() != pixels.size() || board.size() < 4) {
    throw CalibrationInputError("homography needs >= 4 point pairs, got " + std::to_string(board.size()) +
                                " board points and " + std::to_string(pixels.size()) + " pixels");
  }
  std::vector<Eigen::Vector2d> xy;
  for (const auto& b : board) xy.emplace_back(b(0), b(1));
  const Eigen::Matrix3d Tb = normalising_transform(xy);
  const Eigen::Matrix3d Tp = normalising_transform(pixels);
  Eigen::MatrixXd A(2 * board.size(), 9);
  for (size_t k = 0; k < board.size(); ++k) {
    const Eigen::Vector3d X = Tb * xy[k].homogeneous();
    const Eigen::Vector3d u = Tp * pixels[k].homogeneous();
    A.row(2 * k) << X.transpose(), 0, 0, 0, -u(0) * X.transpose();
    A.row(2 * k + 1) << 0, 0, 0, X.transpose(), -u(1) * X.transpose();
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullV);
  const Eigen::Matrix<double, 9, 1> h = svd.matrixV().col(8);
  Eigen::Matrix3d Hn;
  Hn << h(0), h(1), h(2), h(3), h(4), h(5), h(6), h(7), h(8);
  const Eigen::Matrix3d H = Tp.inverse() * Hn * Tb;
  return H / H(2, 2);
}

Eigen::Matrix3d zhang_closed_form(const std::vector<Eigen::Matrix3d>& homographies, bool fix_skew, int width,
                                  int height, const std::string& camera) {
  const size_t min_views = fix_skew ? 2 : 3;
  if (homographies.size() < min_views) {
    throw CalibrationInputError(camera + ": the closed form needs at least " + std::to_string(min_views) +
                                " homographies, got " + std::to_string(homographies.size()));
  }
  const Eigen::Matrix3d N = image_normalisation(width, height);
  std::vector<Eigen::Matrix3d> Hn;
  for (const auto& H : homographies) Hn.push_back(N * H / (N * H).norm());
  check_not_parallel(Hn, camera);

  const int rows = static_cast<int>(2 * Hn.size()) + (fix_skew ? 1 : 0);
  Eigen::MatrixXd V(rows, 6);
  for (size_t k = 0; k < Hn.size(); ++k) {
    V.row(2 * k) = zhang_v(Hn[k], 0, 1).transpose();
    V.row(2 * k + 1) = (zhang_v(Hn[k], 0, 0) - zhang_v(Hn[k], 1, 1)).transpose();
  }
  if (fix_skew) V.row(rows - 1) << 0, 1, 0, 0, 0, 0;  // B12 = 0 <=> no skew
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(V, Eigen::ComputeFullV);
  Eigen::Matrix<double, 6, 1> b = svd.matrixV().col(5);
  if (b(0) < 0) b = -b;  // B is defined up to scale; B11 = lambda / fx^2 > 0

  const double B11 = b(0), B12 = b(1), B22 = b(2), B13 = b(3), B23 = b(4), B33 = b(5);
  const double den = B11 * B22 - B12 * B12;
  const double v0 = (B12 * B13 - B11 * B23) / den;
  const double lambda = B33 - (B13 * B13 + v0 * (B12 * B13 - B11 * B23)) / B11;
  if (!(den > 0) || !(lambda / B11 > 0)) {
    throw CalibrationInputError(camera +
                                ": Zhang's closed form has no positive-definite solution (views too "
                                "close to parallel or too noisy)");
  }
  const double alpha = std::sqrt(lambda / B11);
  const double beta = std::sqrt(lambda * B11 / den);
  const double gamma = fix_skew ? 0.0 : -B12 * alpha * alpha * beta / lambda;
  const double u0 = gamma * v0 / beta - B13 * alpha * alpha / lambda;
  Eigen::Matrix3d Kn;
  Kn << alpha, gamma, u0, 0, beta, v0, 0, 0, 1;
  const Eigen::Matrix3d K = N.inverse() * Kn;
  if (!K.allFinite()) throw CalibrationInputError(camera + ": Zhang's closed form gave a non-finite K");
  return K / K(2, 2);
}

Pose pose_from_homography(const Eigen::Matrix3d& H, const Eigen::Matrix3d& K) {
  const Eigen::Matrix3d M = K.inverse() * H;
  double lambda = 1.0 / M.col(0).norm();
  if (lambda * M(2, 2) < 0) lambda = -lambda;  // the board lies in front of the camera
  const Eigen::Vector3d r1 = lambda * M.col(0), r2 = lambda * M.col(1);
  Eigen::Matrix3d Q;
  Q << r1, r2, r1.cross(r2);
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(Q, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d R = svd.matrixU() * svd.matrixV().transpose();
  if (R.determinant() < 0) R = -R;
  return {R, lambda * M.col(2)};
}

ZhangResult calibrate_zhang(const std::vector<PlanarView>& views, int width, int height,
                            const ZhangOptions& options) {
  validate(views, width, height, options.camera);

  std::vector<Eigen::Matrix3d> homographies;
  for (const auto& view : views) homographies.push_back(estimate_homography(view.board, view.pixels));
  Eigen::Matrix3d K0 = zhang_closed_form(homographies, options.lens.fix_skew, width, height, options.camera);
  if (options.lens.fix_aspect) {
    const double f = 0.5 * (K0(0, 0) + K0(1, 1));
    K0(0, 0) = K0(1, 1) = f;
  }

  ZhangResult result;
  result.intrinsics = CameraIntrinsics::from_K_dist(K0, {0, 0, 0, 0, 0}, width, height);
  double* intr = result.intrinsics.p.data();
  std::vector<std::array<double, 6>> poses;
  for (const auto& H : homographies) poses.push_back(pose_to_params(pose_from_homography(H, K0)));

  ceres::Problem problem;
  size_t n_points = 0;
  for (size_t v = 0; v < views.size(); ++v) {
    for (size_t k = 0; k < views[v].board.size(); ++k) {
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<ZhangResidual, 2, kNumIntrinsics, 6>(
              new ZhangResidual{views[v].board[k], views[v].pixels[k], options.lens.fix_aspect}),
          nullptr, intr, poses[v].data());
      ++n_points;
    }
  }
  std::vector<int> fixed;
  if (options.lens.fix_aspect) fixed.push_back(kFy);
  if (options.lens.fix_skew) fixed.push_back(kSkew);
  if (options.fix_distortion) {
    for (int k = kK1; k <= kK3; ++k) fixed.push_back(k);
  } else {
    if (options.lens.fix_tangential) fixed.insert(fixed.end(), {kP1, kP2});
    if (options.lens.fix_k3) fixed.push_back(kK3);
  }
  if (!fixed.empty()) problem.SetManifold(intr, new ceres::SubsetManifold(kNumIntrinsics, fixed));

  ceres::Solver::Options solver_options;
  solver_options.linear_solver_type = ceres::DENSE_SCHUR;
  solver_options.max_num_iterations = options.max_iterations;
  solver_options.function_tolerance = 1e-15;
  solver_options.gradient_tolerance = 1e-15;
  solver_options.parameter_tolerance = 1e-15;
  solver_options.num_threads = 1;
  ceres::Solver::Summary summary;
  ceres::Solve(solver_options, &problem, &summary);
  if (!summary.IsSolutionUsable()) {
    throw CalibrationInputError(options.camera + ": refinement failed: " + summary.message);
  }
  if (options.lens.fix_aspect) intr[kFy] = intr[kFx];
  result.iterations = static_cast<int>(summary.iterations.size());

  double ssr = 0;
  for (size_t v = 0; v < views.size(); ++v) {
    double view_ssr = 0;
    for (size_t k = 0; k < views[v].board.size(); ++k) {
      double r[2];
      if (!ZhangResidual{views[v].board[k], views[v].pixels[k], false}(intr, poses[v].data(), r)) {
        throw CalibrationInputError(view_context(options.camera, v) +
                                    ": board behind the camera after refinement");
      }
      view_ssr += r[0] * r[0] + r[1] * r[1];
    }
    ssr += view_ssr;
    result.view_rms_px.push_back(std::sqrt(view_ssr / static_cast<double>(views[v].board.size())));
    result.camera_from_board.push_back(params_to_pose(poses[v].data()));
  }
  result.rms_px = std::sqrt(ssr / static_cast<double>(n_points));
  const int n_free = kNumIntrinsics - static_cast<int>(fixed.size()) + 6 * static_cast<int>(views.size());
  const int dof = 2 * static_cast<int>(n_points) - n_free;
  if (dof <= 0) {
    throw CalibrationInputError(options.camera + ": more parameters (" + std::to_string(n_free) +
                                ") than residuals (" + std::to_string(2 * n_points) + ")");
  }
  result.residual_sigma_px = std::sqrt(ssr / dof);

  // Sparse QR: the views' poses couple only through the intrinsics, and a dense SVD of the whole
  // Jacobian cost seconds for a few dozen views of a large board.
  ceres::Covariance::Options cov_options;
  cov_options.algorithm_type = ceres::SPARSE_QR;
  ceres::Covariance covariance(cov_options);
  std::vector<std::pair<const double*, const double*>> blocks{{intr, intr}};
  for (const auto& p : poses) blocks.emplace_back(p.data(), p.data());
  if (!covariance.Compute(blocks, &problem)) {
    throw CalibrationInputError(options.camera +
                                ": the calibration is degenerate (singular covariance); use more, "
                                "differently tilted views");
  }
  const double var = result.residual_sigma_px * result.residual_sigma_px;
  Eigen::Matrix<double, kNumIntrinsics, kNumIntrinsics, Eigen::RowMajor> C;
  covariance.GetCovarianceBlock(intr, intr, C.data());
  result.covariance = C * var;
  if (options.lens.fix_aspect) {  // fy is fx
    result.covariance.row(kFy) = result.covariance.row(kFx);
    result.covariance.col(kFy) = result.covariance.col(kFx);
  }
  for (int k = 0; k < kNumIntrinsics; ++k)
    result.sigma[k] = std::sqrt(std::max(0.0, result.covariance(k, k)));
  for (const auto& p : poses) {
    Eigen::Matrix<double, 6, 6, Eigen::RowMajor> P;
    covariance.GetCovarianceBlock(p.data(), p.data(), P.data());
    std::array<double, 6> s{};
    for (int k = 0; k < 6; ++k) s[k] = std::sqrt(std::max(0.0, P(k, k)) * var);
    result.pose_sigma.push_back(s);
  }
  return result;
}

}  // namespace rigcal
