// Motion at capture (board_motion.h): the corners' motion between a camera's last two preview
// detections since its last set, the stillness rule over them, and the refusal's words.

#include "rigcal/acquire/board_motion.h"

#include <gtest/gtest.h>

namespace rigcal {
namespace {

constexpr int kCorners = 6;
constexpr std::int64_t kMs = 1'000'000;
constexpr std::int64_t kAge = 1000 * kMs;

// A 3 x 2 grid of corners 10 px apart, shifted by (dx, dy).
std::vector<Eigen::Vector2d> grid(double dx, double dy = 0) {
  std::vector<Eigen::Vector2d> out;
  for (int j = 0; j < 2; ++j) {
    for (int i = 0; i < 3; ++i) out.emplace_back(100 + 10 * i + dx, 50 + 10 * j + dy);
  }
  return out;
}

TEST(BoardMotion, IsTheLargestCornerDisplacementBetweenTheLastTwoDetections) {
  BoardMotion m(2, kCorners, 0.5);
  EXPECT_FALSE(m.motion(0, 0, kAge).known) << "no detection yet";
  m.observe(0, 100 * kMs, true, grid(0));
  EXPECT_FALSE(m.motion(0, 100 * kMs, kAge).known) << "one detection says nothing of motion";
  std::vector<Eigen::Vector2d> moved = grid(0);
  moved[4] += Eigen::Vector2d(3, 4);  // one corner 5 px away, the others 0
  m.observe(0, 300 * kMs, true, moved);
  const CameraMotion c = m.motion(0, 300 * kMs, kAge);
  ASSERT_TRUE(c.known);
  EXPECT_DOUBLE_EQ(c.motion_px, 5);
  EXPECT_DOUBLE_EQ(c.over_s, 0.2);
  EXPECT_EQ(c.still_s, 0) << "moving";
  EXPECT_FALSE(m.motion(1, 300 * kMs, kAge).known) << "the other camera saw nothing";
  EXPECT_FALSE(m.motion(0, 300 * kMs + kAge + 1, kAge).known) << "an old detection says nothing of now";

  EXPECT_EQ(moving_cameras({"cam1"}, {c}, 0.5),
            std::vector<std::string>{"cam1's corners moved 5.0 px over the last 0.2 s"});
  EXPECT_TRUE(moving_cameras({"cam1"}, {c}, 6).empty()) << "below the threshold";
  EXPECT_TRUE(moving_cameras({"cam1"}, {c}, 0).empty()) << "0: no check";
}

TEST(BoardMotion, TheBoardOutOfViewOrRenumberedIsNoMotion) {
  BoardMotion m(1, kCorners, 0.5);
  m.observe(0, 0, true, grid(0));
  m.observe(0, 100 * kMs, true, grid(0.1));
  ASSERT_TRUE(m.motion(0, 100 * kMs, kAge).known);
  m.observe(0, 200 * kMs, false, {});
  EXPECT_FALSE(m.motion(0, 200 * kMs, kAge).known) << "the board left the view";
  m.observe(0, 300 * kMs, true, grid(20));
  EXPECT_FALSE(m.motion(0, 300 * kMs, kAge).known) << "no motion across a gap in the view";
  // The same board numbered from the other end (the detector's half turn) has not moved.
  std::vector<Eigen::Vector2d> turned = grid(20);
  std::reverse(turned.begin(), turned.end());
  m.observe(0, 400 * kMs, true, turned);
  ASSERT_TRUE(m.motion(0, 400 * kMs, kAge).known);
  EXPECT_DOUBLE_EQ(m.motion(0, 400 * kMs, kAge).motion_px, 0);
  std::vector<Eigen::Vector2d> partial = grid(0);
  partial.resize(4);
  m.observe(0, 500 * kMs, true, partial);
  EXPECT_FALSE(m.motion(0, 500 * kMs, kAge).known) << "a partial board is not the whole board";
}

// After a set is taken the motion starts again: a detection of a frame from before it (still
// running when the set was triggered) is ignored.
TEST(BoardMotion, StartsAgainAfterASet) {
  BoardMotion m(1, kCorners, 0.5);
  m.observe(0, 0, true, grid(0));
  m.observe(0, 100 * kMs, true, grid(0));
  m.reset(0, 150 * kMs);
  EXPECT_FALSE(m.motion(0, 150 * kMs, kAge).known);
  m.observe(0, 120 * kMs, true, grid(30));  // a frame from before the set
  m.observe(0, 200 * kMs, true, grid(0));
  EXPECT_FALSE(m.motion(0, 200 * kMs, kAge).known) << "one detection since the set";
  m.observe(0, 300 * kMs, true, grid(0.2));
  ASSERT_TRUE(m.motion(0, 300 * kMs, kAge).known);
  EXPECT_NEAR(m.motion(0, 300 * kMs, kAge).motion_px, 0.2, 1e-12) << "not the 30 px of the old frame";
}

// Auto-capture's rule: still for still_s when no corner moved more than still_px between
// consecutive detections over that time, in every camera.
TEST(BoardMotion, StillIsNoCornerMovingMoreThanStillPxForStillS) {
  BoardMotion m(2, kCorners, 0.5);
  const std::vector<std::string> names{"cam1", "cam2"};
  const auto verdict = [&](std::int64_t now) {
    return not_still(names, {m.motion(0, now, kAge), m.motion(1, now, kAge)}, 0.3);
  };
  m.observe(0, 0, true, grid(0));
  EXPECT_EQ(verdict(0).value_or(""), "cam1 does not see the whole board in two recent detections");
  m.observe(0, 100 * kMs, true, grid(2));
  m.observe(1, 100 * kMs, true, grid(0));
  m.observe(1, 200 * kMs, true, grid(0.1));
  EXPECT_EQ(verdict(200 * kMs).value_or(""), "cam1: a corner moved 2.0 px over the last 0.1 s");
  m.observe(0, 200 * kMs, true, grid(2.3));
  EXPECT_EQ(verdict(200 * kMs).value_or(""), "board still for 0.1 s of 0.3 s");
  m.observe(0, 400 * kMs, true, grid(2.4));
  m.observe(1, 400 * kMs, true, grid(0.2));
  EXPECT_EQ(verdict(400 * kMs).value_or(""), "") << "still 0.3 s in cam1, 0.3 s in cam2";
  EXPECT_FALSE(verdict(400 * kMs));
  m.observe(1, 500 * kMs, true, grid(0.9));
  EXPECT_EQ(verdict(500 * kMs).value_or(""), "cam2: a corner moved 0.7 px over the last 0.1 s");
}

}  // namespace
}  // namespace rigcal
