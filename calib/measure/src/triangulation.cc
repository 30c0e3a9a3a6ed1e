#include "rigcal/calib/measure/triangulation.h"

#include <ceres/jet.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <array>
#include <cmath>
#include <map>
#include <sstream>

namespace rigcal {

namespace {

// Derivative slots of the full evaluation: the point, the camera's pose and intrinsics, n and d.
constexpr int kPointSlot = 0;
constexpr int kCameraSlot = 3;
constexpr int kGlassSlot = kCameraSlot + kCameraParameters;
constexpr int kSlots = kGlassSlot + 2;

bool glass_is_calibrated(const TriangulationOptions& options, const MeasurementCamera& camera) {
  return options.plate && options.plate->from_calibration && camera.side == Side::kBack;
}

// The projection of X into the camera with derivatives in the slots: the point's, and the camera's
// blocks and the calibrated glass's n, d.
bool project_with_camera_jet(const MeasurementCamera& camera, const TriangulationOptions& options,
                             const Eigen::Vector3d& X, Eigen::Matrix<ceres::Jet<double, kSlots>, 2, 1>* px) {
  using Jet = ceres::Jet<double, kSlots>;
  Eigen::Matrix<Jet, 3, 1> Xj;
  for (int i = 0; i < 3; ++i) Xj(i) = Jet(X(i), kPointSlot + i);
  std::array<Jet, kPoseParameters> pose;
  std::array<Jet, kNumIntrinsics> intrinsics;
  for (int i = 0; i < kPoseParameters; ++i) pose[i] = Jet(camera.camera_from_master[i], kCameraSlot + i);
  for (int i = 0; i < kNumIntrinsics; ++i) {
    intrinsics[i] = Jet(camera.intrinsics[i], kCameraSlot + kPoseParameters + i);
  }
  const double n = options.plate ? options.plate->index : 1;
  const double d = options.plate ? options.plate->thickness_mm : 0;
  const bool glass = glass_is_calibrated(options, camera);
  const Jet nj = glass ? Jet(n, kGlassSlot) : Jet(n);
  const Jet dj = glass ? Jet(d, kGlassSlot + 1) : Jet(d);
  return project_rig_point<Jet>(intrinsics.data(), pose.data(), camera.side, options.plate, nj, dj, Xj, px);
}

// The camera's blocks as numbers, computed once per point: the solve over X differentiates X only.
struct FixedCamera {
  const MeasurementCamera* camera;
  Eigen::Matrix3d R;
  Eigen::Vector3d t;
};

bool project_with_point_jet(const FixedCamera& c, const TriangulationOptions& options,
                            const Eigen::Vector3d& X, Eigen::Matrix<ceres::Jet<double, 3>, 2, 1>* px) {
  using Jet = ceres::Jet<double, 3>;
  Eigen::Matrix<Jet, 3, 1> Xj;
  for (int i = 0; i < 3; ++i) Xj(i) = Jet(X(i), i);
  std::array<Jet, kNumIntrinsics> intrinsics;
  for (int i = 0; i < kNumIntrinsics; ++i) intrinsics[i] = Jet(c.camera->intrinsics[i]);
  const Jet n(options.plate ? options.plate->index : 1);
  const Jet d(options.plate ? options.plate->thickness_mm : 0);
  return project_rig_point<Jet>(intrinsics.data(), c.R.cast<Jet>().eval(), c.t.cast<Jet>().eval(),
                                c.camera->side, options.plate, n, d, Xj, px);
}

// Residuals pi(X) - u (2m) and J = d pi / d X at X; the camera X does not project into, or -1.
int residuals_at(const std::vector<FixedCamera>& cameras, const std::vector<PointObservation>& observations,
                 const TriangulationOptions& options, const Eigen::Vector3d& X, Eigen::VectorXd* r,
                 Eigen::MatrixXd* J) {
  const Eigen::Index m = static_cast<Eigen::Index>(observations.size());
  r->resize(2 * m);
  J->resize(2 * m, 3);
  for (Eigen::Index k = 0; k < m; ++k) {
    const PointObservation& o = observations[static_cast<std::size_t>(k)];
    Eigen::Matrix<ceres::Jet<double, 3>, 2, 1> px;
    if (!project_with_point_jet(cameras[static_cast<std::size_t>(k)], options, X, &px)) return o.camera;
    for (int a = 0; a < 2; ++a) {
      (*r)(2 * k + a) = px(a).a - o.px(a);
      J->row(2 * k + a) = px(a).v.transpose();
    }
  }
  return -1;
}

// The point nearest every camera's straight ray (least squares over the rays' perpendicular
// distances): refraction by a plate moves it by about the plate's lateral shift, which the
// reprojection solve then removes.
Eigen::Vector3d linear_start(const MeasurementRig& rig, const std::vector<PointObservation>& observations) {
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (const PointObservation& o : observations) {
    const MeasurementCamera& camera = rig.cameras[static_cast<std::size_t>(o.camera)];
    Eigen::Vector2d xn;
    if (!pixel_to_normalized(camera.intrinsics.data(), o.px, &xn)) {
      std::ostringstream msg;
      msg << "camera " << camera.name << ": pixel (" << o.px.x() << ", " << o.px.y()
          << ") cannot be undistorted (outside the lens model's range?)";
      throw TriangulationError(msg.str());
    }
    const Pose pose = params_to_pose(camera.camera_from_master.data());
    const Eigen::Vector3d dir = (pose.R.transpose() * Eigen::Vector3d(xn.x(), xn.y(), 1)).normalized();
    const Eigen::Vector3d centre = -(pose.R.transpose() * pose.t);
    const Eigen::Matrix3d M = Eigen::Matrix3d::Identity() - dir * dir.transpose();
    A += M;
    b += M * centre;
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(A);
  if (!(eig.eigenvalues()(0) > 1e-9 * eig.eigenvalues()(2))) {
    throw TriangulationError("the cameras' rays are parallel: the point's depth is not determined");
  }
  return A.ldlt().solve(b);
}

std::string camera_list(const MeasurementRig& rig, const std::vector<PointObservation>& observations) {
  std::string out;
  for (const PointObservation& o : observations) {
    if (!out.empty()) out += ", ";
    out += rig.cameras[static_cast<std::size_t>(o.camera)].name;
  }
  return out;
}

// Levenberg-Marquardt on the point's three coordinates. It converges quadratically: once a step is
// below 1e-9 of the point's distance from the origin, the next would be at rounding.
struct Minimum {
  Eigen::Vector3d X;
  Eigen::VectorXd r;  // pi(X) - u at X
  Eigen::MatrixXd J;  // d pi / d X at X
};

Minimum minimise_reprojection(const MeasurementRig& rig, const std::vector<PointObservation>& observations,
                              const TriangulationOptions& options, Eigen::Vector3d X) {
  std::vector<FixedCamera> cameras;
  for (const PointObservation& o : observations) {
    const MeasurementCamera& camera = rig.cameras[static_cast<std::size_t>(o.camera)];
    const Pose pose = params_to_pose(camera.camera_from_master.data());
    cameras.push_back({&camera, pose.R, pose.t});
  }
  Eigen::VectorXd r, r_new;
  Eigen::MatrixXd J, J_new;
  const int behind = residuals_at(cameras, observations, options, X, &r, &J);
  if (behind >= 0) {
    throw TriangulationError("the rays of " + camera_list(rig, observations) +
                             " do not meet in front of camera " +
                             rig.cameras[static_cast<std::size_t>(behind)].name +
                             (options.plate ? " (or it is not beyond the glass plate)" : ""));
  }
  double cost = r.squaredNorm();
  double lambda = 1e-6;
  for (int iter = 0; iter < options.max_iterations; ++iter) {
    Eigen::Matrix3d damped = J.transpose() * J;
    damped.diagonal() *= 1 + lambda;
    const Eigen::Vector3d step = -damped.ldlt().solve(J.transpose() * r);
    if (!step.allFinite()) break;
    const Eigen::Vector3d candidate = X + step;
    const bool projects = residuals_at(cameras, observations, options, candidate, &r_new, &J_new) < 0;
    const double cost_new = projects ? r_new.squaredNorm() : std::numeric_limits<double>::infinity();
    if (cost_new <= cost) {
      X = candidate;
      std::swap(r, r_new);
      std::swap(J, J_new);
      cost = cost_new;
      lambda = std::max(lambda / 10, 1e-12);
      if (step.norm() <= 1e-9 * (1 + X.norm())) break;
    } else {
      lambda *= 10;
      if (lambda > 1e12) break;  // no step lowers the cost: X is the minimum to rounding
    }
  }
  return {X, r, J};
}

}  // namespace

TriangulatedPoint triangulate_point(const MeasurementRig& rig,
                                    const std::vector<PointObservation>& observations,
                                    const TriangulationOptions& options) {
  std::map<int, int> uses;
  for (const PointObservation& o : observations) {
    if (o.camera < 0 || o.camera >= static_cast<int>(rig.cameras.size())) {
      throw TriangulationError("camera index " + std::to_string(o.camera) + " is not a camera of the rig");
    }
    if (!o.px.allFinite())
      throw TriangulationError("a pixel of camera " + rig.cameras[o.camera].name + " is not finite");
    ++uses[o.camera];
  }
  if (uses.size() < 2) {
    throw TriangulationError(
        "a point needs two cameras or more; it is seen by " +
        (uses.empty() ? std::string("none") : rig.cameras[uses.begin()->first].name + " only"));
  }
  TriangulatedPoint out;
  out.cameras = static_cast<int>(uses.size());
  const Eigen::Vector3d start = options.start ? *options.start : linear_start(rig, observations);
  const Minimum minimum = minimise_reprojection(rig, observations, options, start);
  out.X_mm = minimum.X;

  // J (2m x 3) and, with the calibration term, J_theta over the used cameras' blocks and n, d.
  const bool calibration = options.calibration_uncertainty && rig.has_covariance;
  const bool glass = calibration && options.plate && options.plate->from_calibration;
  std::map<int, int> column;  // camera -> first column of its block in J_theta
  if (calibration) {
    for (const auto& [camera, count] : uses) {
      column[camera] = static_cast<int>(out.parameters.size());
      for (int i = 0; i < kCameraParameters; ++i) out.parameters.push_back(kCameraParameters * camera + i);
    }
    if (glass) {
      out.parameters.push_back(rig.index_parameter());
      out.parameters.push_back(rig.thickness_parameter());
    }
  }
  const Eigen::Index m = static_cast<Eigen::Index>(observations.size());
  Eigen::MatrixXd J = minimum.J;
  Eigen::MatrixXd J_theta = Eigen::MatrixXd::Zero(2 * m, static_cast<Eigen::Index>(out.parameters.size()));
  for (Eigen::Index k = 0; calibration && k < m; ++k) {
    const PointObservation& o = observations[static_cast<std::size_t>(k)];
    const MeasurementCamera& camera = rig.cameras[static_cast<std::size_t>(o.camera)];
    Eigen::Matrix<ceres::Jet<double, kSlots>, 2, 1> px;
    if (!project_with_camera_jet(camera, options, out.X_mm, &px)) {
      throw TriangulationError("the rays of " + camera_list(rig, observations) +
                               " do not meet in front of camera " + camera.name);
    }
    for (int a = 0; a < 2; ++a) {
      const Eigen::Index row = 2 * k + a;
      J.row(row) = px(a).v.segment<3>(kPointSlot).transpose();
      J_theta.block(row, column[o.camera], 1, kCameraParameters) =
          px(a).v.segment<kCameraParameters>(kCameraSlot).transpose();
      if (glass) J_theta.block(row, J_theta.cols() - 2, 1, 2) = px(a).v.segment<2>(kGlassSlot).transpose();
    }
  }
  const double sum_sq = minimum.r.squaredNorm();
  out.rms_px = std::sqrt(sum_sq / static_cast<double>(m));
  const Eigen::Matrix3d H = J.transpose() * J;
  const Eigen::FullPivLU<Eigen::Matrix3d> lu(H);
  if (lu.rank() < 3)
    throw TriangulationError("the point's position is not determined (rays parallel at the solution)");
  const Eigen::Matrix3d H_inv = lu.inverse();
  const double sigma = options.pixel_sigma_px > 0 ? options.pixel_sigma_px : rig.pixel_sigma_px;
  out.covariance_pixel = sigma * sigma * H_inv;
  if (calibration) {
    out.has_calibration_term = true;
    out.sensitivity = -(H_inv * J.transpose() * J_theta);
    if (options.calibration_covariance) {
      const Eigen::Index p = static_cast<Eigen::Index>(out.parameters.size());
      Eigen::MatrixXd sub(p, p);
      for (Eigen::Index i = 0; i < p; ++i) {
        for (Eigen::Index j = 0; j < p; ++j) sub(i, j) = rig.covariance(out.parameters[i], out.parameters[j]);
      }
      out.covariance_calibration = out.sensitivity * sub * out.sensitivity.transpose();
    }
  }
  return out;
}

}  // namespace rigcal
