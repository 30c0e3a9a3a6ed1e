// AutoCapture on synthetic detection streams: a board moving, then held still, seen by the
// cameras of a rig at a fixed detection rate, with sub-threshold jitter.
#include "rigcal/acquire/auto_capture.h"

#include <gtest/gtest.h>

#include <random>

namespace rigcal {
namespace {

constexpr int kCols = 5;
constexpr int kRows = 4;
constexpr std::int64_t kMs = 1'000'000;

// The grid of a board whose corner 0 is at `origin`, squares of `square` px.
std::vector<Eigen::Vector2d> grid(Eigen::Vector2d origin, double square = 20) {
  std::vector<Eigen::Vector2d> out;
  for (int j = 0; j < kRows; ++j) {
    for (int i = 0; i < kCols; ++i) out.push_back(origin + square * Eigen::Vector2d(i, j));
  }
  return out;
}

AutoCaptureConfig config() {
  AutoCaptureConfig c;
  c.enabled = true;
  c.still_s = 1.0;
  c.still_px = 1.0;
  return c;
}

struct Stream {
  AutoCapture ac{config(), {"cam1", "cam2", "cam3"}, kCols* kRows};
  std::int64_t now = 0;
  std::mt19937 rng{7};
  int fires = 0;
  int checks = 0;
  DuplicateVerdict verdict;  // what the near-duplicate check answers

