#pragma once
// The pixel error model beyond independent corner noise: a smooth error field per view.
//
// A detector's corners are not wrong independently. Blur, the glass, the lens' residual field and
// the sub-pixel refinement's response to perspective move all of a view's corners together by a
// little: measured on rendered sessions against their truth, 0.002-0.003 px of a view's 0.014 px
// per-corner error is an affine field of that view. Small as it is, it does not average out over a
// view's N corners as independent noise does: for the view's pose it weighs as much as
// independent noise of sqrt(N) times its size, and a pose from one view of 182 corners is then
// twice as uncertain as sigma^2 (J^T J)^-1 says.
//
// The model: the residuals of view v are
//   r_v = e_v + B_v c_v,   e_v ~ N(0, sigma^2 I),   c_v ~ N(0, tau^2 I_6),
// with B_v the affine field of the view's corners about their centre, in units of their RMS
// radius rho_v (shift x, shift y, x and y of (p - p_mean) / rho_v into each coordinate), so that
// tau is in pixels at a corner rho_v from the centre. An estimate theta = (J^T J)^-1 J^T r then has
//   Cov(theta) = sigma^2 (J^T J)^-1 + tau^2 (J^T J)^-1 [sum_v J_v^T B_v B_v^T J_v] (J^T J)^-1.
//
// tau is estimated from a solution's residuals: the least-squares field c_v of each global view in
// a set seen by K >= 2 cameras, whose squared size beyond what the noise alone gives,
// |c_v|^2 - sigma^2 tr((B_v^T B_v)^-1), has expectation 6 tau^2 f_v. The solve absorbs the rest of
// the field into the set's board pose (shared by its K views) and the camera's pose (shared by its
// S views): f_v = 1 - 1/K - 1/S. A view seen alone (an intrinsic view, a set of one camera) says
// nothing of tau, its board pose absorbing the whole field.
//
// The fields' sizes have a long tail (a few views of a pose the detector or the glass treats
// worse), and the tail is what makes per-set measurements scatter: the mean over all views is the
// estimate, not a robust one: the mean of the lower three quarters of the views left 5 in 90 clean
// rendered calibrations with a camera "moved" by 0.03-0.13 mm. A camera that did move inflates it (its views
// after the move fit badly), but less than its own step: in the rendered test of a 0.3 mm move the step's T
// is 145 against the threshold of 40, and once it is found the re-solve without its views after the move
// estimates tau again, and T is 546 309.

#include <Eigen/Core>
#include <vector>

#include "rigcal/calib/solve/rig_problem.h"

namespace rigcal {

struct ObservationResiduals;  // rig_calibration.h, which includes this header

struct PixelErrorModel {
  double noise_px = 0;       // sigma, per coordinate
  double view_field_px = 0;  // tau, per field coefficient
};

// B_v (2N x 6, rows x0, y0, x1, y1, ...) of a view's pixels; zero when they have no extent.
Eigen::MatrixXd view_field_basis(const std::vector<Eigen::Vector2d>& pixels);

// B_v^T X for a view whose rows of X come a corner at a time (the solve's residual blocks, one per
// corner under a robust loss), before the view's centre and radius are known: B_v is affine in the
// pixel, so the sums over its x and y rows of X, plain and times the corner's x and y, give it once
// the view is complete. The same B_v as view_field_basis.
class ViewFieldProduct {
 public:
  explicit ViewFieldProduct(Eigen::Index cols) : sums_(Eigen::MatrixXd::Zero(6, cols)) {}
  // One corner: its pixel and its x and y rows of X.
  void add(const Eigen::Vector2d& pixel, const Eigen::Ref<const Eigen::RowVectorXd>& x_row,
           const Eigen::Ref<const Eigen::RowVectorXd>& y_row);
  // B_v^T X (6 x cols); empty when the corners have no extent.
  Eigen::MatrixXd product() const;

 private:
  int corners_ = 0;
  Eigen::Vector2d sum_p_ = Eigen::Vector2d::Zero();
  double sum_p2_ = 0;
  Eigen::MatrixXd sums_;  // rows: x rows, p_x x rows, p_y x rows; the same of the y rows
};

// tau from the global views' residuals at a solution (parallel to problem.observations; corners
// that `excluded` marks, per corner, and views that `excluded_view` marks are left out) at noise
// sigma. 0 when no view can tell or the fields are no larger than the noise makes them.
double estimate_view_field_px(const RigProblem& problem, const std::vector<ObservationResiduals>& global,
                              const std::vector<std::vector<bool>>& excluded,
                              const std::vector<bool>& excluded_view, double noise_px);

}  // namespace rigcal
