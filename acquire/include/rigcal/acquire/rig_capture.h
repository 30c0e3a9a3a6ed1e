#pragma once
// Captures synchronized sets from the cameras of a rig file. A set is one frame per camera from
// the same trigger: frames are matched to the trigger by each camera's frame counter and, where
// the counter cannot tell (a trigger the camera ignored), its device timestamp (frame_sync.h),
// and must have arrived after the trigger; the set is complete only if every camera delivered a
// frame with status success within trigger.timeout_ms and the host arrival timestamps spread no
// wider than trigger.max_spread_ms. Anything else is a rejected set with a reason, never stored.
//
// Triggering (trigger.mode): software — TriggerSoftware on every camera, back to back;
// action — one GigE Vision ACTION_CMD to every GigE camera (fake cameras are triggered directly);
// hardware — frames come from trigger.line (an external generator or a master camera's output);
// capture() only waits (fake cameras are triggered directly, standing in for the generator).

#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "rigcal/acquire/action_command.h"
#include "rigcal/acquire/camera.h"
#include "rigcal/acquire/frame_sync.h"
#include "rigcal/calib/formats/rig_config.h"
#include "rigcal/calib/formats/session.h"

namespace rigcal {

enum class RejectCause {
  kNone,
  kMissing,       // a camera delivered nothing within timeout_ms (dropped or late frame, no trigger)
  kBadStatus,     // a frame arrived incomplete (status not success)
  kSpread,        // timestamps spread wider than max_spread_ms
  kDisconnected,  // a camera is not connected (and reconnecting failed)
  kTriggerFailed  // sending the trigger failed
};
const char* to_string(RejectCause cause);

struct CameraProblem {
  std::string camera;
  RejectCause cause = RejectCause::kNone;
  std::string message;
};

struct CapturedSet {
  bool complete = false;
  std::string reason;  // empty when complete: "camera cam2: no frame within 1000 ms of the trigger; ..."
  std::vector<CameraProblem> problems;  // one per failing camera (or one for the whole set: kSpread)
  SetKind kind = SetKind::kGlobal;
  std::string camera;                 // intrinsic sets: the camera
  std::vector<Frame> frames;          // complete sets: one per camera, in rig order
  std::uint64_t trigger_seq = 0;      // 1, 2, ... per RigCapture
  std::int64_t trigger_time_ns = 0;   // host clock just before triggering
  std::int64_t received_time_ns = 0;  // host clock when the last frame was in
  double spread_ms = 0;               // of the frames that arrived
  int stale_frames = 0;               // frames discarded as belonging to earlier triggers
};

struct CameraStatus {
  std::string name;
  std::string serial;
  bool open = false;
  bool connected = false;
  CameraCounters counters;
  std::uint64_t resyncs = 0;  // frames matched to their trigger against the id sequence (frame_sync.h)
  std::string last_error;
};

class RigCapture {
 public:
  // Cameras made by make_camera() from the rig file.
  explicit RigCapture(RigConfig rig);
  // Injected cameras (tests, benchmarks), in rig order, one per rig camera.
  RigCapture(RigConfig rig, std::vector<std::unique_ptr<Camera>> cameras);
  ~RigCapture();
  RigCapture(const RigCapture&) = delete;
  RigCapture& operator=(const RigCapture&) = delete;

  // Opens, configures and arms every camera. Throws CameraError naming the first that fails
  // (the others stay open: close() or destroy).
  void open();
  void close();

  // A global set (all cameras), or with only_camera an intrinsic set of that camera alone.
  // A disconnected camera is a problem of the set (kDisconnected), never reconnected here: a
  // reconnect takes seconds and must not hold up the sets of the other cameras. Only the cameras
  // of the set are touched. Never throws for camera faults: they are the set's problems. Calls
  // are serialised. Previews (purpose kPreview) are sets that are looked at, never stored.
  CapturedSet capture(const std::string& only_camera = {}, TriggerPurpose purpose = TriggerPurpose::kCapture);

  // Closes and reopens camera index (re-applying its configuration and arming); true when it
  // streams again. Not serialised with capture(): call it from one thread per camera, for a
  // camera no set is being taken of (the daemon only captures cameras it knows connected).
  bool reconnect(std::size_t index);

  const RigConfig& rig() const { return rig_; }
  Camera& camera(std::size_t index) { return *cameras_.at(index); }
  // Thread-safe and never waits on a camera: what the threads working with each camera last
  // published (after open, every set of it and every reconnect attempt).
  std::vector<CameraStatus> status() const;

 private:
  void publish(std::size_t index);
  void fire(const std::vector<std::size_t>& targets, TriggerPurpose purpose, CapturedSet& out);

  RigConfig rig_;
  std::vector<std::unique_ptr<Camera>> cameras_;
  std::vector<FrameTrack> tracks_;
  mutable std::mutex status_mutex_;  // guards published_ and every track's resyncs when read
  std::vector<CameraStatus> published_;
  std::unique_ptr<ActionSender> action_;
  std::mutex capture_mutex_;
  std::uint64_t trigger_seq_ = 0;
};

}  // namespace rigcal