  // Every camera sees the board at `origin` (offset per camera), with jitter of up to 0.3 px.
  // Returns the fires of this round (one detection per camera, 100 ms apart).
  int round(const Eigen::Vector2d& origin, const std::vector<bool>& sees = {true, true, true}) {
    std::uniform_real_distribution<double> jitter(-0.2, 0.2);
    int fired = 0;
    for (int c = 0; c < 3; ++c) {
      now += 33 * kMs;
      std::vector<Eigen::Vector2d> corners;
      if (sees[static_cast<std::size_t>(c)]) {
        corners = grid(origin + Eigen::Vector2d(100 * c, 0));
        for (auto& p : corners) p += Eigen::Vector2d(jitter(rng), jitter(rng));
      }
      auto fire = ac.observe(c, now, !corners.empty(), corners, [&](const std::vector<RigObservation>&) {
        ++checks;
        return verdict;
      });
      if (fire) {
        ++fired;
        ++fires;
      }
    }
    return fired;
  }
  // n rounds with the board sliding by `step` px per round from `from`; returns the end point.
  Eigen::Vector2d move(Eigen::Vector2d from, int n, double step = 5) {
    for (int k = 0; k < n; ++k) {
      from += Eigen::Vector2d(step, 0.5 * step);
      EXPECT_EQ(round(from), 0) << "fired while the board moves";
      EXPECT_EQ(ac.status().state, AutoCaptureState::kMoving);
    }
    return from;
  }
};

TEST(AutoCaptureTest, FiresOnceWhenStillForTheStillTimeNeverWhileMoving) {
  Stream s;
  s.ac.set_mode({true, false, -1});
  Eigen::Vector2d at = s.move({50, 50}, 20);
  int first_fire_round = -1;
  for (int k = 0; k < 40; ++k) {  // 4 s still
    if (s.round(at) && first_fire_round < 0) first_fire_round = k;
  }
  EXPECT_EQ(s.fires, 1);
  // Still since the first round's detections; every camera still for 1 s needs 10 more rounds.
  EXPECT_GE(first_fire_round, 9);
  EXPECT_LE(first_fire_round, 11);
  EXPECT_EQ(s.ac.status().state, AutoCaptureState::kCaptured);
  s.ac.captured("auto-captured global set 1");
  EXPECT_EQ(s.ac.status().message, "auto-captured global set 1");

  // Moved and held still again: a second fire.
  at = s.move(at, 5, 3);
  for (int k = 0; k < 40; ++k) s.round(at);
  EXPECT_EQ(s.fires, 2);
}

TEST(AutoCaptureTest, ReportsTheCameraThatDoesNotSeeTheWholeBoard) {
  Stream s;
  s.ac.set_mode({true, false, -1});
  for (int k = 0; k < 40; ++k) s.round({50, 50}, {true, false, true});
  EXPECT_EQ(s.fires, 0);
  EXPECT_EQ(s.ac.status().state, AutoCaptureState::kNoBoard);
  EXPECT_EQ(s.ac.status().message, "cam2 does not see the whole board");
  // cam2 finds it: the still period starts when it does.
  int rounds = 0;
  while (s.fires == 0 && rounds < 40) {
    s.round({50, 50});
    ++rounds;
  }
  EXPECT_EQ(s.fires, 1);
  EXPECT_GE(rounds, 10);
}

TEST(AutoCaptureTest, ANearDuplicateIsNotCapturedAndWaitsForMotion) {
  Stream s;
  s.ac.set_mode({true, false, -1});
  s.verdict = {DuplicateVerdict::kDuplicate, "near-duplicate of set 4 (2.0 mm, 1.0 deg)"};
  Eigen::Vector2d at = s.move({50, 50}, 5);
  for (int k = 0; k < 40; ++k) s.round(at);
  EXPECT_EQ(s.fires, 0);
  EXPECT_EQ(s.checks, 1) << "asked once per still period";
  EXPECT_EQ(s.ac.status().state, AutoCaptureState::kDuplicate);
  EXPECT_EQ(s.ac.status().message, "near-duplicate of set 4 (2.0 mm, 1.0 deg); move the board to a new pose");
  // Same answer after moving: asked again, still no capture; a new pose then fires.
  at = s.move(at, 3);
  for (int k = 0; k < 20; ++k) s.round(at);
  EXPECT_EQ(s.checks, 2);
  EXPECT_EQ(s.fires, 0);
  s.verdict = {};
  at = s.move(at, 3);
  for (int k = 0; k < 20; ++k) s.round(at);
  EXPECT_EQ(s.fires, 1);
}

TEST(AutoCaptureTest, ADeferredCheckIsAskedAgainAtTheNextDetection) {
  Stream s;
  s.ac.set_mode({true, false, -1});
  s.verdict = {DuplicateVerdict::kDeferred, "waiting for the live estimate"};
  for (int k = 0; k < 15; ++k) s.round({50, 50});
  EXPECT_EQ(s.fires, 0);
  EXPECT_GT(s.checks, 3);
  EXPECT_EQ(s.ac.status().state, AutoCaptureState::kStill);
  s.verdict = {};
  s.round({50, 50});
  EXPECT_EQ(s.fires, 1);
}

TEST(AutoCaptureTest, IntrinsicModeWatchesOnlyItsCamera) {
  Stream s;
  s.ac.set_mode({true, true, 1});
  for (int k = 0; k < 20; ++k) s.round({50, 50}, {false, true, false});
  EXPECT_EQ(s.fires, 1);
  EXPECT_EQ(s.ac.status().mode.camera, 1);
}

TEST(AutoCaptureTest, AFailedCaptureNeedsMotionBeforeTheNextFire) {
  Stream s;
  s.ac.set_mode({true, false, -1});
  for (int k = 0; k < 20; ++k) s.round({50, 50});
  ASSERT_EQ(s.fires, 1);
  s.ac.failed("refused: camera cam2 does not see the whole board");
  EXPECT_NE(s.ac.status().message.find("refused: camera cam2"), std::string::npos);
  for (int k = 0; k < 20; ++k) s.round({50, 50});
  EXPECT_EQ(s.fires, 1);
  s.move({50, 50}, 2);
  for (int k = 0; k < 20; ++k) s.round({60, 55});
  EXPECT_EQ(s.fires, 2);
}

TEST(AutoCaptureTest, OffIgnoresDetections) {
  Stream s;
  for (int k = 0; k < 20; ++k) s.round({50, 50});
  EXPECT_EQ(s.fires, 0);
  EXPECT_EQ(s.ac.status().state, AutoCaptureState::kOff);
  s.ac.set_mode({true, false, -1});
  for (int k = 0; k < 20; ++k) s.round({50, 50});
  EXPECT_EQ(s.fires, 1);
  s.ac.set_mode({false, false, -1});
  EXPECT_EQ(s.ac.status().state, AutoCaptureState::kOff);
}

TEST(AutoCaptureTest, AStaleDetectionCountsAsNotSeen) {
  // cam3 stops reporting (its detection stalls) while the others go on: after the still time its
  // last view no longer vouches for the board.
  AutoCapture ac(config(), {"cam1", "cam2", "cam3"}, kCols * kRows);
  ac.set_mode({true, false, -1});
  const auto corners = grid({50, 50});
  int fires = 0;
  ac.observe(2, 0, true, corners, {});
  for (std::int64_t t = 0; t < 3000 * kMs; t += 100 * kMs) {
    fires += ac.observe(0, t, true, corners, {}).has_value();
    fires += ac.observe(1, t, true, corners, {}).has_value();
  }
  EXPECT_EQ(fires, 0);
  EXPECT_EQ(ac.status().message, "cam3 does not see the whole board");
}

RigObservation view(int set, int camera, const std::vector<Eigen::Vector2d>& corners) {
  RigObservation v;
  v.set = set;
  v.camera = camera;
  v.pixels = corners;
  for (std::size_t k = 0; k < corners.size(); ++k) v.ids.push_back(static_cast<int>(k));
  return v;
}

TEST(ImageSpaceDuplicateTest, WithinTheImageOfMinDistanceInEveryCamera) {
  // Squares of 20 px for 10 mm: 20 mm is 40 px.
  const std::vector<std::vector<RigObservation>> taken = {
      {view(3, 0, grid({50, 50})), view(3, 1, grid({300, 50}))},
      {view(7, 0, grid({200, 200})), view(7, 1, grid({400, 200}))}};
  double rms = 0;
  EXPECT_EQ(image_space_duplicate({view(0, 0, grid({80, 50})), view(0, 1, grid({330, 50}))}, taken, kCols,
                                  kRows, 10, 20, &rms),
            3);
  EXPECT_NEAR(rms, 30, 1e-9);
  // One camera 45 px away: new.
  EXPECT_EQ(image_space_duplicate({view(0, 0, grid({80, 50})), view(0, 1, grid({345, 50}))}, taken, kCols,
                                  kRows, 10, 20),
            -1);
  EXPECT_EQ(image_space_duplicate({view(0, 0, grid({200, 210})), view(0, 1, grid({400, 190}))}, taken, kCols,
                                  kRows, 10, 20),
            7);
  // A camera the taken set has no view of: new.
  EXPECT_EQ(image_space_duplicate({view(0, 2, grid({50, 50}))}, taken, kCols, kRows, 10, 20), -1);
  // An intrinsic-style single view.
  EXPECT_EQ(image_space_duplicate({view(0, 1, grid({300, 55}))}, taken, kCols, kRows, 10, 20), 3);
}

}  // namespace
}  // namespace rigcal
