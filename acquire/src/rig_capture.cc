#include "rigcal/acquire/rig_capture.h"

#include <algorithm>
#include <chrono>
#include <sstream>

namespace rigcal {

const char* to_string(RejectCause cause) {
  switch (cause) {
    case RejectCause::kNone:
      return "none";
    case RejectCause::kMissing:
      return "missing";
    case RejectCause::kBadStatus:
      return "bad_status";
    case RejectCause::kSpread:
      return "spread";
    case RejectCause::kDisconnected:
      return "disconnected";
    case RejectCause::kTriggerFailed:
      return "trigger_failed";
  }
  return "unknown";
}

namespace {

void add_problem(CapturedSet& set, const std::string& camera, RejectCause cause, const std::string& message) {
  set.problems.push_back(CameraProblem{camera, cause, message});
  if (!set.reason.empty()) set.reason += "; ";
  set.reason += camera.empty() ? message : "camera " + camera + ": " + message;
}

// 7.2, 5, 0.35: what a person reads in a message (std::to_string gives 7.200000).
std::string short_number(double v) {
  std::ostringstream os;
  os.precision(3);
  os << v;
  return os.str();
}

// For a GigE camera whose frame is missing: whether any stream packet came after the trigger.
std::string packets_since(const Camera& cam, std::uint64_t received_before) {
  if (cam.gige_address().empty()) return {};
  const std::uint64_t n = cam.counters().received_packets - received_before;
  if (n == 0) return " (no stream packet arrived from the camera)";
  return " (" + std::to_string(n) + " stream packets arrived, none of them completing a frame)";
}

}  // namespace

RigCapture::RigCapture(RigConfig rig) : rig_(std::move(rig)) {
  for (const CameraConfig& c : rig_.cameras) cameras_.push_back(make_camera(c));
  tracks_.resize(cameras_.size());
  published_.resize(cameras_.size());
  for (std::size_t i = 0; i < cameras_.size(); ++i) published_[i].name = cameras_[i]->name();
}

RigCapture::RigCapture(RigConfig rig, std::vector<std::unique_ptr<Camera>> cameras)
    : rig_(std::move(rig)), cameras_(std::move(cameras)) {
  if (cameras_.size() != rig_.cameras.size())
    throw std::invalid_argument("RigCapture: " + std::to_string(cameras_.size()) + " cameras for " +
                                std::to_string(rig_.cameras.size()) + " in the rig file");
  tracks_.resize(cameras_.size());
  published_.resize(cameras_.size());
  for (std::size_t i = 0; i < cameras_.size(); ++i) published_[i].name = cameras_[i]->name();
}

RigCapture::~RigCapture() { close(); }

void RigCapture::open() {
  std::lock_guard<std::mutex> lock(capture_mutex_);
  if (rig_.trigger.mode == TriggerMode::kAction && !action_) action_ = std::make_unique<ActionSender>();
  for (std::size_t i = 0; i < cameras_.size(); ++i) {
    Camera& cam = *cameras_[i];
    if (!cam.is_open()) cam.open();
    cam.configure(rig_.trigger);
    cam.start();
    tracks_[i] = FrameTrack{};
    tracks_[i].generation = cam.generation();
    publish(i);
  }
}

void RigCapture::close() {
  std::lock_guard<std::mutex> lock(capture_mutex_);
  for (std::size_t i = 0; i < cameras_.size(); ++i) {
    cameras_[i]->close();
    publish(i);
  }
}

bool RigCapture::reconnect(std::size_t index) {
  Camera& cam = *cameras_.at(index);
  publish(index);  // the loss, before the attempt holds the camera
  const bool back = cam.reconnect();
  publish(index);
  return back;
}

void RigCapture::publish(std::size_t index) {
  const Camera& cam = *cameras_[index];
  CameraStatus s{cam.name(), cam.serial(),    cam.is_open(), cam.connected(), cam.counters(),
                 0,          cam.last_error()};
  std::lock_guard<std::mutex> lock(status_mutex_);
  s.resyncs = tracks_[index].resyncs;
  published_[index] = std::move(s);
}

std::vector<CameraStatus> RigCapture::status() const {
  std::lock_guard<std::mutex> lock(status_mutex_);
  return published_;
}

void RigCapture::fire(const std::vector<std::size_t>& targets, TriggerPurpose purpose, CapturedSet& out) {
  const TriggerMode mode = rig_.trigger.mode;
  std::vector<std::string> addresses;
  for (std::size_t i : targets) {
    Camera& cam = *cameras_[i];
    if (mode == TriggerMode::kAction && !cam.is_simulated()) {
      // configure() refused cameras without action features, so this is a GigE camera.
      addresses.push_back(cam.gige_address());
      continue;
    }
    if (mode == TriggerMode::kHardware && !cam.is_simulated()) continue;  // the trigger line fires it
    try {
      cam.trigger(purpose);
    } catch (const std::exception& e) {
      add_problem(out, cam.name(), RejectCause::kTriggerFailed, e.what());
    }
  }
  if (!addresses.empty()) {
    ActionCommand cmd;
    cmd.device_key = rig_.trigger.action_device_key;
    cmd.group_key = rig_.trigger.action_group_key;
    cmd.group_mask = rig_.trigger.action_group_mask;
    try {
      action_->send(cmd, addresses);
    } catch (const std::exception& e) {
      add_problem(out, "", RejectCause::kTriggerFailed, e.what());
    }
  }
}

CapturedSet RigCapture::capture(const std::string& only_camera, TriggerPurpose purpose) {
  std::lock_guard<std::mutex> lock(capture_mutex_);
  CapturedSet out;
  out.trigger_seq = ++trigger_seq_;
  std::vector<std::size_t> targets;
  if (only_camera.empty()) {
    for (std::size_t i = 0; i < cameras_.size(); ++i) targets.push_back(i);
  } else {
    out.kind = SetKind::kIntrinsic;
    out.camera = only_camera;
    for (std::size_t i = 0; i < cameras_.size(); ++i)
      if (cameras_[i]->name() == only_camera) targets.push_back(i);
    if (targets.empty()) {
      add_problem(out, only_camera, RejectCause::kMissing, "no such camera in the rig");
      return out;
    }
  }

  // The published status follows every set of its cameras, whichever way the set ends.
  struct Publish {
    RigCapture& rig;
    const std::vector<std::size_t>& targets;
    ~Publish() {
      for (std::size_t i : targets) rig.publish(i);
    }
  } publish_after{*this, targets};

  for (std::size_t i : targets) {
    Camera& cam = *cameras_[i];
    if (!cam.connected())
      add_problem(
          out, cam.name(), RejectCause::kDisconnected,
          "disconnected" + (cam.last_error().empty() ? std::string() : " (" + cam.last_error() + ")"));
  }
  if (!out.problems.empty()) return out;

  for (std::size_t i : targets) {
    out.stale_frames += cameras_[i]->drain();
    if (cameras_[i]->generation() != tracks_[i].generation) {
      // Frame ids restart with the connection; the resync count is the camera's, kept.
      std::lock_guard<std::mutex> status_lock(status_mutex_);
      const std::uint64_t resyncs = tracks_[i].resyncs;
      tracks_[i] = FrameTrack{};
      tracks_[i].generation = cameras_[i]->generation();
      tracks_[i].resyncs = resyncs;
    }
  }

  // GigE packets received until the trigger: a missing frame then says whether the camera sent
  // nothing or its frame was lost on the way.
  std::vector<std::uint64_t> packets_before(cameras_.size());
  for (std::size_t i : targets) packets_before[i] = cameras_[i]->counters().received_packets;

  out.trigger_time_ns = host_time_ns();
  fire(targets, purpose, out);
  if (!out.problems.empty()) return out;

  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(rig_.trigger.timeout_ms);
  for (std::size_t i : targets) begin_trigger(tracks_[i], out.trigger_time_ns);
  for (std::size_t i : targets) {
    Camera& cam = *cameras_[i];
    FrameTrack& track = tracks_[i];
    for (;;) {
      const auto left =
          std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
      std::optional<Frame> f = cam.pop_frame(std::max(left, std::chrono::milliseconds(0)));
      if (!f) {
        if (!cam.connected())
          add_problem(out, cam.name(), RejectCause::kDisconnected, "connection lost waiting for the frame");
        else
          add_problem(out, cam.name(), RejectCause::kMissing,
                      "no frame within " + std::to_string(rig_.trigger.timeout_ms) + " ms of the trigger" +
                          packets_since(cam, packets_before[i]));
        miss_frame(track);
        break;
      }
      if (match_frame(track, *f) == FrameMatch::kEarlierTrigger) {
        ++out.stale_frames;
        continue;
      }
      {
        std::lock_guard<std::mutex> status_lock(status_mutex_);
        accept_frame(track, *f);
      }
      f->camera = cam.name();
      if (f->status != FrameStatus::kSuccess) {
        const std::string status = to_string(f->status);
        const bool lost = f->status == FrameStatus::kTimeout || f->status == FrameStatus::kMissingPackets;
        add_problem(out, cam.name(), RejectCause::kBadStatus,
                    "frame " + std::to_string(f->frame_id) +
                        (lost ? " arrived incomplete (" + status + ": packets lost on the way and not resent)"
                              : " arrived with status " + status));
      }
      out.frames.push_back(std::move(*f));
      break;
    }
  }
  out.received_time_ns = host_time_ns();

  if (!out.frames.empty()) {
    auto [lo, hi] = std::minmax_element(
        out.frames.begin(), out.frames.end(),
        [](const Frame& a, const Frame& b) { return a.system_timestamp_ns < b.system_timestamp_ns; });
    out.spread_ms = (hi->system_timestamp_ns - lo->system_timestamp_ns) / 1e6;
  }
  if (out.spread_ms > rig_.trigger.max_spread_ms)
    add_problem(out, "", RejectCause::kSpread,
                "frames spread over " + short_number(out.spread_ms) + " ms (trigger.max_spread_ms " +
                    short_number(rig_.trigger.max_spread_ms) + ")");
  out.complete = out.problems.empty() && out.frames.size() == targets.size();
  return out;
}

}  // namespace rigcal
