// Motion at capture in the daemon (docs/daemon.md, "Motion at capture") under a replay of a board
// that moves, then stops: the fake cameras replay frames the simulator rendered, one per 100 ms
// of host time. A set taken by hand while the board moves is refused with its motion; forced, it
// is stored with motion_px recorded per camera (reply, set.yaml, list_sets); waiting for a still
// board times out while the board moves and captures once it has stopped.

#include <gtest/gtest.h>

#include <filesystem>
#include <set>

#include <opencv2/imgcodecs.hpp>

#include "rigcal/calib/formats/session.h"
#include "rigcal/calib/sim/board_pose_sampler.h"
#include "support/protocol_client.h"
#include "support/simulated_operator.h"
#include "support/test_rig.h"

namespace rigcal {
namespace {

using nlohmann::json;
using test::ProtocolClient;
namespace fs = std::filesystem;

constexpr int kPeriodMs = 100;
constexpr int kMovingFrames = 50;
constexpr int kStillFrames = 20;

// The board at `from` slid by `shift_mm` along its own x axis, `s` of the way.
Pose slid(const Pose& from, double shift_mm, double s) {
  Pose p = from;
  p.t = from.t + from.R * Eigen::Vector3d(s * shift_mm, 0, 0);
  return p;
}

// The largest image displacement of a corner between two board poses, over the rig's cameras.
double corner_motion_px(const SimRig& truth, const Pose& a, const Pose& b, double thickness, double index) {
  double worst = 0;
  for (const SimCamera& c : truth.cameras) {
    for (int j = 0; j < truth.rows; ++j) {
      for (int i = 0; i < truth.cols; ++i) {
        const Eigen::Vector2d xy(i * truth.square_mm, j * truth.square_mm);
        Eigen::Vector2d pa, pb;
        if (project_print_point(c.intrinsics, c.camera_from_master * a, thickness, index, xy, &pa) &&
            project_print_point(c.intrinsics, c.camera_from_master * b, thickness, index, xy, &pb)) {
          worst = std::max(worst, (pa - pb).norm());
        }
      }
    }
  }
  return worst;
}

struct Replay {
  std::vector<std::vector<cv::Mat>> frames;  // [camera][frame]
  double frame_motion_px = 0;                // the truth's largest corner motion from frame to frame
};

// The board slides for kMovingFrames, then stays kStillFrames (its own sensor noise per frame).
Replay render_replay(const test::SimulatedRigDaemon& sim, const Pose& from, double shift_mm) {
  Replay r;
  r.frames.resize(sim.file.rig.cameras.size());
  cv::RNG noise(11);
  std::uint64_t seed = 700;
  for (int k = 0; k < kMovingFrames + kStillFrames; ++k) {
    const double s = std::min(1.0, static_cast<double>(k) / kMovingFrames);
    for (std::size_t c = 0; c < r.frames.size(); ++c) {
      if (k <= kMovingFrames) {
        r.frames[c].push_back(sim.scene.render(c, slid(from, shift_mm, s), ++seed));
        continue;
      }
      cv::Mat n(r.frames[c].back().size(), CV_16SC1), wide, img;
      noise.fill(n, cv::RNG::NORMAL, 0, 1.0);
      r.frames[c][kMovingFrames].convertTo(wide, CV_16SC1);
      cv::Mat(wide + n).convertTo(img, CV_8UC1);
      r.frames[c].push_back(img);
    }
  }
  const GlassConfig& glass = sim.file.rig.board.glass;
  r.frame_motion_px = corner_motion_px(sim.scene.truth(), from, slid(from, shift_mm, 1.0 / kMovingFrames),
                                       glass.thickness_mm, glass.refractive_index);
  return r;
}

void write_replay(const Replay& r, const RigConfig& rig, const fs::path& dir) {
  for (std::size_t c = 0; c < r.frames.size(); ++c) {
    const fs::path folder = dir / rig.cameras[c].name;
    fs::create_directories(folder);
    for (std::size_t k = 0; k < r.frames[c].size(); ++k) {
      char name[32];
      std::snprintf(name, sizeof name, "frame-%04zu.png", k);
      cv::imwrite((folder / name).string(), r.frames[c][k], {cv::IMWRITE_PNG_COMPRESSION, 1});
    }
  }
}

// The replay frame each camera's image of set `id` is (-1: none).
std::vector<int> frames_of_set(const Replay& r, const test::SimulatedRigDaemon& sim, int id) {
  std::vector<int> out;
  for (std::size_t c = 0; c < r.frames.size(); ++c) {
    const fs::path png = fs::path(sim.options.session_dir) / "sets" / set_dir_name(id) /
                         (sim.file.rig.cameras[c].name + ".png");
    const cv::Mat image = cv::imread(png.string(), cv::IMREAD_UNCHANGED);
    int found = -1;
    for (std::size_t k = 0; k < r.frames[c].size() && found < 0; ++k) {
      if (test::same_pixels(r.frames[c][k], image)) found = static_cast<int>(k);
    }
    out.push_back(found);
  }
  return out;
}

TEST(DaemonMotion, AMovingBoardIsRefusedForcedWithItsMotionOrWaitedForUntilStill) {
  RigConfig base = test::small_glass_rig();
  base.auto_capture.still_s = 0.4;
  test::SimulatedRigDaemon sim(base, 5);
  sim.file.rig.quality.max_motion_px = 0.5;  // the fixture switches it off
  const SimRig& truth = sim.scene.truth();

  // A slide every camera sees whole all along, fast enough to be motion between two detections.
  SimRng rng(17);
  const std::vector<Pose> poses = sample_global_board_poses(truth, 8, rng);
  std::optional<std::pair<Pose, double>> path;
  for (const Pose& p : poses) {
    for (double shift : {30.0, -30.0, 20.0, -20.0}) {
      bool visible = true;
      for (int k = 0; k <= 10 && visible; ++k) {
        for (std::size_t c = 0; c < truth.cameras.size() && visible; ++c) {
          visible = print_fully_visible(truth, static_cast<int>(c),
                                        truth.cameras[c].camera_from_master * slid(p, shift, k / 10.0), 12,
                                        80, nullptr);
        }
      }
      if (visible && !path) path = std::make_pair(p, shift);
    }
  }
  ASSERT_TRUE(path) << "no slide of the board stays in view";
  const Replay replay = render_replay(sim, path->first, path->second);
  ASSERT_GT(replay.frame_motion_px, 0.5) << "the slide must move the corners more than max_motion_px a frame";
  const fs::path replay_dir = sim.dir.path() / "replay";
  write_replay(replay, sim.file.rig, replay_dir);
  for (CameraConfig& c : sim.file.rig.cameras) c.device = (replay_dir / c.name).string();
  sim.file.save();
  sim.options.detect_hz = 10;
  sim.start();
  ProtocolClient control;
  ASSERT_TRUE(control.connect(sim.socket()));

  const std::int64_t start = host_time_ns() + 200'000'000;
  for (FakeCamera* f : sim.fakes) f->replay_by_time(start, std::chrono::milliseconds(kPeriodMs));
  const auto at = [&](double s) { return start + static_cast<std::int64_t>(s * 1e9); };
  const std::int64_t moving_until = at(kMovingFrames * kPeriodMs / 1000.0);
  while (host_time_ns() < at(1.5)) std::this_thread::sleep_for(std::chrono::milliseconds(20));

  // Taken by hand while it moves: refused, naming the motion and the way out; nothing stored.
  auto refused = control.request({{"cmd", "capture_global"}}, 60000);
  ASSERT_TRUE(refused);
  ASSERT_FALSE(refused->value("ok", true)) << refused->dump();
  const std::string why = (*refused)["error"].get<std::string>();
  EXPECT_EQ(why.rfind("refused: ", 0), 0u) << why;
  EXPECT_NE(why.find("'s corners moved "), std::string::npos) << why;
  EXPECT_NE(why.find("; quality.max_motion_px is 0.5: hold the board still"), std::string::npos) << why;
  EXPECT_NE(why.find("force:true stores it anyway"), std::string::npos) << why;
  EXPECT_EQ((*refused)["forceable"], true);
  auto sets = control.request({{"cmd", "list_sets"}});
  ASSERT_TRUE(sets);
  EXPECT_EQ((*sets)["total"], 0) << "nothing stored";

  // Forced: stored, from frames of the moving board, with each camera's motion recorded.
  auto forced = control.request({{"cmd", "capture_global"}, {"force", true}}, 60000);
  ASSERT_TRUE(forced && forced->value("ok", false)) << (forced ? forced->dump() : "no reply");
  const int forced_id = (*forced)["set"]["id"].get<int>();
  for (int k : frames_of_set(replay, sim, forced_id)) {
    EXPECT_GE(k, 0);
    EXPECT_LT(k, kMovingFrames) << "the forced set is of the moving board";
  }
  const SetRecord record =
      load_set_record(fs::path(sim.options.session_dir) / "sets" / set_dir_name(forced_id));
  ASSERT_EQ(record.frames.size(), 2u);
  for (std::size_t c = 0; c < 2; ++c) {
    const json& frame = (*forced)["set"]["frames"][c];
    ASSERT_TRUE(frame["motion_px"].is_number()) << frame;
    const double motion = frame["motion_px"].get<double>();
    EXPECT_GT(motion, 0.5) << frame;
    // Between two detections at most a second apart: no more than ten frames' motion (and slack).
    EXPECT_LT(motion, 12 * replay.frame_motion_px) << frame;
    ASSERT_TRUE(record.frames[c].motion_px) << "set.yaml records it";
    EXPECT_DOUBLE_EQ(*record.frames[c].motion_px, motion);
  }
  sets = control.request({{"cmd", "list_sets"}});
  ASSERT_TRUE(sets);
  EXPECT_EQ((*sets)["sets"][0]["frames"][0]["motion_px"], (*forced)["set"]["frames"][0]["motion_px"]);

  // Waiting while it still moves: a clear time-out, nothing stored.
  ASSERT_LT(host_time_ns(), moving_until - 500'000'000) << "the machine is too slow for the replay";
  auto timed_out = control.request({{"cmd", "capture_global"}, {"wait_still_s", 0.3}}, 60000);
  ASSERT_TRUE(timed_out);
  ASSERT_FALSE(timed_out->value("ok", true)) << timed_out->dump();
  const std::string late = (*timed_out)["error"].get<std::string>();
  EXPECT_EQ(late.rfind("refused: the board was not still within 0.3 s (", 0), 0u) << late;
  EXPECT_NE(late.find("nothing stored"), std::string::npos) << late;

  // Waiting long enough: the set is taken once the board has been still for still_s.
  auto waited = control.request({{"cmd", "capture_global"}, {"wait_still_s", 10}}, 60000);
  const std::int64_t answered = host_time_ns();
  ASSERT_TRUE(waited && waited->value("ok", false)) << (waited ? waited->dump() : "no reply");
  EXPECT_GT(answered, moving_until + 300'000'000) << "not before the board stopped and stayed still";
  const int waited_id = (*waited)["set"]["id"].get<int>();
  for (int k : frames_of_set(replay, sim, waited_id)) EXPECT_GE(k, kMovingFrames) << "of the still board";
  for (const json& frame : (*waited)["set"]["frames"]) {
    ASSERT_TRUE(frame["motion_px"].is_number()) << frame;
    EXPECT_LE(frame["motion_px"].get<double>(), 0.5) << frame;
  }
  EXPECT_LT(answered, at((kMovingFrames + kStillFrames) * kPeriodMs / 1000.0)) << "within the replay";
}

}  // namespace
}  // namespace rigcal
