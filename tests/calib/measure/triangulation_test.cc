// triangulate_point against independent truth: points of a synthetic rig with pixels from an
// independent ray tracer (the vector form of Snell's law at both faces of the plate), and its
// covariance against Monte-Carlo scatter over pixel noise and over independent calibrations.

#include "rigcal/calib/measure/triangulation.h"

#include <gtest/gtest.h>

#include <Eigen/LU>
#include <random>

#include "support/solved_rig.h"

namespace rigcal {
namespace {

// Snell's law in vector form: the unit direction a refracted at a face with unit normal N (against
// a) from index n1 into n2.
Eigen::Vector3d refract(const Eigen::Vector3d& a, const Eigen::Vector3d& N, double n1, double n2) {
  const double eta = n1 / n2;
  const double cos_i = -a.dot(N);
  const double cos_t = std::sqrt(1 - eta * eta * (1 - cos_i * cos_i));
  return (eta * a + (eta * cos_i - cos_t) * N).normalized();
}

// Where the ray from camera centre C (plate frame, z > d) through exit point Q on z = d lands at
// height z, after the glass and the air below it.
Eigen::Vector3d trace_down(const Eigen::Vector3d& C, const Eigen::Vector2d& Q, double z, double n, double d) {
  const Eigen::Vector3d top(Q.x(), Q.y(), d);
  const Eigen::Vector3d up(0, 0, 1);
  const Eigen::Vector3d in_glass = refract((top - C).normalized(), up, 1, n);
  const Eigen::Vector3d bottom = top + in_glass * (-d / in_glass.z());
  const Eigen::Vector3d below = refract(in_glass, up, n, 1);
  return bottom + below * ((z - bottom.z()) / below.z());
}

// The exit point of the ray from C to P by Newton's method on trace_down (numeric Jacobian).
Eigen::Vector3d traced_exit_point(const Eigen::Vector3d& C, const Eigen::Vector3d& P, double n, double d) {
  Eigen::Vector2d Q = (P + (C - P) * ((d - P.z()) / (C.z() - P.z()))).head<2>();
  for (int iter = 0; iter < 50; ++iter) {
    const Eigen::Vector2d f = trace_down(C, Q, P.z(), n, d).head<2>() - P.head<2>();
    if (f.norm() < 1e-13) break;
    Eigen::Matrix2d J;
    for (int a = 0; a < 2; ++a) {
      Eigen::Vector2d h = Q;
      h(a) += 1e-6;
      J.col(a) = (trace_down(C, h, P.z(), n, d).head<2>() - P.head<2>() - f) / 1e-6;
    }
    Q -= J.inverse() * f;
  }
  return {Q.x(), Q.y(), d};
}

// The pixel of master-frame X in camera k, through the plate for a back camera (when given),
// from the tracer above, not from rigcal's projection.
Eigen::Vector2d traced_pixel(const MeasurementRig& rig, int k, const GlassPlate* plate,
                             const Eigen::Vector3d& X) {
  const MeasurementCamera& cam = rig.cameras[static_cast<std::size_t>(k)];
  const Pose camera_from_master = params_to_pose(cam.camera_from_master.data());
  Eigen::Vector3d seen = X;
  if (plate && cam.side == Side::kBack) {
    const Pose& pm = plate->plate_from_master;
    const Eigen::Vector3d C = pm * camera_from_master.inverse().t;
    seen = pm.inverse() * traced_exit_point(C, pm * X, plate->index, plate->thickness_mm);
  }
  Eigen::Vector2d px;
  EXPECT_TRUE(project_camera_point<double>(cam.intrinsics.data(), camera_from_master * seen, &px));
  return px;
}

struct Fixture {
  testing::SyntheticRig synthetic = testing::make_synthetic_rig(testing::distorted_four_camera_rig(0, 1));
  MeasurementRig rig = measurement_rig(testing::calibration_at(synthetic.problem, synthetic.truth), "truth");
  // The board of the first set as the plate: its print at z = 0, the glass towards the back cameras.
  GlassPlate plate{synthetic.truth.master_from_board[0].inverse(), 4, 1.5, false};

