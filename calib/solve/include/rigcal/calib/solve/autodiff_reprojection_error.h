#pragma once
// The error term of the global bundle adjustment (the paper's eq. 14), for Ceres autodiff.
//
// One residual block covers the corners j of one observation: camera k seeing the board in set i.
// Its parameters are the board pose in the master frame B_i (X_master = R_i X_board + t_i), the
// camera's pose relative to the master C_k (X_k = R_k X_master + t_k, absent for the master, which
// is the identity), the glass's index n and thickness d (back cameras only) and, when refined, the
// camera's intrinsics. With A = C_k B_i the board -> camera transform
//   R_A = R_k R_i,   t_A = R_k t_i + t_k,
// the residual of corner j at board point P_j = (i_j s, j_j s, 0) and measured pixel x_kij is
//   e_kij = x_kij - p_kij,      p_kij = f (K_k, D_k, A, P_j)      front camera (eq. 10)
//                               p_kij = f_r(K_k, D_k, A, P_j, n, d) back camera (eq. 11)
// so that the sum over blocks of |e|^2 is eq. (14): the flag w of eq. (14) is the camera's side.
// Composing A once per block, not per corner, is what keeps the autodiff cheap: per corner only
// the refraction and the projection run in Jets. With a robust loss every corner gets its own block
// (the loss must see each corner's residual alone).
//
// The functor is templated on which parameter blocks exist so that Jets carry only the derivatives
// that are needed; Create picks the instance.

#include <ceres/autodiff_cost_function.h>
#include <ceres/cost_function.h>

#include <Eigen/Core>
#include <array>
#include <tuple>
#include <type_traits>
#include <utility>
#include <vector>

#include "rigcal/calib/formats/rig_config.h"
#include "rigcal/calib/geometry/camera_model.h"
#include "rigcal/calib/geometry/refractive_projection.h"

namespace rigcal {

// Parameter blocks, in this order: [intrinsics(10)] board(6) [camera(6)] [n(1) d(1)].
template <bool kIntrinsics, bool kCamera, bool kGlass>
class AutodiffReprojectionError {
 public:
  AutodiffReprojectionError(std::vector<Eigen::Vector3d> points, std::vector<Eigen::Vector2d> pixels,
                            Side side, const std::array<double, kNumIntrinsics>& fixed_intrinsics)
      : points_(std::move(points)),
        pixels_(std::move(pixels)),
        side_(side),
        fixed_intrinsics_(fixed_intrinsics),
        pinhole_(!kIntrinsics && fixed_intrinsics[kK1] == 0 && fixed_intrinsics[kK2] == 0 &&
                 fixed_intrinsics[kP1] == 0 && fixed_intrinsics[kP2] == 0 && fixed_intrinsics[kK3] == 0) {}

  template <typename... Ps>
  bool operator()(Ps... ps) const {
    constexpr std::size_t kCount = sizeof...(Ps);
    using T = std::remove_const_t<std::remove_pointer_t<std::tuple_element_t<kCount - 1, std::tuple<Ps...>>>>;
    const std::array<const T*, kCount> blocks{ps...};
    T* residuals = std::get<kCount - 1>(std::tie(ps...));

    std::size_t next = 0;
    [[maybe_unused]] std::array<T, kNumIntrinsics> fixed;
    const T* intrinsics = nullptr;
    if constexpr (kIntrinsics) {
      intrinsics = blocks[next++];
    } else {
      for (int k = 0; k < kNumIntrinsics; ++k) fixed[k] = T(fixed_intrinsics_[k]);
      intrinsics = fixed.data();
    }
    Eigen::Matrix<T, 3, 3> R_master_from_board;
    Eigen::Matrix<T, 3, 1> t_master_from_board;
    pose_block_rt(blocks[next++], &R_master_from_board, &t_master_from_board);
    Eigen::Matrix<T, 3, 3> R = R_master_from_board;
    Eigen::Matrix<T, 3, 1> t = t_master_from_board;
    if constexpr (kCamera) {
      Eigen::Matrix<T, 3, 3> R_camera_from_master;
      Eigen::Matrix<T, 3, 1> t_camera_from_master;
      pose_block_rt(blocks[next++], &R_camera_from_master, &t_camera_from_master);
      R = R_camera_from_master * R_master_from_board;
      t = R_camera_from_master * t_master_from_board + t_camera_from_master;
    }
    T n(1), d(0);  // no glass block: the camera projects directly
    if constexpr (kGlass) {
      n = blocks[next][0];
      d = blocks[next + 1][0];
    }
    const CameraFromBoard<T> A = make_camera_from_board<T>(R, t);
    for (std::size_t j = 0; j < points_.size(); ++j) {
      Eigen::Matrix<T, 3, 1> X;
      if (!board_point_in_camera<T>(A, side_, n, d, points_[j].cast<T>(), &X)) return false;
      Eigen::Matrix<T, 2, 1> px;
      if (pinhole_) {
        // No distortion to evaluate: eq. (2) alone, which saves a third of the Jet work.
        if (!(X(2) > T(0))) return false;
        const T x = X(0) / X(2), y = X(1) / X(2);
        px(0) = fixed_intrinsics_[kFx] * x + fixed_intrinsics_[kSkew] * y + fixed_intrinsics_[kCx];
        px(1) = fixed_intrinsics_[kFy] * y + fixed_intrinsics_[kCy];
      } else if (!project_camera_point<T>(intrinsics, X, &px)) {
        return false;
      }
      residuals[2 * j] = T(pixels_[j](0)) - px(0);
      residuals[2 * j + 1] = T(pixels_[j](1)) - px(1);
    }
    return true;
  }

