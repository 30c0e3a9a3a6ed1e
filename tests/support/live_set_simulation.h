#pragma once
// Simulated committed sets for the live estimate's tests and bench: a ground-truth rig from the
// simulator's generator, board poses from its pose sampler, and the corners every camera would
// find, as exact projections (project_print_point: through the glass for a back camera) plus
// Gaussian pixel noise. No image is rendered: the live estimate's tests need hundreds of sets in
// seconds, and the detector's own accuracy is tested elsewhere (board_detector_accuracy_test).

#include <cstdint>
#include <string>
#include <vector>

#include "rigcal/calib/guidance/live_estimate.h"
#include "rigcal/calib/sim/board_pose_sampler.h"
#include "rigcal/calib/sim/rig_generator.h"
#include "rigcal/calib/sim/sim_random.h"

namespace rigcal::test {

// The corners of the board at `camera_from_board` that project inside the camera's image.
inline RigObservation simulated_view(const SimRig& rig, int camera, const Pose& camera_from_board,
                                     bool direct, double noise_px, SimRng& rng) {
  const SimCamera& cam = rig.cameras[static_cast<std::size_t>(camera)];
  RigObservation obs;
  obs.camera = camera;
  for (int id = 0; id < rig.cols * rig.rows; ++id) {
    const Eigen::Vector2d xy((id % rig.cols) * rig.square_mm, (id / rig.cols) * rig.square_mm);
    Eigen::Vector2d px;
    if (!project_print_point(cam.intrinsics, camera_from_board, direct ? 0.0 : rig.thickness_mm,
                             rig.refractive_index, xy, &px)) {
      continue;
    }
    px += noise_px * Eigen::Vector2d(rng.normal(), rng.normal());
    if (px.x() < 0 || px.y() < 0 || px.x() > cam.intrinsics.width - 1 || px.y() > cam.intrinsics.height - 1)
      continue;
    obs.ids.push_back(id);
    obs.pixels.push_back(px);
  }
  return obs;
}

// A global set with the board at `master_from_board`: every camera on its own side of the glass.
inline LiveSet simulated_global_set(const SimRig& rig, int id, const Pose& master_from_board, double noise_px,
                                    SimRng& rng) {
  LiveSet set;
  set.set = id;
  for (std::size_t k = 0; k < rig.cameras.size(); ++k) {
    const Pose A = rig.cameras[k].camera_from_master * master_from_board;
    const bool beyond = A.inverse().t.z() > rig.thickness_mm;
    if (beyond != (rig.cameras[k].side == Side::kBack)) continue;
    RigObservation obs = simulated_view(rig, static_cast<int>(k), A, false, noise_px, rng);
    obs.set = id;
    if (obs.ids.size() >= 4) set.views.push_back(std::move(obs));
  }
  return set;
}

// An intrinsic set of `camera` with the board at `camera_from_board` (the print facing it: direct).
inline LiveSet simulated_intrinsic_set(const SimRig& rig, int id, int camera, const Pose& camera_from_board,
                                       double noise_px, SimRng& rng) {
  LiveSet set;
  set.set = id;
  set.intrinsic = true;
  set.camera = camera;
  RigObservation obs = simulated_view(rig, camera, camera_from_board, true, noise_px, rng);
  obs.set = id;
  set.views.push_back(std::move(obs));
  return set;
}

// The simulated operator: from 4 random global sets and 2 intrinsic sets per camera, add global
// sets until the rig file's targets are met; returns the number added (cap + 1 when the cap is
// reached first). How the next board pose is chosen:
enum class OperatorStrategy {
  kSuggested,   // LiveEstimator::suggest_global's pose
  kRandom,      // a random pose from the pose sampler at its defaults
  kRandomWide,  // a random pose from the sampler at the suggestions' ranges (suggestion_sampler_options)
};

inline int simulated_operator(const RigConfig& rig, std::uint64_t seed, OperatorStrategy strategy,
                              int candidates, int cap, double noise_px = 0.2,
                              std::string* failure = nullptr) {
  const SimRig truth = generate_sim_rig(rig, seed);
  SimRng rng(mix_seed(seed, 1));
  LiveEstimator live(rig);
  int id = 1;
  for (const Pose& p : sample_global_board_poses(truth, 4, rng)) {
    live.add(simulated_global_set(truth, id++, p, noise_px, rng));
  }
  for (std::size_t k = 0; k < truth.cameras.size(); ++k) {
    for (const Pose& p : sample_intrinsic_board_poses(truth, static_cast<int>(k), 2, rng)) {
      live.add(simulated_intrinsic_set(truth, id++, static_cast<int>(k),
                                       truth.cameras[k].camera_from_master * p, noise_px, rng));
    }
  }
  for (int added = 0; added <= cap; ++added) {
    const LiveUncertainty u = live.update();
    if (u.state != LiveState::kSolved) {
      if (failure) *failure = u.message;
      return cap + 1;
    }
    if (u.enough) return added;
    Pose next;
    if (strategy == OperatorStrategy::kSuggested) {
      const PoseSuggestion s =
          live.suggest_global(candidates, mix_seed(seed, 100 + static_cast<std::uint64_t>(added)));
      if (!s.valid) {
        if (failure) *failure = s.predicted.message;
        return cap + 1;
      }
      next = s.board_pose;
    } else {
      const BoardPoseSamplerOptions options = strategy == OperatorStrategy::kRandomWide
                                                  ? suggestion_sampler_options()
                                                  : BoardPoseSamplerOptions{};
      next = sample_global_board_poses(truth, 1, rng, options).front();
    }
    live.add(simulated_global_set(truth, id++, next, noise_px, rng));
  }
  return cap + 1;
}

}  // namespace rigcal::test
