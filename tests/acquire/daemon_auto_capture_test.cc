// Auto-capture in the daemon under a replay of a moving, then still board (docs/daemon.md,
// "Auto-capture"): the fake cameras replay folders of frames the simulator rendered, one frame per
// 100 ms of host time (FakeCamera::replay_by_time), for the board moving to a pose P1 and held
// there, to P2, back to P1, to P3. Auto-capture must take exactly one set in each still period
// but the third (a near-duplicate of the first), each from frames of the still board, never
// while it moves. Run before the live estimate has a solution (the image-space rule) and after
// three sets taken by hand (the pose rule).

#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <set>

#include <opencv2/imgcodecs.hpp>

#include "rigcal/calib/formats/session.h"
#include "rigcal/calib/sim/board_pose_sampler.h"
#include "support/protocol_client.h"
#include "support/simulated_operator.h"

namespace rigcal {
namespace {

using nlohmann::json;
using test::ProtocolClient;
namespace fs = std::filesystem;

constexpr int kPeriodMs = 100;
constexpr int kMovingFrames = 6;
// Held still five times still_s (0.5 s): room for the detections at 10 Hz and the capture after
// them (board check and write took 0.8 s under ThreadSanitizer on a loaded machine, which 15
// frames did not leave before the replay ended), and for a second capture of the same period,
// were there one.
constexpr int kStillFrames = 25;

Pose interpolate(const Pose& a, const Pose& b, double s) {
  Pose p;
  p.R = a.R * angle_axis_to_rotation(s * rotation_to_angle_axis(a.R.transpose() * b.R));
  p.t = a.t + s * (b.t - a.t);
  return p;
}

// Poses of the sampler pairwise apart by more than the near-duplicate distances, with room.
std::vector<Pose> distinct_poses(const SimRig& truth, int count, std::uint64_t seed) {
  SimRng rng(seed);
  const std::vector<Pose> candidates = sample_global_board_poses(truth, 24, rng);
  const Eigen::Vector3d centre(0.5 * (truth.cols - 1) * truth.square_mm,
                               0.5 * (truth.rows - 1) * truth.square_mm, 0);
  std::vector<Pose> out;
  for (const Pose& p : candidates) {
    bool apart = true;
    for (const Pose& q : out)
      apart = apart && ((p * centre - q * centre).norm() > 40 || rotation_distance_deg(p.R, q.R) > 12);
    if (apart) out.push_back(p);
    if (static_cast<int>(out.size()) == count) break;
  }
  return out;
}

struct Replay {
  std::vector<std::vector<cv::Mat>> frames;  // [camera][frame]
  std::vector<int> segment;                  // per frame: the still period it belongs to (1-based), 0 moving
};

// No board, then moving from `from` to each pose of `stills` in turn, held still there.
Replay render_replay(const test::SimulatedRigDaemon& sim, const Pose& from, const std::vector<Pose>& stills) {
  Replay r;
  r.frames.resize(sim.file.rig.cameras.size());
  Pose at = from;
  std::uint64_t seed = 500;
  cv::RNG noise(7);
  auto add = [&](const Pose& pose, int segment, bool fresh_render, std::vector<cv::Mat>* last) {
    for (std::size_t c = 0; c < r.frames.size(); ++c) {
      cv::Mat img;
      if (fresh_render) {
        img = sim.scene.render(c, pose, ++seed);
        (*last)[c] = img;
      } else {
        // The still board's next frame: the same view, its own sensor noise.
        cv::Mat n((*last)[c].size(), CV_16SC1);
        noise.fill(n, cv::RNG::NORMAL, 0, 1.0);
        cv::Mat wide;
        (*last)[c].convertTo(wide, CV_16SC1);
        cv::Mat(wide + n).convertTo(img, CV_8UC1);
      }
      r.frames[c].push_back(img);
    }
    r.segment.push_back(segment);
  };
  std::vector<cv::Mat> last(r.frames.size());
  // First no board at all: what the cameras show before the replay starts.
  for (int k = 0; k < 3; ++k) {
    for (std::size_t c = 0; c < r.frames.size(); ++c) {
      const CameraConfig& cam = sim.file.rig.cameras[c];
      r.frames[c].push_back(cv::Mat(cam.height, cam.width, CV_8UC1, cv::Scalar(90 + k)));
    }
    r.segment.push_back(0);
  }
  for (std::size_t s = 0; s < stills.size(); ++s) {
    for (int k = 1; k <= kMovingFrames; ++k)
      add(interpolate(at, stills[s], k / (kMovingFrames + 1.0)), 0, true, &last);
    add(stills[s], static_cast<int>(s + 1), true, &last);
    for (int k = 1; k < kStillFrames; ++k) add(stills[s], static_cast<int>(s + 1), false, &last);
    at = stills[s];
  }
  return r;
}

// The replay's folders, one per camera, that the fake cameras play.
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

// The replay frame a stored image is, or -1.
int frame_index(const std::vector<cv::Mat>& frames, const cv::Mat& image) {
  for (std::size_t k = 0; k < frames.size(); ++k) {
    if (test::same_pixels(frames[k], image)) return static_cast<int>(k);
  }
  return -1;
}

class DaemonAutoCapture : public ::testing::TestWithParam<int> {};

TEST_P(DaemonAutoCapture, OncePerStillPeriodNeverMovingNeverANearDuplicate) {
  const int prior_sets = GetParam();
  RigConfig base = test::small_glass_rig();
  base.auto_capture.enabled = true;  // the starting state from the rig file
  base.auto_capture.still_s = 0.5;
  base.auto_capture.still_px = 1.0;
  base.auto_capture.min_distance_mm = 20;
  base.auto_capture.min_distance_deg = 5;
  test::SimulatedRigDaemon sim(base, 5);
  const std::vector<Pose> poses = distinct_poses(sim.scene.truth(), 7, 21);
  ASSERT_EQ(poses.size(), 7u);
  // poses[0]: where the replay starts; 1..3: P1..P3; 4..6: the sets taken by hand.
  const fs::path replay_dir = sim.dir.path() / "replay";
  // The same truth rig and poses in every case (seed 5, the same sampler seed): rendered once, the
  // renders being most of this test's time under the sanitizers.
  static const Replay replay = render_replay(sim, poses[0], {poses[1], poses[2], poses[1], poses[3]});
  write_replay(replay, sim.file.rig, replay_dir);
  for (CameraConfig& c : sim.file.rig.cameras) c.device = (replay_dir / c.name).string();
  sim.file.save();
  sim.options.auto_capture_detect_hz = 10;
  sim.start();

  ProtocolClient control, events;
  ASSERT_TRUE(control.connect(sim.socket()));
  ASSERT_TRUE(events.connect(sim.socket()));
  ASSERT_TRUE(events.request({{"cmd", "watch"}}));
  auto status = control.request({{"cmd", "status"}});
  ASSERT_TRUE(status);
  EXPECT_EQ((*status)["auto_capture"]["enabled"], true);
  EXPECT_EQ((*status)["auto_capture"]["kind"], "global");

  if (prior_sets > 0) {
    // Held by hand while auto-capture is off, then the estimate solved before the replay.
    ASSERT_TRUE(control.request({{"cmd", "auto_capture"}, {"enabled", false}}));
    for (int k = 0; k < prior_sets; ++k) {
      sim.show(poses[static_cast<std::size_t>(4 + k)], 900 + static_cast<std::uint64_t>(k));
      auto reply = control.request({{"cmd", "capture_global"}}, 60000);
      ASSERT_TRUE(reply && reply->value("ok", false)) << (reply ? reply->dump() : "no reply");
    }
    const bool solved =
        control
            .wait_for_status(
                [&](const json& st) {
                  return st["guidance"]["state"] == "solved" && st["guidance"]["global_sets"] == prior_sets;
                },
                30000, 50)
            .has_value();
    ASSERT_TRUE(solved);
    for (FakeCamera* f : sim.fakes) f->show(cv::Mat());
    auto on = control.request({{"cmd", "auto_capture"}, {"enabled", true}, {"kind", "global"}});
    ASSERT_TRUE(on && on->value("ok", false));
    EXPECT_EQ((*on)["auto_capture"]["enabled"], true);
  }

  const std::int64_t start = host_time_ns() + 200'000'000;
  for (FakeCamera* f : sim.fakes) f->replay_by_time(start, std::chrono::milliseconds(kPeriodMs));
  const std::int64_t end = start + static_cast<std::int64_t>(replay.segment.size()) * kPeriodMs * 1'000'000;

  // Events and the auto-capture state until the replay ends (it would cycle then).
  std::vector<json> announced;
  std::vector<std::string> duplicate_messages;
  while (host_time_ns() < end - 50'000'000) {
    auto st = control.request({{"cmd", "status"}});
    ASSERT_TRUE(st);
    const json& a = (*st)["auto_capture"];
    if (a["state"] == "duplicate") duplicate_messages.push_back(a["message"].get<std::string>());
    for (json& e : events.events_until_quiet("auto_capture", 1)) announced.push_back(std::move(e));
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  for (json& e : events.events_until_quiet("auto_capture", 500)) announced.push_back(std::move(e));
  ASSERT_TRUE(control.request({{"cmd", "auto_capture"}, {"enabled", false}}));

  // Three announcements, each of a set whose frames are still frames of periods 1, 2 and 4.
  ASSERT_EQ(announced.size(), 3u) << json(announced).dump();
  std::vector<int> periods;
  for (const json& e : announced) {
    EXPECT_EQ(e["kind"], "global");
    EXPECT_TRUE(e["camera"].is_null());
    const int id = e["set"].get<int>();
    EXPECT_NE(e["message"].get<std::string>().find("auto-captured global set " + std::to_string(id)),
              std::string::npos);
    std::set<int> seen;
    for (std::size_t c = 0; c < sim.file.rig.cameras.size(); ++c) {
      const fs::path png = fs::path(sim.options.session_dir) / "sets" / set_dir_name(id) /
                           (sim.file.rig.cameras[c].name + ".png");
      const int k = frame_index(replay.frames[c], cv::imread(png.string(), cv::IMREAD_UNCHANGED));
      ASSERT_GE(k, 0) << png;
      seen.insert(replay.segment[static_cast<std::size_t>(k)]);
    }
    ASSERT_EQ(seen.size(), 1u) << "set " << id << ": the cameras' frames come from different periods";
    EXPECT_NE(*seen.begin(), 0) << "set " << id << " was taken while the board moved";
    periods.push_back(*seen.begin());
  }
  EXPECT_EQ(periods, (std::vector<int>{1, 2, 4}));
  auto sets = control.request({{"cmd", "list_sets"}});
  ASSERT_TRUE(sets);
  EXPECT_EQ((*sets)["total"], prior_sets + 3);

  // The third still period was refused as a near-duplicate of the first auto-captured set, by the
  // pose once the estimate exists, in the image before.
  ASSERT_FALSE(duplicate_messages.empty());
  const std::string& why = duplicate_messages.back();
  EXPECT_NE(why.find("near-duplicate of set " + std::to_string(announced[0]["set"].get<int>())),
            std::string::npos)
      << why;
  EXPECT_NE(why.find(prior_sets > 0 ? " deg from it" : " px from it"), std::string::npos) << why;
}

INSTANTIATE_TEST_SUITE_P(BeforeAndAfterAFirstSolution, DaemonAutoCapture, ::testing::Values(0, 3));

}  // namespace
}  // namespace rigcal

namespace rigcal {
namespace {

// Auto-capture for one camera's intrinsic sets: the other camera is ignored, a still board is
// taken once, the same pose again after leaving the view is a near-duplicate, a new pose is taken.
TEST(DaemonAutoCaptureIntrinsic, TakesTheOneCamerasStillBoardOnceAndNotItsDuplicate) {
  RigConfig base = test::small_glass_rig();
  base.auto_capture.still_s = 0.4;
  test::SimulatedRigDaemon sim(base, 9);
  sim.options.auto_capture_detect_hz = 10;
  sim.start();
  ProtocolClient control, events;
  ASSERT_TRUE(control.connect(sim.socket()));
  ASSERT_TRUE(events.connect(sim.socket()));
  ASSERT_TRUE(events.request({{"cmd", "watch"}}));
  auto on = control.request(
      {{"cmd", "auto_capture"}, {"enabled", true}, {"kind", "intrinsic"}, {"camera", "cam2"}});
  ASSERT_TRUE(on && on->value("ok", false));
  EXPECT_EQ((*on)["auto_capture"]["kind"], "intrinsic");
  EXPECT_EQ((*on)["auto_capture"]["camera"], "cam2");

  SimRng rng(4);
  const std::vector<Pose> poses = sample_intrinsic_board_poses(sim.scene.truth(), 1, 2, rng);
  const cv::Mat blank(sim.file.rig.cameras[0].height, sim.file.rig.cameras[0].width, CV_8UC1, cv::Scalar(90));
  auto show = [&](const cv::Mat& cam2_view) {
    sim.fakes[0]->show(blank);  // cam1 sees nothing: it does not matter
    sim.fakes[1]->show(cam2_view);
  };
  // The auto-captures of a view held still: the first, then any other within three still periods
  // (a second one would need the board still that long again).
  auto captures_of = [&](const cv::Mat& cam2_view) {
    show(cam2_view);
    std::vector<json> got;
    if (auto first = events.read_event("auto_capture", 20000)) got.push_back(*first);
    const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(1200);
    while (std::chrono::steady_clock::now() < until) {
      if (auto more = events.read_event("auto_capture", 50)) got.push_back(*more);
    }
    return got;
  };
  // The auto-captures while a view is held until auto-capture's state is `state` (none expected).
  auto captures_until = [&](const cv::Mat& cam2_view, const std::string& state) {
    show(cam2_view);
    const auto st = control.wait_for_status(
        [&](const json& s) { return s["auto_capture"]["state"] == state; }, 20000, 50);
    EXPECT_TRUE(st) << "auto-capture never reached state " << state;
    return events.events_until_quiet("auto_capture", 50);
  };
  const cv::Mat first = sim.scene.render(1, poses[0], 1);
  std::vector<json> got = captures_of(first);
  ASSERT_EQ(got.size(), 1u) << json(got).dump();
  EXPECT_EQ(got[0]["kind"], "intrinsic");
  EXPECT_EQ(got[0]["camera"], "cam2");
  EXPECT_NE(got[0]["message"].get<std::string>().find("intrinsic set 1 of cam2"), std::string::npos)
      << got[0];
  auto sets = control.request({{"cmd", "list_sets"}});
  ASSERT_TRUE(sets);
  ASSERT_EQ((*sets)["total"], 1);
  EXPECT_EQ((*sets)["sets"][0]["kind"], "intrinsic");
  EXPECT_EQ((*sets)["sets"][0]["camera"], "cam2");

  EXPECT_TRUE(captures_until(blank, "no_board").empty());
  EXPECT_TRUE(captures_until(sim.scene.render(1, poses[0], 2), "duplicate").empty()) << "the same pose again";
  auto st = control.request({{"cmd", "status"}});
  ASSERT_TRUE(st);
  EXPECT_EQ((*st)["auto_capture"]["state"], "duplicate") << (*st)["auto_capture"];
  EXPECT_NE((*st)["auto_capture"]["message"].get<std::string>().find("near-duplicate of set 1"),
            std::string::npos);

  got = captures_of(sim.scene.render(1, poses[1], 3));
  ASSERT_EQ(got.size(), 1u) << json(got).dump();
  EXPECT_EQ(got[0]["set"], 2);
}

}  // namespace
}  // namespace rigcal