  // The cost function for these corners; the caller passes the parameter blocks in the order above.
  static ceres::CostFunction* Create(std::vector<Eigen::Vector3d> points, std::vector<Eigen::Vector2d> pixels,
                                     Side side, const std::array<double, kNumIntrinsics>& fixed_intrinsics) {
    const int num_residuals = static_cast<int>(2 * points.size());
    auto* functor =
        new AutodiffReprojectionError(std::move(points), std::move(pixels), side, fixed_intrinsics);
    if constexpr (kIntrinsics && kCamera && kGlass) {
      return new ceres::AutoDiffCostFunction<AutodiffReprojectionError, ceres::DYNAMIC, kNumIntrinsics, 6, 6,
                                             1, 1>(functor, num_residuals);
    } else if constexpr (kIntrinsics && kCamera) {
      return new ceres::AutoDiffCostFunction<AutodiffReprojectionError, ceres::DYNAMIC, kNumIntrinsics, 6, 6>(
          functor, num_residuals);
    } else if constexpr (kIntrinsics && kGlass) {
      return new ceres::AutoDiffCostFunction<AutodiffReprojectionError, ceres::DYNAMIC, kNumIntrinsics, 6, 1,
                                             1>(functor, num_residuals);
    } else if constexpr (kIntrinsics) {
      return new ceres::AutoDiffCostFunction<AutodiffReprojectionError, ceres::DYNAMIC, kNumIntrinsics, 6>(
          functor, num_residuals);
    } else if constexpr (kCamera && kGlass) {
      return new ceres::AutoDiffCostFunction<AutodiffReprojectionError, ceres::DYNAMIC, 6, 6, 1, 1>(
          functor, num_residuals);
    } else if constexpr (kCamera) {
      return new ceres::AutoDiffCostFunction<AutodiffReprojectionError, ceres::DYNAMIC, 6, 6>(functor,
                                                                                              num_residuals);
    } else if constexpr (kGlass) {
      return new ceres::AutoDiffCostFunction<AutodiffReprojectionError, ceres::DYNAMIC, 6, 1, 1>(
          functor, num_residuals);
    } else {
      return new ceres::AutoDiffCostFunction<AutodiffReprojectionError, ceres::DYNAMIC, 6>(functor,
                                                                                           num_residuals);
    }
  }

 private:
  std::vector<Eigen::Vector3d> points_;
  std::vector<Eigen::Vector2d> pixels_;
  Side side_;
  std::array<double, kNumIntrinsics> fixed_intrinsics_;
  bool pinhole_;
};

// Runtime dispatch to the instance with exactly these blocks. Templated on whether the intrinsics
// are a block so that a caller instantiates (and compiles) only the four functors it can use.
template <bool kIntrinsics>
ceres::CostFunction* make_autodiff_reprojection_error(
    bool camera, bool glass, std::vector<Eigen::Vector3d> points, std::vector<Eigen::Vector2d> pixels,
    Side side, const std::array<double, kNumIntrinsics>& fixed_intrinsics) {
  auto p = std::move(points);
  auto x = std::move(pixels);
  if (camera && glass) {
    return AutodiffReprojectionError<kIntrinsics, true, true>::Create(std::move(p), std::move(x), side,
                                                                      fixed_intrinsics);
  }
  if (camera) {
    return AutodiffReprojectionError<kIntrinsics, true, false>::Create(std::move(p), std::move(x), side,
                                                                       fixed_intrinsics);
  }
  if (glass) {
    return AutodiffReprojectionError<kIntrinsics, false, true>::Create(std::move(p), std::move(x), side,
                                                                       fixed_intrinsics);
  }
  return AutodiffReprojectionError<kIntrinsics, false, false>::Create(std::move(p), std::move(x), side,
                                                                      fixed_intrinsics);
}

}  // namespace rigcal
