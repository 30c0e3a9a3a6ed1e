#pragma once
// The daemon's live guidance (docs/daemon.md, "Live guidance"; the published object G of
// docs/protocol.md): the corners of every committed set feed a LiveEstimator (live_estimate.h)
// on one worker thread of its own, never on the control loop nor under the rig lock. Sets that
// arrive while an update runs wait, and the next update takes them all. After every update the
// figures are published at once (suggestion null), then the next poses to show are computed and
// published again; new sets cut that short.
//
// The sets already in the session at start are detected on the same thread, in the background,
// with the detector options of the daemon's board check (rig_detector_options).

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "rigcal/acquire/auto_capture.h"
#include "rigcal/acquire/protocol_messages.h"
#include "rigcal/calib/formats/rig_config.h"
#include "rigcal/calib/guidance/live_estimate.h"

namespace rigcal {

struct LiveGuidanceOptions {
  int global_candidates = 64;     // candidate poses per global suggestion
  int intrinsic_candidates = 32;  // per camera's intrinsic suggestion
  std::uint64_t seed = 1;         // of the candidates (varied per update)
  bool intrinsic_suggestions = true;
  // Test hook: every update's estimate passes through it before it is published (the daemon's
  // handling of a rejected estimate is tested without making the solve diverge).
  std::function<void(LiveUncertainty&)> review;
};

class LiveGuidance {
 public:
  // publish: called on the worker thread with every new G (the daemon broadcasts it).
  LiveGuidance(const RigConfig& rig, std::function<void(const protocol::Guidance&)> publish,
               LiveGuidanceOptions options = {});
  ~LiveGuidance();
  LiveGuidance(const LiveGuidance&) = delete;
  LiveGuidance& operator=(const LiveGuidance&) = delete;

  // Starts the worker; with session_dir, it first detects the sets already there (ids: which).
  void start(const std::string& session_dir, const std::vector<int>& existing_sets);
  void stop();

  void add(LiveSet set);  // a committed set (views may be empty: nothing found; it is skipped)
  void remove(int set);   // a deleted set

  protocol::Guidance guidance() const;  // G as it stands (for status)
  std::uint64_t updates() const { return updates_; }

  // The near-duplicate question of auto-capture (auto_capture.h) about a still board: global sets
  // by the board pose (locate_board against global_set_poses: within min_distance_mm between the
  // board centres AND min_distance_deg), before a first solution and for intrinsic sets by the
  // image-space rule (image_space_duplicate). Deferred while an update holds the estimate.
  DuplicateVerdict check_duplicate(const std::vector<RigObservation>& views,
                                   const AutoCaptureMode& mode) const;

 private:
  struct Op {
    bool remove = false;
    int set = 0;
    LiveSet live;
  };
  void worker(std::string session_dir, std::vector<int> existing);
  void load_existing(const std::string& session_dir, const std::vector<int>& existing);
  void apply(std::deque<Op>& ops);
  bool ops_pending() const;
  PoseSuggestion best_suggestion(const std::function<PoseSuggestion(int, std::uint64_t)>& suggest,
                                 int candidates, std::uint64_t seed, bool* cut) const;

  RigConfig rig_;
  std::function<void(const protocol::Guidance&)> publish_;
  LiveGuidanceOptions options_;

  mutable std::mutex estimator_mutex_;  // the estimator: held by the worker during updates
  LiveEstimator estimator_;

  mutable std::mutex mutex_;  // everything below
  std::condition_variable cv_;
  std::deque<Op> ops_;
  bool stopping_ = false;
  // The corners of every set the estimator has, for the image-space near-duplicate rule.
  std::map<std::pair<int, bool>, LiveSet> sets_;
  std::set<int> deleted_;  // so that the sets detected at start do not bring back one deleted meanwhile
  protocol::Guidance g_;
  std::vector<protocol::GuidancePoint> history_;
  std::atomic<std::uint64_t> updates_{0};
  std::thread thread_;
};

}  // namespace rigcal
