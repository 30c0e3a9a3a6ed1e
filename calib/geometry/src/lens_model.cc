#include "rigcal/calib/geometry/lens_model.h"

#include <Eigen/Dense>
#include <vector>

namespace rigcal {

Eigen::MatrixXd lens_model_basis(const LensModel& model) {
  std::vector<Eigen::Matrix<double, kNumIntrinsics, 1>> columns;
  auto pick = [&](std::initializer_list<int> params) {
    Eigen::Matrix<double, kNumIntrinsics, 1> c = Eigen::Matrix<double, kNumIntrinsics, 1>::Zero();
    for (int p : params) c(p) = 1;
    columns.push_back(c);
  };
  if (model.fix_aspect) {
    pick({kFx, kFy});
  } else {
    pick({kFx});
    pick({kFy});
  }
  pick({kCx});
  pick({kCy});
  if (!model.fix_skew) pick({kSkew});
  pick({kK1});
  pick({kK2});
  if (!model.fix_tangential) {
    pick({kP1});
    pick({kP2});
  }
  if (!model.fix_k3) pick({kK3});
  Eigen::MatrixXd B(kNumIntrinsics, static_cast<Eigen::Index>(columns.size()));
  for (std::size_t c = 0; c < columns.size(); ++c) B.col(static_cast<Eigen::Index>(c)) = columns[c];
  return B;
}

LensModelManifold::LensModelManifold(const LensModel& model) : basis_(lens_model_basis(model)) {
  // B has orthogonal columns, so its pseudo-inverse is (B^T B)^-1 B^T with a diagonal B^T B.
  pseudo_inverse_ = (basis_.transpose() * basis_).inverse() * basis_.transpose();
}

using Ambient = Eigen::Matrix<double, kNumIntrinsics, 1>;
using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

bool LensModelManifold::Plus(const double* x, const double* delta, double* x_plus_delta) const {
  Eigen::Map<Ambient> out(x_plus_delta);
  out = Eigen::Map<const Ambient>(x) + basis_ * Eigen::Map<const Eigen::VectorXd>(delta, basis_.cols());
  return true;
}

bool LensModelManifold::PlusJacobian(const double*, double* jacobian) const {
  Eigen::Map<RowMajor> J(jacobian, kNumIntrinsics, basis_.cols());
  J = basis_;
  return true;
}

bool LensModelManifold::Minus(const double* y, const double* x, double* y_minus_x) const {
  Eigen::Map<Eigen::VectorXd> out(y_minus_x, basis_.cols());
  out = pseudo_inverse_ * (Eigen::Map<const Ambient>(y) - Eigen::Map<const Ambient>(x));
  return true;
}

bool LensModelManifold::MinusJacobian(const double*, double* jacobian) const {
  Eigen::Map<RowMajor> J(jacobian, basis_.cols(), kNumIntrinsics);
  J = pseudo_inverse_;
  return true;
}

}  // namespace rigcal
