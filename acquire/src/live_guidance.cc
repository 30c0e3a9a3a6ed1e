#include "rigcal/acquire/live_guidance.h"

#include <oneapi/tbb/task_arena.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <set>

#include "rigcal/acquire/guidance_message.h"
#include "rigcal/calib/detect/session_detections.h"
#include "rigcal/calib/formats/fixed_decimals.h"

namespace rigcal {

namespace {

RigObservation observation(int set, int camera, const std::vector<cv::Point2f>& corners) {
  RigObservation v;
  v.set = set;
  v.camera = camera;
  v.ids.reserve(corners.size());
  v.pixels.reserve(corners.size());
  for (std::size_t k = 0; k < corners.size(); ++k) {
    v.ids.push_back(static_cast<int>(k));
    v.pixels.emplace_back(corners[k].x, corners[k].y);
  }
  return v;
}

}  // namespace

LiveGuidance::LiveGuidance(const RigConfig& rig, std::function<void(const protocol::Guidance&)> publish,
                           LiveGuidanceOptions options)
    : rig_(rig), publish_(std::move(publish)), options_(options), estimator_(rig) {
  g_ = guidance_message(estimator_.last(), rig_);
  g_.message = "no set yet";
}

LiveGuidance::~LiveGuidance() { stop(); }

void LiveGuidance::start(const std::string& session_dir, const std::vector<int>& existing_sets) {
  thread_ = std::thread([this, session_dir, existing_sets] { worker(session_dir, existing_sets); });
}

void LiveGuidance::stop() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void LiveGuidance::add(LiveSet set) {
  if (set.views.empty()) return;
  std::lock_guard<std::mutex> lock(mutex_);
  sets_[{set.set, set.intrinsic}] = set;
  ops_.push_back({false, set.set, std::move(set)});
  cv_.notify_all();
}

void LiveGuidance::remove(int set) {
  std::lock_guard<std::mutex> lock(mutex_);
  sets_.erase({set, false});
  sets_.erase({set, true});
  deleted_.insert(set);
  ops_.push_back({true, set, {}});
  cv_.notify_all();
}

protocol::Guidance LiveGuidance::guidance() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return g_;
}

bool LiveGuidance::ops_pending() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return !ops_.empty() || stopping_;
}

void LiveGuidance::load_existing(const std::string& session_dir, const std::vector<int>& existing) {
  std::vector<SessionFrame> frames;
  try {
    std::vector<std::string> warnings;
    frames = list_session_frames(session_dir, rig_, &warnings);
    for (const std::string& w : warnings) spdlog::warn("live guidance: {}", w);
  } catch (const std::exception& e) {
    spdlog::warn("live guidance: the session's sets are not used: {}", e.what());
    return;
  }
  const std::set<int> wanted(existing.begin(), existing.end());
  frames.erase(std::remove_if(frames.begin(), frames.end(),
                              [&](const SessionFrame& f) { return !wanted.count(f.set_id); }),
               frames.end());
  if (frames.empty()) return;
  const std::string what =
      "detecting the board in the " + std::to_string(wanted.size()) + " sets already in the session";
  {
    std::lock_guard<std::mutex> lock(mutex_);
    g_.message = what;
  }
  // One thread: the background must leave the cores to the captures' board checks. A stop
  // abandons it (a large session takes minutes).
  struct Stopped {};
  oneapi::tbb::task_arena one(1);
  try {
    one.execute([&] {
      detect_session_frames(&frames, rig_, nullptr, [&](int done, int total) {
        std::lock_guard<std::mutex> lock(mutex_);
        if (stopping_) throw Stopped{};
        if (done % 8 == 0)
          g_.message = what + " (" + std::to_string(done) + " of " + std::to_string(total) + " frames)";
      });
    });
  } catch (const Stopped&) {
    return;
  }
  std::map<std::pair<int, bool>, LiveSet> loaded;
  for (const SessionFrame& f : frames) {
    if (!f.detection.found ||
        static_cast<int>(f.detection.corners.size()) != rig_.board.cols * rig_.board.rows) {
      continue;
    }
    const bool intrinsic = f.kind == SetKind::kIntrinsic;
    LiveSet& s = loaded[{f.set_id, intrinsic}];
    s.set = f.set_id;
    s.intrinsic = intrinsic;
    if (intrinsic) s.camera = f.camera;
    s.views.push_back(observation(f.set_id, f.camera, f.detection.corners));
  }
  std::lock_guard<std::mutex> lock(mutex_);
  // Before whatever was queued meanwhile: a deletion queued then must win.
  for (auto it = loaded.rbegin(); it != loaded.rend(); ++it) {
    if (deleted_.count(it->second.set) || sets_.count(it->first)) continue;
    sets_[it->first] = it->second;
    ops_.push_front({false, it->second.set, it->second});
  }
  spdlog::info("live guidance: {} sets of the session detected", loaded.size());
  cv_.notify_all();
}

// The candidates in chunks, the estimate held for one chunk at a time, so that a new set waits for
// one chunk at most (*cut then says the search was abandoned). Scores compare across chunks.
PoseSuggestion LiveGuidance::best_suggestion(const std::function<PoseSuggestion(int, std::uint64_t)>& suggest,
                                             int candidates, std::uint64_t seed, bool* cut) const {
  constexpr int kChunk = 8;
  PoseSuggestion best;
  for (int done = 0, k = 0; done < candidates; done += kChunk, ++k) {
    PoseSuggestion s;
    {
      std::lock_guard<std::mutex> est(estimator_mutex_);
      s = suggest(std::min(kChunk, candidates - done), seed + static_cast<std::uint64_t>(k));
    }
    if (s.valid && (!best.valid || s.score < best.score)) best = std::move(s);
    if (ops_pending()) {
      *cut = true;
      break;
    }
  }
  return best;
}

