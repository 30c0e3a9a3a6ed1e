#pragma once
// The simulated operator (docs/daemon.md, "The simulated operator"): the daemon in this process
// over fake cameras that show what the simulator renders for the board pose the operator holds
// (FakeCamera::show: the truth rig's view of the glass board, rendered by board_renderer.h),
// driven through the control socket as a person with the GUI would: hold the board at a pose,
// capture a global set, wait for the guidance, until the rig file's targets are met. The pose is
// either (a) the daemon's suggestion each time (once it has one; random poses until then) or (b)
// a random pose of the simulator's pose sampler. Shared by the test and the benchmark.

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "rigcal/calib/formats/rig_config.h"
#include "rigcal/calib/sim/board_pose_sampler.h"
#include "rigcal/calib/sim/board_renderer.h"
#include "rigcal/calib/sim/rig_generator.h"
#include "support/daemon_thread.h"
#include "support/fake_rig_file.h"
#include "support/protocol_client.h"
#include "support/scratch_dir.h"

namespace rigcal::test {

struct OperatorOptions {
  bool follow_suggestion = true;  // (a); false: (b)
  int max_sets = 40;              // give up after this many committed sets
  std::uint64_t seed = 1;         // the truth rig (the generator's) and the random poses
  double noise_dn = 1.0;          // read noise of the rendered frames
  int global_candidates = 64;     // the daemon's candidates per suggestion
};

struct OperatorResult {
  int sets = 0;                    // global sets committed when the targets were met (or max_sets)
  bool enough = false;             // the targets were met
  int followed = 0;                // sets taken at the suggested pose
  int refused = 0;                 // suggested poses the board check refused (a camera did not see it whole)
  std::vector<double> publish_ms;  // capture reply received to its guidance received
  std::vector<double> solve_ms;    // the update's own time (G.solve_ms)
  nlohmann::json last_guidance;
  std::string error;  // why the run stopped early, if it did
};

inline Pose pose_from_json(const nlohmann::json& p) {
  Pose pose;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j)
      pose.R(i, j) = p["R"][static_cast<std::size_t>(i)][static_cast<std::size_t>(j)].get<double>();
    pose.t(i) = p["t_mm"][static_cast<std::size_t>(i)].get<double>();
  }
  return pose;
}

// Two cameras either side of a glass board of 9 x 6 inner corners (n fixed), 512 x 400 px: small
// enough for tests of seconds. Targets: 0.5 mm and 0.1 deg.
inline RigConfig small_glass_rig() {
  RigConfig rig;
  rig.name = "small-glass";
  rig.master = "cam1";
  for (const auto& [name, side] :
       std::vector<std::pair<std::string, Side>>{{"cam1", Side::kFront}, {"cam2", Side::kBack}}) {
    CameraConfig c;
    c.name = name;
    c.side = side;
    c.width = 512;
    c.height = 400;
    c.backend = Backend::kFake;
    c.device = "unused";
    rig.cameras.push_back(c);
  }
  rig.board.cols = 9;
  rig.board.rows = 6;
  rig.board.square_mm = 12;
  rig.board.glass.thickness_mm = 4;
  rig.board.glass.estimate_index = false;
  rig.quality.target_sigma_mm = 0.5;
  rig.quality.target_sigma_deg = 0.1;
  return rig;
}

// What the cameras of the truth rig see of the board at master_from_board.
class SimulatedScene {
 public:
  SimulatedScene(const RigConfig& rig, std::uint64_t seed, double noise_dn)
      : truth_(generate_sim_rig(rig, seed)) {
    for (const SimCamera& c : truth_.cameras) rays_.emplace_back(c.intrinsics);
    look_ = board_appearance(truth_);
    sensor_.read_noise_dn = noise_dn;
  }
  const SimRig& truth() const { return truth_; }
  cv::Mat render(std::size_t camera, const Pose& master_from_board, std::uint64_t seed) const {
    return render_board(rays_[camera], truth_.cameras[camera].camera_from_master * master_from_board, look_,
                        sensor_, seed);
  }

 private:
  SimRig truth_;
  std::vector<PixelRays> rays_;
  BoardAppearance look_;
  SensorOptions sensor_;
};

// The rig of the fake cameras in `dir` (each replays one blank frame until shown a scene).
inline RigConfig fake_backend_rig(RigConfig rig, const std::filesystem::path& dir) {
  for (CameraConfig& c : rig.cameras) {
    const std::filesystem::path rec = dir / "rec" / c.name;
    std::filesystem::create_directories(rec);
    cv::imwrite((rec / "blank.png").string(), cv::Mat(c.height, c.width, CV_8UC1, cv::Scalar(90)));
    c.backend = Backend::kFake;
    c.device = rec.string();
    c.fake = FakeCameraOptions{};
  }
  rig.trigger.timeout_ms = 5000;
  rig.trigger.max_spread_ms = 1000;
  // The simulated operator's board jumps from pose to pose (show()): a preview detection of the
  // new pose just before the capture would be motion no hand makes. Tests of motion set it.
  rig.quality.max_motion_px = 0;
  return rig;
}