  // Points behind the plate as the back cameras see it: across the board, on the print and 10
  // and 40 mm in front of it.
  std::vector<Eigen::Vector3d> points() const {
    std::vector<Eigen::Vector3d> out;
    for (double z : {0.0, -10.0, -40.0}) {
      for (double x : {10.0, 80.0, 150.0}) {
        for (double y : {5.0, 70.0, 140.0})
          out.push_back(plate.plate_from_master.inverse() * Eigen::Vector3d(x, y, z));
      }
    }
    return out;
  }
};

std::vector<PointObservation> observe(const Fixture& f, const std::vector<int>& cameras,
                                      const GlassPlate* plate, const Eigen::Vector3d& X) {
  std::vector<PointObservation> obs;
  for (int k : cameras) obs.push_back({k, traced_pixel(f.rig, k, plate, X)});
  return obs;
}

TEST(Triangulation, ExactPixelsThroughTheGlassGiveTheTruePoint) {
  const Fixture f;
  TriangulationOptions options;
  options.plate = &f.plate;
  for (const std::vector<int>& cameras :
       std::vector<std::vector<int>>{{0, 1}, {2, 3}, {0, 2}, {1, 3}, {0, 1, 2, 3}}) {
    for (const Eigen::Vector3d& X : f.points()) {
      const TriangulatedPoint p = triangulate_point(f.rig, observe(f, cameras, &f.plate, X), options);
      EXPECT_LT((p.X_mm - X).norm(), 1e-7) << "cameras " << cameras.front() << ".." << cameras.back();
      EXPECT_LT(p.rms_px, 1e-7);
      EXPECT_EQ(p.cameras, static_cast<int>(cameras.size()));
      EXPECT_FALSE(p.has_calibration_term);  // the truth carries no covariance
    }
  }
}

// The exactness test of the refraction in the ray: the same points seen without glass and
// triangulated directly, and seen through it and triangulated through it, agree to rounding; taken
// as straight, the back cameras' rays put them far off.
TEST(Triangulation, ThroughTheGlassMatchesTheSamePointsSeenWithoutIt) {
  const Fixture f;
  TriangulationOptions through;
  through.plate = &f.plate;
  double straight_error = 0;
  for (const Eigen::Vector3d& X : f.points()) {
    const TriangulatedPoint direct = triangulate_point(f.rig, observe(f, {2, 3}, nullptr, X));
    const TriangulatedPoint refracted = triangulate_point(f.rig, observe(f, {2, 3}, &f.plate, X), through);
    EXPECT_LT((direct.X_mm - refracted.X_mm).norm(), 1e-7);
    const TriangulatedPoint ignored = triangulate_point(f.rig, observe(f, {2, 3}, &f.plate, X));
    straight_error = std::max(straight_error, (ignored.X_mm - X).norm());
  }
  // 4 mm of n = 1.5 glass shifts a ray by about d (1 - 1/n) = 1.3 mm along the normal.
  EXPECT_GT(straight_error, 0.5);
}

// The board's own corners: pixels from the solve's projection (eq. 9) triangulate back to the
// corners through the board's glass.
TEST(Triangulation, BoardCornersThroughTheBoardMatchTheSolvesProjection) {
  const Fixture f;
  const RigProblem& problem = f.synthetic.problem;
  TriangulationOptions options;
  options.plate = &f.plate;
  const Pose& master_from_board = f.synthetic.truth.master_from_board[0];
  int checked = 0;
  for (int id : {0, 50, 100, 181}) {
    std::vector<PointObservation> obs;
    for (int k = 0; k < 4; ++k) {
      const Pose camera_from_board = f.synthetic.truth.camera_from_master[k] * master_from_board;
      const auto pose = pose_to_params(camera_from_board);
      Eigen::Vector2d px;
      ASSERT_TRUE(project_board_point<double>(problem.cameras[k].intrinsics.p.data(), pose.data(),
                                              problem.cameras[k].side, 1.5, 4.0, problem.board.corner(id),
                                              &px));
      obs.push_back({k, px});
    }
    const TriangulatedPoint p = triangulate_point(f.rig, obs, options);
    EXPECT_LT((p.X_mm - master_from_board * problem.board.corner(id)).norm(), 1e-7) << "corner " << id;
    ++checked;
  }
  EXPECT_EQ(checked, 4);
}

// Pixel noise alone: the scatter of 1000 noisy triangulations per point and camera pair against
// the reported sigma, per axis of the master frame.
TEST(Triangulation, PixelNoiseScatterMatchesTheReportedSigma) {
  const Fixture f;
  TriangulationOptions options;
  options.plate = &f.plate;
  options.pixel_sigma_px = 0.3;
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0, 0.3);
  for (const std::vector<int>& cameras : std::vector<std::vector<int>>{{0, 1}, {2, 3}, {0, 3}}) {
    Eigen::Vector3d sum_sq = Eigen::Vector3d::Zero(), sum_var = Eigen::Vector3d::Zero();
    for (const Eigen::Vector3d& X : f.points()) {
      const std::vector<PointObservation> exact = observe(f, cameras, &f.plate, X);
      for (int trial = 0; trial < 1000; ++trial) {
        std::vector<PointObservation> noisy = exact;
        for (PointObservation& o : noisy) o.px += Eigen::Vector2d(noise(rng), noise(rng));
        const TriangulatedPoint p = triangulate_point(f.rig, noisy, options);
        sum_sq += (p.X_mm - X).cwiseAbs2();
        sum_var += p.covariance().diagonal();
      }
    }
    const Eigen::Vector3d ratio = (sum_sq.array() / sum_var.array()).sqrt();
    for (int a = 0; a < 3; ++a) {
      EXPECT_GT(ratio(a), 0.9) << "cameras " << cameras[0] << "+" << cameras[1] << " axis " << a;
      EXPECT_LT(ratio(a), 1.1) << "cameras " << cameras[0] << "+" << cameras[1] << " axis " << a;
    }
  }
}

// The calibration's own uncertainty: 40 calibrations of the same rig from independent pixel noise
// (0.2 px), each measuring the same true points, against the sigma each reports: from exact pixels
// (the calibration term alone) and from noisy ones (both terms).
TEST(Triangulation, CalibrationScatterMatchesTheReportedSigma) {
  const Fixture f;
  const std::vector<Eigen::Vector3d> points = f.points();
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0, 0.2);
  const std::vector<std::vector<int>> pairs = {{0, 1}, {2, 3}, {0, 2}};
  Eigen::Vector3d cal_sq = Eigen::Vector3d::Zero(), cal_var = Eigen::Vector3d::Zero();
  Eigen::Vector3d all_sq = Eigen::Vector3d::Zero(), all_var = Eigen::Vector3d::Zero();
  for (unsigned trial = 0; trial < 40; ++trial) {
    testing::SyntheticRigOptions o = testing::distorted_four_camera_rig(0.2, 1);
    o.noise_seed = 100 + trial;
    const testing::SolvedRig solved = testing::solve_rig_jointly(o);
    const MeasurementRig rig = measurement_rig(solved.calibration, "trial");
    ASSERT_TRUE(rig.has_covariance);
    ASSERT_TRUE(rig.covariance_includes_intrinsics);
    GlassPlate plate = f.plate;
    plate.index = rig.index;
    plate.from_calibration = true;
    TriangulationOptions options;
    options.plate = &plate;
    options.pixel_sigma_px = 0.2;
    for (const std::vector<int>& cameras : pairs) {
      for (std::size_t i = 0; i < points.size(); i += 2) {
        const std::vector<PointObservation> exact = observe(f, cameras, &f.plate, points[i]);
        const TriangulatedPoint p = triangulate_point(rig, exact, options);
        ASSERT_TRUE(p.has_calibration_term);
        cal_sq += (p.X_mm - points[i]).cwiseAbs2();
        cal_var += p.covariance_calibration.diagonal();
        std::vector<PointObservation> noisy = exact;
        for (PointObservation& obs : noisy) obs.px += Eigen::Vector2d(noise(rng), noise(rng));
        const TriangulatedPoint q = triangulate_point(rig, noisy, options);
        all_sq += (q.X_mm - points[i]).cwiseAbs2();
        all_var += q.covariance().diagonal();
      }
    }
  }
  const Eigen::Vector3d cal_ratio = (cal_sq.array() / cal_var.array()).sqrt();
  const Eigen::Vector3d all_ratio = (all_sq.array() / all_var.array()).sqrt();
  for (int a = 0; a < 3; ++a) {
    EXPECT_GT(cal_ratio(a), 0.8) << "axis " << a;
    EXPECT_LT(cal_ratio(a), 1.25) << "axis " << a;
    EXPECT_GT(all_ratio(a), 0.8) << "axis " << a;
    EXPECT_LT(all_ratio(a), 1.25) << "axis " << a;
  }
  std::printf("scatter / sigma per axis: calibration %.3f %.3f %.3f, with pixel noise %.3f %.3f %.3f\n",
              cal_ratio(0), cal_ratio(1), cal_ratio(2), all_ratio(0), all_ratio(1), all_ratio(2));
}

