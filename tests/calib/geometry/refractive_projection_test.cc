#include "rigcal/calib/geometry/refractive_projection.h"

#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "rigcal/calib/geometry/pose.h"

namespace rigcal {
namespace {

using Vec3 = Eigen::Vector3d;

std::array<double, kNumIntrinsics> paper_camera() {
  return {2604.0, 2604.0, 1296.5, 1024.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
}

// A back camera at distance `dist` from the board point `target` (board frame), looking at it from
// the direction given by polar angle `tilt` (from the board normal) and azimuth `azimuth`.
std::array<double, 6> back_camera_looking_at(const Vec3& target, double dist, double tilt, double azimuth,
                                             double roll) {
  const Vec3 dir(std::sin(tilt) * std::cos(azimuth), std::sin(tilt) * std::sin(azimuth), std::cos(tilt));
  const Vec3 C = target + dist * dir;
  const Vec3 z = (target - C).normalized();  // optical axis
  Vec3 x = z.cross(Vec3(0, 1, 0));
  if (x.norm() < 1e-6) x = Vec3(1, 0, 0);
  x.normalize();
  const Vec3 y = z.cross(x);
  Eigen::Matrix3d Rcb;  // rows: camera axes in the board frame
  Rcb.row(0) = x.transpose();
  Rcb.row(1) = y.transpose();
  Rcb.row(2) = z.transpose();
  Rcb = angle_axis_to_rotation(Vec3(0, 0, roll)) * Rcb;
  Pose pose{Rcb, -(Rcb * C)};
  return pose_to_params(pose);
}

Vec3 centre_of(const std::array<double, 6>& pose) { return params_to_pose(pose.data()).inverse().t; }

struct Case {
  std::array<double, 6> pose;
  Vec3 P;
};

// Random back views, tilts up to 70 degrees, points anywhere on a 14 x 13 board at 12 mm.
std::vector<Case> random_cases(int count, double max_tilt, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> tilt(0, max_tilt), az(-M_PI, M_PI), dist(250, 450), roll(-0.3, 0.3),
      bx(0, 13 * 12), by(0, 12 * 12);
  std::vector<Case> cases;
  for (int k = 0; k < count; ++k) {
    const Vec3 target(bx(rng), by(rng), 0);
    cases.push_back({back_camera_looking_at(target, dist(rng), tilt(rng), az(rng), roll(rng)),
                     Vec3(bx(rng), by(rng), 0)});
  }
  return cases;
}

TEST(RefractiveProjection, SnellHoldsAtTheInterfacePoint) {
  const double n = 1.5, d = 4.0;
  for (const Case& c : random_cases(2000, 80 * M_PI / 180, 1)) {
    const Vec3 C = centre_of(c.pose);
    Vec3 Q;
    ASSERT_TRUE(refractive_interface_point<double>(C, c.P, n, d, &Q));
    EXPECT_NEAR(Q.z(), d, 1e-15);
    const Vec3 in_air = (C - Q).normalized();
    const Vec3 in_glass = (Q - c.P).normalized();
    const Vec3 normal(0, 0, 1);
    const double sin_air = in_air.cross(normal).norm();
    const double sin_glass = in_glass.cross(normal).norm();
    EXPECT_NEAR(n * sin_glass, sin_air, 1e-12);
    // Coplanarity: both rays lie in the plane of incidence spanned by the normal and C - P.
    const Vec3 plane_normal = normal.cross(C - c.P);
    if (plane_normal.norm() > 1e-9) {
      EXPECT_NEAR(plane_normal.normalized().dot(in_air), 0, 1e-12);
      EXPECT_NEAR(plane_normal.normalized().dot(in_glass), 0, 1e-12);
    }
    // Both sides of the refraction go the same way round the normal (not a reflection).
    EXPECT_GE(in_air.head<2>().dot(in_glass.head<2>()), -1e-12);
  }
}

TEST(RefractiveProjection, AgreesWithThePapersRayTracing) {
  const auto intr = paper_camera();
  const double n = 1.5, d = 4.0;
  int compared = 0;
  double worst = 0;
  for (const Case& c : random_cases(2000, 75 * M_PI / 180, 2)) {
    Eigen::Vector2d exact, paper;
    const bool ok_exact =
        project_board_point<double>(intr.data(), c.pose.data(), Side::kBack, n, d, c.P, &exact);
    const bool ok_paper =
        project_board_point_paper(intr.data(), c.pose.data(), Side::kBack, n, d, c.P, &paper);
    ASSERT_EQ(ok_exact, ok_paper);
    if (!ok_exact) continue;
    ++compared;
    worst = std::max(worst, (exact - paper).norm());
  }
  EXPECT_GT(compared, 1900);
  EXPECT_LT(worst, 1e-9);
}

TEST(RefractiveProjection, NormalIncidenceIsTheParaxialDepthShift) {
  const double n = 1.52, d = 6.0;
  const Vec3 P(30, 40, 0);
  const Vec3 C(30, 40, 300);  // straight above the point: rho = 0
  Vec3 Q;
  ASSERT_TRUE(refractive_interface_point<double>(C, P, n, d, &Q));
  EXPECT_EQ(Q.x(), 30);
  EXPECT_EQ(Q.y(), 40);
  // The ray is the normal; the image sits where the direct ray would put a point at depth d/n
  // under the face: nearby rays give the apparent shift d (1 - 1/n), checked at a tiny offset.
  const Vec3 C2(30 + 1e-4, 40, 300);
  ASSERT_TRUE(refractive_interface_point<double>(C2, P, n, d, &Q));
  const double s = (Q.x() - P.x()) / 1e-4;
  EXPECT_NEAR(s, d / (n * (300 - d) + d), 1e-9);

  const auto intr = paper_camera();
  const auto pose = back_camera_looking_at(P, 300, 0, 0, 0);
  Eigen::Vector2d px;
  ASSERT_TRUE(project_board_point<double>(intr.data(), pose.data(), Side::kBack, n, d, P, &px));
  EXPECT_TRUE(px.allFinite());
  EXPECT_NEAR(px.x(), 1296.5, 1e-9);
  EXPECT_NEAR(px.y(), 1024.5, 1e-9);
}

TEST(RefractiveProjection, GrazingRaysStayFiniteAndSatisfySnell) {
  const double n = 1.5, d = 4.0;
  const Vec3 P(0, 0, 0);
  for (double h : {1e-3, 1e-6, 1e-9}) {
    const Vec3 C(400, 0, d + h);  // the camera barely above the face: the air ray grazes it
    Vec3 Q;
    ASSERT_TRUE(refractive_interface_point<double>(C, P, n, d, &Q));
    ASSERT_TRUE(Q.allFinite());
    const double sin_air = (C - Q).normalized().cross(Vec3(0, 0, 1)).norm();
    const double sin_glass = (Q - P).normalized().cross(Vec3(0, 0, 1)).norm();
    EXPECT_NEAR(n * sin_glass, sin_air, 1e-12);
    EXPECT_LT(sin_glass, 1 / n + 1e-12);  // never beyond the critical angle
  }
}

TEST(RefractiveProjection, FailsCleanlyBehindOrOnTheWrongSide) {
  const auto intr = paper_camera();
  const double n = 1.5, d = 4.0;
  const Vec3 P(50, 50, 0);
  Eigen::Vector2d px(-7, -7);
  // A back camera below the glass (z < d), and exactly on the face.
  const auto below = back_camera_looking_at(P, 300, M_PI, 0, 0);  // at z = -300
  EXPECT_FALSE(project_board_point<double>(intr.data(), below.data(), Side::kBack, n, d, P, &px));
  Pose on_face{Eigen::Matrix3d::Identity(), -Vec3(0, 0, d)};
  const auto on_face_params = pose_to_params(on_face);
  EXPECT_FALSE(project_board_point<double>(intr.data(), on_face_params.data(), Side::kBack, n, d, P, &px));
  // A front camera on the back side.
  const auto back = back_camera_looking_at(P, 300, 0.2, 0, 0);
  EXPECT_FALSE(project_board_point<double>(intr.data(), back.data(), Side::kFront, n, d, P, &px));
  // A back camera above the glass but facing away from the board: the point is behind it.
  Pose away = params_to_pose(back.data());
  away.R = angle_axis_to_rotation(Vec3(M_PI, 0, 0)) * away.R;
  away.t = angle_axis_to_rotation(Vec3(M_PI, 0, 0)) * away.t;
  const auto away_params = pose_to_params(away);
  EXPECT_FALSE(project_board_point<double>(intr.data(), away_params.data(), Side::kBack, n, d, P, &px));
  EXPECT_FALSE(project_board_point_paper(intr.data(), away_params.data(), Side::kBack, n, d, P, &px));
  EXPECT_EQ(px, Eigen::Vector2d(-7, -7));
  // Non-finite or impossible glass.
  double s = 0;
  EXPECT_FALSE(solve_interface_fraction(NAN, 300, 4, 1.5, &s));
  EXPECT_FALSE(solve_interface_fraction(100, 300, 4, -1.0, &s));
}

TEST(RefractiveProjection, ZeroThicknessAndFrontCamerasProjectDirectly) {
  const auto intr = paper_camera();
  const Vec3 P(20, 30, 0);
  const auto back = back_camera_looking_at(P, 300, 0.5, 1.0, 0.1);
  Eigen::Vector2d refr, direct;
  ASSERT_TRUE(project_board_point<double>(intr.data(), back.data(), Side::kBack, 1.5, 0.0, P, &refr));
  const Pose pose = params_to_pose(back.data());
  ASSERT_TRUE(project_camera_point<double>(intr.data(), pose * P, &direct));
  EXPECT_LT((refr - direct).norm(), 1e-12);

  const auto front = back_camera_looking_at(P, 300, M_PI - 0.5, 1.0, 0.1);
  const Pose fpose = params_to_pose(front.data());
  ASSERT_TRUE(project_board_point<double>(intr.data(), front.data(), Side::kFront, 1.5, 4.0, P, &refr));
  ASSERT_TRUE(project_camera_point<double>(intr.data(), fpose * P, &direct));
  EXPECT_LT((refr - direct).norm(), 1e-12);
}

// The lateral shift in the board plane that NOTES.md quotes for 4 mm of n = 1.5 glass: the point
// whose refracted ray leaves towards a far camera at 30/45/60 degrees appears displaced by
// d (tan(theta_air) - tan(theta_glass)).
TEST(RefractiveProjection, LateralShiftMatchesClosedFormAtFarCamera) {
  const double n = 1.5, d = 4.0;
  for (double deg : {30.0, 45.0, 60.0}) {
    const double th = deg * M_PI / 180;
    const Vec3 P(0, 0, 0);
    const Vec3 C = P + 1e7 * Vec3(std::sin(th), 0, std::cos(th));
    Vec3 Q;
    ASSERT_TRUE(refractive_interface_point<double>(C, P, n, d, &Q));
    const double tg = std::asin(std::sin(th) / n);
    EXPECT_NEAR(Q.x(), d * std::tan(tg), 1e-5);
    // Apparent point: the air ray extended down to z = 0.
    const double apparent = Q.x() - d * std::tan(th);
    EXPECT_NEAR(-apparent, d * (std::tan(th) - std::tan(tg)), 1e-5);
  }
}

// Autodiff through the one-Newton-step trick against central differences of the double solve.
using Jet = ceres::Jet<double, 8>;

struct Projected {
  Eigen::Vector2d px;
  Eigen::Matrix<double, 2, 8> J;
};

Projected project_with_jets(const std::array<double, kNumIntrinsics>& intr, const std::array<double, 6>& pose,
                            double n, double d, const Vec3& P) {
  std::array<Jet, kNumIntrinsics> ji;
  for (int k = 0; k < kNumIntrinsics; ++k) ji[k] = Jet(intr[k]);
  std::array<Jet, 6> jp;
  for (int k = 0; k < 6; ++k) jp[k] = Jet(pose[k], k);
  const Jet jn(n, 6), jd(d, 7);
  const Eigen::Matrix<Jet, 3, 1> jP = P.cast<Jet>();
  Eigen::Matrix<Jet, 2, 1> out;
  EXPECT_TRUE(project_board_point<Jet>(ji.data(), jp.data(), Side::kBack, jn, jd, jP, &out));
  Projected r;
  for (int row = 0; row < 2; ++row) {
    r.px(row) = out(row).a;
    r.J.row(row) = out(row).v.transpose();
  }
  return r;
}

TEST(RefractiveProjection, AutodiffJacobianMatchesCentralDifferences) {
  const auto intr = paper_camera();
  const double n = 1.5, d = 4.0;
  int checked = 0;
  for (const Case& c : random_cases(200, 70 * M_PI / 180, 3)) {
    Eigen::Vector2d base;
    if (!project_board_point<double>(intr.data(), c.pose.data(), Side::kBack, n, d, c.P, &base)) continue;
    const Projected jet = project_with_jets(intr, c.pose, n, d, c.P);
    EXPECT_LT((jet.px - base).norm(), 1e-12);
    for (int k = 0; k < 8; ++k) {
      const double h = k < 3 ? 1e-6 : 1e-5;
      std::array<double, 6> plus = c.pose, minus = c.pose;
      double np = n, nm = n, dp = d, dm = d;
      if (k < 6) {
        plus[k] += h;
        minus[k] -= h;
      } else if (k == 6) {
        np += h;
        nm -= h;
      } else {
        dp += h;
        dm -= h;
      }
      Eigen::Vector2d fp, fm;
      ASSERT_TRUE(project_board_point<double>(intr.data(), plus.data(), Side::kBack, np, dp, c.P, &fp));
      ASSERT_TRUE(project_board_point<double>(intr.data(), minus.data(), Side::kBack, nm, dm, c.P, &fm));
      const Eigen::Vector2d numeric = (fp - fm) / (2 * h);
      const double scale = std::max(1.0, numeric.norm());
      EXPECT_LT((jet.J.col(k) - numeric).norm() / scale, 2e-6) << "parameter " << k;
    }
    ++checked;
  }
  EXPECT_GT(checked, 150);
}

TEST(RefractiveProjection, AutodiffIsExactAtNormalIncidence) {
  // rho = 0: the derivative of the interface point with respect to the camera's lateral position
  // is the paraxial fraction s = h_g / (n h_a + h_g), finite and exact.
  const double n = 1.5, d = 4.0;
  using J3 = ceres::Jet<double, 3>;
  const Eigen::Matrix<J3, 3, 1> C(J3(10, 0), J3(20, 1), J3(304, 2));
  const Eigen::Matrix<J3, 3, 1> P(J3(10), J3(20), J3(0));
  Eigen::Matrix<J3, 3, 1> Q;
  ASSERT_TRUE(refractive_interface_point<J3>(C, P, J3(n), J3(d), &Q));
  EXPECT_TRUE(Q(0).v.allFinite());
  EXPECT_NEAR(Q(0).v(0), d / (n * 300 + d), 1e-15);
  EXPECT_NEAR(Q(1).v(1), d / (n * 300 + d), 1e-15);
  EXPECT_EQ(Q(0).v(2), 0);
}

}  // namespace
}  // namespace rigcal