// The next guidance event on `events` with update > after (and, with want_suggestion, a
// suggestion or a state that will never have one); nullopt on timeout.
inline std::optional<nlohmann::json> next_guidance(ProtocolClient& events, std::uint64_t after,
                                                   bool want_suggestion, int timeout_ms) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  for (;;) {
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now())
            .count();
    if (left <= 0) return std::nullopt;
    auto line = events.read_line(static_cast<int>(left));
    if (!line) return std::nullopt;
    const nlohmann::json e = nlohmann::json::parse(*line, nullptr, false);
    if (!e.is_object() || e.value("event", "") != "guidance") continue;
    const nlohmann::json& g = e["guidance"];
    if (g.value("update", std::uint64_t{0}) <= after) continue;
    if (!want_suggestion || !g["suggestion"].is_null() || g.value("state", "") != "solved" ||
        g.value("enough", false)) {
      return g;
    }
  }
}

// The daemon in this process over fake cameras showing the simulated scene; start() and stop()
// may be repeated (a restart on the same session).
struct SimulatedRigDaemon {
  ScratchDir dir{"simrig"};
  FakeRigFile file;
  SimulatedScene scene;
  DaemonOptions options;
  std::vector<FakeCamera*> fakes;
  DaemonThread daemon;

  SimulatedRigDaemon(const RigConfig& rig_template, std::uint64_t seed, double noise_dn = 1.0)
      : file(dir.path(), fake_backend_rig(rig_template, dir.path())), scene(file.rig, seed, noise_dn) {
    file.save();
    options.config_path = config();
    options.session_dir = file.session();
    options.detect_hz = 0.5;  // nobody watches the previews
  }
  std::string config() const { return file.config(); }
  std::string socket() const { return file.socket(); }

  void start() { daemon.start(options, fake_cameras(file.rig, &fakes)); }
  void stop() { daemon.stop(); }
  // Every camera shows the board at master_from_board (noise from seed).
  void show(const Pose& master_from_board, std::uint64_t seed) {
    for (std::size_t c = 0; c < fakes.size(); ++c)
      fakes[c]->show(scene.render(c, master_from_board, seed * 16 + c));
  }
};

inline OperatorResult run_simulated_operator(const RigConfig& rig_template, const OperatorOptions& o) {
  OperatorResult out;
  SimulatedRigDaemon sim(rig_template, o.seed, o.noise_dn);
  sim.options.guidance_global_candidates = o.global_candidates;
  sim.start();

  ProtocolClient control, events;
  if (!control.connect(sim.socket()) || !events.connect(sim.socket()) ||
      !events.request({{"cmd", "watch"}})) {
    out.error = "cannot reach the daemon";
    return out;
  }
  SimRng rng(o.seed * 7919 + 3);
  // The random poses as the sampler stratifies them over a session of max_sets sets.
  const std::vector<Pose> random = sample_global_board_poses(sim.scene.truth(), o.max_sets, rng);
  std::size_t next_random = 0;
  nlohmann::json g;
  std::uint64_t frame_seed = o.seed * 1000;
  while (out.sets < o.max_sets) {
    const bool follow = o.follow_suggestion && g.is_object() && g["suggestion"].is_object();
    Pose pose;
    if (follow) {
      pose = pose_from_json(g["suggestion"]["pose"]);
    } else if (next_random < random.size()) {
      pose = random[next_random++];
    } else {
      out.error = "ran out of random poses";
      break;
    }
    sim.show(pose, ++frame_seed);
    const std::uint64_t before = sim.daemon->guidance_updates();
    auto reply = control.request({{"cmd", "capture_global"}}, 120000);
    const auto t_reply = std::chrono::steady_clock::now();
    if (!reply) {
      out.error = "no reply to capture_global";
      break;
    }
    if (!reply->value("ok", false)) {
      // A pose a camera did not see whole: the next one is a random pose.
      if (follow) ++out.refused;
      g["suggestion"] = nullptr;
      continue;
    }
    ++out.sets;
    out.followed += follow;
    auto figures = next_guidance(events, before, false, 120000);
    if (!figures) {
      out.error = "no guidance after set " + std::to_string(out.sets);
      break;
    }
    out.publish_ms.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t_reply).count());
    out.solve_ms.push_back(figures->value("solve_ms", 0.0));
    g = *figures;
    if (g.value("enough", false)) {
      out.enough = true;
      break;
    }
    if (o.follow_suggestion && g.value("state", "") == "solved") {
      auto with = next_guidance(events, before, true, 120000);
      if (with) g = *with;
    }
  }
  out.last_guidance = g;
  return out;
}

}  // namespace rigcal::test
