#include "rigcal/calib/sim/sim_session.h"

#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <stdexcept>

#include "rigcal/calib/formats/session_writer.h"
#include "rigcal/calib/sim/board_pose_sampler.h"
#include "rigcal/calib/sim/board_renderer.h"
#include "rigcal/calib/sim/rig_generator.h"
#include "rigcal/calib/sim/sim_random.h"
#include "rigcal/calib/sim/sim_scenario.h"

namespace rigcal {

namespace {

namespace fs = std::filesystem;

SetRecord make_record(const RigConfig& rig, const PlannedSet& planned, const std::vector<bool>& seen,
                      int index, bool bayer) {
  SetRecord set;
  set.kind = planned.kind;
  if (planned.kind == SetKind::kIntrinsic) set.camera = rig.cameras[planned.camera].name;
  set.created = now_iso8601();
  for (int c = 0; c < static_cast<int>(rig.cameras.size()); ++c) {
    if (!seen[static_cast<std::size_t>(c)]) continue;
    const CameraConfig& cam = rig.cameras[c];
    FrameRecord f;
    f.camera = cam.name;
    f.file = cam.name + ".png";
    f.serial = "sim-" + cam.name;
    f.frame_id = static_cast<std::uint64_t>(index);
    // A simulated trigger every 500 ms, all cameras exposing at once.
    f.device_timestamp_ns = static_cast<std::int64_t>(index) * 500000000LL;
    f.system_timestamp_ns = f.device_timestamp_ns;
    f.exposure_us = cam.exposure_us;
    f.gain = cam.gain_db;
    f.pixel_format = bayer ? "BayerRG8" : "Mono8";
    f.bayer_pattern = bayer ? "RGGB" : "";
    set.frames.push_back(f);
  }
  return set;
}

}  // namespace

std::vector<PlannedSet> plan_session(const SimRig& sim, int global_sets, int intrinsic_sets,
                                     std::uint64_t seed) {
  std::vector<PlannedSet> plan;
  SimRng global_rng(mix_seed(seed, 1));
  for (const Pose& p : sample_global_board_poses(sim, global_sets, global_rng))
    plan.push_back({SetKind::kGlobal, -1, p});
  for (int c = 0; c < static_cast<int>(sim.cameras.size()); ++c) {
    SimRng rng(mix_seed(seed, 100 + static_cast<std::uint64_t>(c)));
    for (const Pose& p : sample_intrinsic_board_poses(sim, c, intrinsic_sets, rng))
      plan.push_back({SetKind::kIntrinsic, c, p});
  }
  return plan;
}

namespace {

void check_session_options(const SimSessionOptions& options) {
  if (options.global_sets < 0 || options.intrinsic_sets < 0)
    throw std::invalid_argument("the numbers of sets must not be negative");
  if (options.global_sets + options.intrinsic_sets == 0)
    throw std::invalid_argument("nothing to render: no sets asked for");
  if (options.out_dir.empty()) throw std::invalid_argument("no output session directory given");
  std::error_code ec;
  if (fs::exists(options.out_dir, ec) && !fs::is_empty(options.out_dir, ec))
    throw std::invalid_argument("output " + options.out_dir +
                                " exists and is not empty: choose a new session directory");
}

// The rig to render: a scenario's (with its sets), or the generator's from the seed or from a
// truth file (its sets planned by plan_sets).
SimScenario simulated_rig(const SimSessionOptions& options, const RigConfig& rig) {
  if (options.scenario == "linear-array") {
    if (options.intrinsic_sets != 0)
      throw std::invalid_argument("the linear-array scenario has no intrinsic sets");
    if (!options.truth_in.empty())
      throw std::invalid_argument("a scenario makes its own truth: no truth file with it");
    LinearArrayOptions la;
    la.positions = options.global_sets;
    la.sparse_views = std::min(la.sparse_views, la.positions);
    return linear_array_scenario(rig, options.seed, la);
  }
  if (!options.scenario.empty()) throw std::invalid_argument("unknown scenario '" + options.scenario + "'");
  SimScenario generated;
  generated.rig = options.truth_in.empty() ? generate_sim_rig(rig, options.seed)
                                           : sim_rig_from_truth(rig, load_calibration(options.truth_in));
  return generated;
}

// Without a scenario: the sets from the seed, a global set seen by every camera, an intrinsic set
// by its camera alone.
void plan_sets(const SimSessionOptions& options, SimScenario* scenario) {
  if (!options.scenario.empty()) return;
  scenario->sets = plan_session(scenario->rig, options.global_sets, options.intrinsic_sets, options.seed);
  scenario->seen.clear();
  for (const PlannedSet& planned : scenario->sets) {
    std::vector<bool> s(scenario->rig.cameras.size(), planned.kind == SetKind::kGlobal);
    if (planned.kind == SetKind::kIntrinsic) s[static_cast<std::size_t>(planned.camera)] = true;
    scenario->seen.push_back(s);
  }
}

BoardAppearance board_look(const SimSessionOptions& options, const SimRig& sim) {
  BoardAppearance board = board_appearance(sim);
  if (!std::isfinite(options.wedge_deg) || std::abs(options.wedge_deg) > 5)
    throw std::invalid_argument("the glass wedge must be within +-5 deg");
  board.wedge_deg = options.wedge_deg;
  return board;
}

SensorOptions sensor_options(const SimSessionOptions& options) {
  SensorOptions sensor;
  sensor.read_noise_dn = options.noise_sigma;
  sensor.blur_sigma_px = options.blur_sigma_px;
  sensor.vignetting = options.vignetting;
  sensor.bayer = options.bayer;
  return sensor;
}

std::vector<std::unique_ptr<PixelRays>> camera_rays(const SimRig& sim) {
  std::vector<std::unique_ptr<PixelRays>> rays;
  for (const SimCamera& cam : sim.cameras) {
    try {
      rays.push_back(std::make_unique<PixelRays>(cam.intrinsics));
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument("camera " + cam.name + ": " + e.what());
    }
  }
  return rays;
}

// SimSessionOptions::move_camera's index, -1 without a move; throws naming an unknown camera.
int moved_camera_index(const SimSessionOptions& options, const SimRig& sim) {
  if (options.move_camera.empty()) return -1;
  for (std::size_t c = 0; c < sim.cameras.size(); ++c) {
    if (sim.cameras[c].name == options.move_camera) return static_cast<int>(c);
  }
  throw std::invalid_argument("--move-camera " + options.move_camera + ": no such camera in the rig");
}

// The moved camera's pose: its centre C' = C + dC and its orientation R' = R exp(-[w]), so that
// its axes turn by w in the master frame, X_cam = R' (X_master - C').
Pose moved_camera_pose(const SimSessionOptions& options, const SimRig& sim) {
  const Pose& p = sim.cameras[static_cast<std::size_t>(moved_camera_index(options, sim))].camera_from_master;
  const Eigen::Vector3d centre = p.inverse().t + options.move_centre_mm;
  const Eigen::Matrix3d R = p.R * angle_axis_to_rotation(-options.move_rotation_deg * M_PI / 180);
  return {R, -(R * centre)};
}

// Renders every planned set's frames and commits them to the session, in plan order; the set ids
// and board poses, for the truth.
void write_sets(const SimSessionOptions& options, const RigConfig& rig, const SimScenario& scenario,
                const std::vector<std::unique_ptr<PixelRays>>& rays, const BoardAppearance& board,
                const SensorOptions& sensor, std::vector<int>* ids, std::vector<Pose>* poses) {
  SessionInfo info;
  info.rig = rig;
  info.created = now_iso8601();
  info.rigcal_version = rigcal_version();
  info.host = "rigcal-sim";
  SessionWriter writer(options.out_dir, info);
  const int ncam = static_cast<int>(scenario.rig.cameras.size());
  const int moved_camera = moved_camera_index(options, scenario.rig);
  const Pose moved_pose = moved_camera >= 0 ? moved_camera_pose(options, scenario.rig) : Pose{};
  for (std::size_t k = 0; k < scenario.sets.size(); ++k) {
    const PlannedSet& planned = scenario.sets[k];
    const std::uint64_t set_seed = mix_seed(options.seed, 0x10000 + k);
    std::vector<cv::Mat> images;
    for (int c = 0; c < ncam; ++c) {
      if (!scenario.seen[k][static_cast<std::size_t>(c)]) continue;
      const std::uint64_t frame_seed = mix_seed(set_seed, static_cast<std::uint64_t>(c));
      SensorOptions frame_sensor = sensor;
      if (options.reflections) {
        // About half the frames catch one to three highlights.
        SimRng r(mix_seed(frame_seed, 9));
        frame_sensor.reflections = r.uniform() < 0.5 ? 1 + static_cast<int>(r.uniform() * 3) : 0;
      }
      const bool moved = c == moved_camera && planned.kind == SetKind::kGlobal &&
                         static_cast<int>(k) >= options.move_after_sets;
      const Pose& camera_from_master = moved ? moved_pose : scenario.rig.cameras[c].camera_from_master;
      images.push_back(render_board(*rays[c], camera_from_master * planned.master_from_board, board,
                                    frame_sensor, frame_seed));
    }
    ids->push_back(writer.commit_set(
        make_record(rig, planned, scenario.seen[k], static_cast<int>(k), options.bayer), images));
    poses->push_back(planned.master_from_board);
  }
}

// The same rig with every camera a fake one serving its frames of this session, and the daemon's
// socket and storage beside the replay rig file, so a replay never meets the socket of a daemon
// driving real cameras.
void write_replay_rig(const SimSessionOptions& options, const RigConfig& rig) {
  RigConfig replay = rig;
  for (CameraConfig& cam : replay.cameras) {
    cam.backend = Backend::kFake;
    cam.device = fs::absolute(options.out_dir).lexically_normal().string();
  }
  const fs::path replay_dir = fs::absolute(options.replay_rig_out).parent_path();
  replay.daemon.socket = (replay_dir / "acquire.sock").string();
  replay.storage.root = (replay_dir / "sessions").string();
  save_rig_config(options.replay_rig_out, replay);
}

}  // namespace

CalibrationResult render_session(const SimSessionOptions& options) {
  check_session_options(options);
  RigConfig rig = load_rig_config(options.rig_path);
  SimScenario scenario = simulated_rig(options, rig);
  moved_camera_index(options, scenario.rig);
  const BoardAppearance board = board_look(options, scenario.rig);
  const SensorOptions sensor = sensor_options(options);

  tbb::task_arena arena(options.threads > 0 ? options.threads : tbb::task_arena::automatic);
  std::vector<int> ids;
  std::vector<Pose> poses;
  arena.execute([&] {
    // Every pose is planned before anything is written: a rig that cannot be rendered leaves no
    // session behind.
    plan_sets(options, &scenario);
    const std::vector<std::unique_ptr<PixelRays>> rays = camera_rays(scenario.rig);
    for (CameraConfig& cam : rig.cameras) cam.pixel_format = options.bayer ? "BayerRG8" : "Mono8";
    write_sets(options, rig, scenario, rays, board, sensor, &ids, &poses);
  });

  if (!options.replay_rig_out.empty()) write_replay_rig(options, rig);
  CalibrationResult truth = sim_rig_to_calibration(scenario.rig, ids, poses);
  truth.inputs.session = options.out_dir;
  truth.inputs.set_ids = ids;
  truth.inputs.rigcal_version = rigcal_version();
  save_calibration(
      options.truth_out.empty() ? (fs::path(options.out_dir) / "truth.yaml").string() : options.truth_out,
      truth);
  const int moved = moved_camera_index(options, scenario.rig);
  if (moved >= 0) {
    CalibrationResult after = truth;
    const Pose p = moved_camera_pose(options, scenario.rig);
    after.cameras[static_cast<std::size_t>(moved)].R = p.R;
    after.cameras[static_cast<std::size_t>(moved)].t_mm = p.t;
    save_calibration(options.moved_truth_out.empty()
                         ? (fs::path(options.out_dir) / "truth-after-move.yaml").string()
                         : options.moved_truth_out,
                     after);
  }
  return truth;
}

}  // namespace rigcal