TEST(Triangulation, BadInputIsNamed) {
  const Fixture f;
  const Eigen::Vector3d X = f.points()[4];
  try {
    triangulate_point(f.rig, {{0, traced_pixel(f.rig, 0, nullptr, X)}});
    FAIL() << "one camera triangulated";
  } catch (const TriangulationError& e) {
    EXPECT_NE(std::string(e.what()).find("two cameras"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("front1 only"), std::string::npos) << e.what();
  }
  // Lines that meet behind the cameras: camera 1's pixel of the point Y behind camera 0 on camera 0's
  // line to X (the image of -Y_c is Y_c's pixel), so the two lines cross at Y.
  const Eigen::Vector2d px0 = traced_pixel(f.rig, 0, nullptr, X);
  const Pose camera0 = params_to_pose(f.rig.cameras[0].camera_from_master.data());
  const Pose camera1 = params_to_pose(f.rig.cameras[1].camera_from_master.data());
  const Eigen::Vector3d C0 = camera0.inverse().t;
  const Eigen::Vector3d Y = C0 + (C0 - X);
  Eigen::Vector2d px1;
  ASSERT_TRUE(project_camera_point<double>(f.rig.cameras[1].intrinsics.data(),
                                           Eigen::Vector3d(-(camera1 * Y)), &px1));
  try {
    triangulate_point(f.rig, {{0, px0}, {1, px1}});
    FAIL() << "rays meeting behind the cameras triangulated";
  } catch (const TriangulationError& e) {
    EXPECT_NE(std::string(e.what()).find("do not meet in front of camera"), std::string::npos) << e.what();
  }
  EXPECT_THROW(triangulate_point(f.rig, {{0, px0}, {0, px0 + Eigen::Vector2d(1, 0)}}), TriangulationError);
  EXPECT_THROW(triangulate_point(f.rig, {{0, px0}, {7, px0}}), TriangulationError);
  EXPECT_THROW(triangulate_point(f.rig, {{0, px0}, {1, Eigen::Vector2d(NAN, 3)}}), TriangulationError);
}

}  // namespace
}  // namespace rigcal
