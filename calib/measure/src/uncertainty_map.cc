#include "rigcal/calib/measure/uncertainty_map.h"

#include <ceres/jet.h>
#include <tbb/parallel_for.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <limits>

#include "rigcal/calib/measure/rig_point_projection.h"
#include "rigcal/calib/measure/triangulation.h"

namespace rigcal {

PlaneMap pair_uncertainty_map(const MeasurementRig& rig, int a, int b, const Pose& master_from_plane,
                              double x0, double x1, double y0, double y1, int cells) {
  PlaneMap map{master_from_plane, x0, x1, y0, y1, Eigen::MatrixXd::Constant(cells, cells, std::nan(""))};
  tbb::parallel_for(0, cells, [&](int row) {
    for (int col = 0; col < cells; ++col) {
      const Eigen::Vector3d X = master_from_plane * Eigen::Vector3d(x0 + (x1 - x0) * (col + 0.5) / cells,
                                                                    y0 + (y1 - y0) * (row + 0.5) / cells, 0);
      std::vector<PointObservation> obs;
      for (int k : {a, b}) {
        const MeasurementCamera& c = rig.cameras[static_cast<std::size_t>(k)];
        Eigen::Vector2d px;
        if (!project_rig_point<double>(c.intrinsics.data(), c.camera_from_master.data(), Side::kFront,
                                       nullptr, 1.0, 0.0, X, &px) ||
            px.x() < 0 || px.y() < 0 || px.x() > c.width - 1 || px.y() > c.height - 1) {
          break;
        }
        obs.push_back({k, px});
      }
      if (obs.size() < 2) continue;
      TriangulationOptions options;
      options.start = &X;
      try {
        map.sigma_mm(row, col) = std::sqrt(triangulate_point(rig, obs, options).covariance().trace());
      } catch (const TriangulationError&) {
        // Parallel rays: no sigma to draw, the cell stays empty.
      }
    }
  });
  return map;
}

Eigen::MatrixXd projection_uncertainty(const MeasurementRig& rig, int camera, double distance_mm, int cells_x,
                                       int cells_y) {
  if (!rig.has_covariance) return {};
  using Jet = ceres::Jet<double, kCameraParameters>;
  const MeasurementCamera& c = rig.cameras[static_cast<std::size_t>(camera)];
  const int first = kCameraParameters * camera;
  const Eigen::MatrixXd sigma = rig.covariance.block(first, first, kCameraParameters, kCameraParameters);
  const Pose pose = params_to_pose(c.camera_from_master.data());
  Eigen::MatrixXd out = Eigen::MatrixXd::Constant(cells_y, cells_x, std::nan(""));
  for (int row = 0; row < cells_y; ++row) {
    for (int col = 0; col < cells_x; ++col) {
      const Eigen::Vector2d px((col + 0.5) * c.width / cells_x, (row + 0.5) * c.height / cells_y);
      Eigen::Vector2d xn;
      if (!pixel_to_normalized(c.intrinsics.data(), px, &xn)) continue;
      // The fixed point of the master frame that the calibrated camera sees at px.
      const Eigen::Vector3d X = pose.inverse() * (Eigen::Vector3d(xn.x(), xn.y(), 1) * distance_mm);
      std::array<Jet, kPoseParameters> p;
      std::array<Jet, kNumIntrinsics> k;
      for (int i = 0; i < kPoseParameters; ++i) p[i] = Jet(c.camera_from_master[i], i);
      for (int i = 0; i < kNumIntrinsics; ++i) k[i] = Jet(c.intrinsics[i], kPoseParameters + i);
      Eigen::Matrix<Jet, 2, 1> projected;
      if (!project_rig_point<Jet>(k.data(), p.data(), Side::kFront, nullptr, Jet(1), Jet(0),
                                  X.cast<Jet>().eval(), &projected)) {
        continue;
      }
      Eigen::Matrix<double, 2, kCameraParameters> J;
      J.row(0) = projected(0).v.transpose();
      J.row(1) = projected(1).v.transpose();
      const Eigen::Matrix2d C = J * sigma * J.transpose();
      out(row, col) =
          std::sqrt(std::max(0.0, Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(C).eigenvalues()(1)));
    }
  }
  return out;
}

}  // namespace rigcal