void LiveGuidance::worker(std::string session_dir, std::vector<int> existing) {
  if (!session_dir.empty() && !existing.empty()) load_existing(session_dir, existing);
  for (;;) {
    std::deque<Op> ops;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      cv_.wait(lock, [&] { return stopping_ || !ops_.empty(); });
      if (stopping_) return;
      ops.swap(ops_);
      // A rejection stands until an update says otherwise: "solving" would present the rejected
      // figures as the previous update's.
      if (g_.state != "waiting" && g_.state != "rejected") g_.state = "solving";
    }
    LiveUncertainty u;
    {
      std::lock_guard<std::mutex> est(estimator_mutex_);
      for (Op& op : ops) {
        if (op.remove) {
          estimator_.remove(op.set);
        } else {
          estimator_.add(std::move(op.live));
        }
      }
      u = estimator_.update();
    }
    if (options_.review) options_.review(u);
    const std::uint64_t n = updates_ + 1;
    protocol::Guidance g = guidance_message(u, rig_);
    g.update = n;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (u.state == LiveState::kSolved)
        history_.push_back({u.global_sets, u.intrinsic_sets, worst_figures(u)});
      g.history = history_;
      g_ = g;
    }
    updates_ = n;
    if (u.state == LiveState::kRejected) spdlog::warn("live guidance: {}", protocol::rejection_text(g));
    publish_(g);
    // A rejected solution suggests nothing: its covariance is not the rig's.
    if (u.state != LiveState::kSolved || ops_pending()) continue;

    // The figures are out; now the next poses, cut short by new sets.
    const std::uint64_t seed = options_.seed + 1000003ULL * n;
    bool cut = false;
    const PoseSuggestion global = best_suggestion(
        [&](int count, std::uint64_t chunk_seed) { return estimator_.suggest_global(count, chunk_seed); },
        options_.global_candidates, seed, &cut);
    if (cut) continue;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (!ops_.empty() || stopping_) continue;
      g_.suggestion =
          global.valid ? std::optional<protocol::Suggestion>(suggestion_message(global, rig_)) : std::nullopt;
      g = g_;
    }
    publish_(g);
    if (!options_.intrinsic_suggestions) continue;
    std::vector<protocol::Suggestion> intrinsic;
    for (std::size_t c = 0; c < u.cameras.size() && !cut; ++c) {
      if (u.cameras[c].focal_px <= 0) continue;  // intrinsics fixed: nothing to suggest
      const int camera = static_cast<int>(c);
      const PoseSuggestion s = best_suggestion(
          [&](int count, std::uint64_t chunk_seed) {
            return estimator_.suggest_intrinsic(camera, count, chunk_seed);
          },
          options_.intrinsic_candidates, seed + 7919 * (c + 1), &cut);
      if (s.valid && !cut) intrinsic.push_back(suggestion_message(s, rig_));
    }
    if (cut || intrinsic.empty()) continue;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (!ops_.empty() || stopping_) continue;
      g_.intrinsic_suggestions = intrinsic;
      g = g_;
    }
    publish_(g);
  }
}

DuplicateVerdict LiveGuidance::check_duplicate(const std::vector<RigObservation>& views,
                                               const AutoCaptureMode& mode) const {
  const AutoCaptureConfig& a = rig_.auto_capture;
  const int cols = rig_.board.cols, rows = rig_.board.rows;
  auto image_space = [&](bool intrinsic, int camera, const std::string& why) -> DuplicateVerdict {
    std::vector<std::vector<RigObservation>> taken;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      for (const auto& [key, s] : sets_) {
        if (s.intrinsic != intrinsic || (intrinsic && s.camera != camera)) continue;
        taken.push_back(s.views);
      }
    }
    double rms = 0;
    const int id =
        image_space_duplicate(views, taken, cols, rows, rig_.board.square_mm, a.min_distance_mm, &rms);
    if (id < 0) return {};
    return {DuplicateVerdict::kDuplicate, "near-duplicate of set " + std::to_string(id) + " (corners " +
                                              fixed_decimals(rms, 1) + " px from it; " + why + ")"};
  };
  if (mode.intrinsic) return image_space(true, mode.camera, "compared in the image");

  std::unique_lock<std::mutex> est(estimator_mutex_, std::try_to_lock);
  if (!est.owns_lock())
    return {DuplicateVerdict::kDeferred, "waiting for the live estimate to check for a near-duplicate"};
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!ops_.empty())
      return {DuplicateVerdict::kDeferred, "waiting for the live estimate to check for a near-duplicate"};
  }
  const std::optional<Pose> now = estimator_.locate_board(views);
  if (!now) return image_space(false, -1, "no live estimate yet, compared in the image");
  const Eigen::Vector3d centre(0.5 * (cols - 1) * rig_.board.square_mm,
                               0.5 * (rows - 1) * rig_.board.square_mm, 0);
  const Eigen::Vector3d c_now = *now * centre;
  for (const auto& [id, pose] : estimator_.global_set_poses()) {
    const double mm = (pose * centre - c_now).norm();
    const double deg = rotation_distance_deg(pose.R, now->R);
    if (mm < a.min_distance_mm && deg < a.min_distance_deg) {
      return {DuplicateVerdict::kDuplicate, "near-duplicate of set " + std::to_string(id) + " (" +
                                                fixed_decimals(mm, 1) + " mm, " + fixed_decimals(deg, 1) +
                                                " deg from it)"};
    }
  }
  return {};
}

}  // namespace rigcal
