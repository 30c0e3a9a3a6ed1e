#pragma once
// Which trigger a delivered frame belongs to. A camera spends one frame id per trigger it acts on,
// but not always: a trigger ignored while the camera is busy or a lost action packet (sent
// without ack or retry) spends none, while a frame lost in transport spends one we never see.
// After a missed frame the id alone therefore cannot tell a late frame of the missed trigger from
// the frame of the current one; the camera's own timestamp can: mapped onto the host clock through
// the last matched frame, it says which of the two triggers exposed the frame. So no camera's
// frames are discarded forever, whatever it did with a trigger.

#include <cstdint>
#include <optional>

#include "rigcal/acquire/camera.h"

namespace rigcal {

struct FrameTrack {
  std::uint64_t generation = 0;                   // Camera::generation() the ids below belong to
  std::optional<std::uint64_t> expected_id;       // next id if the camera spent one per trigger
  std::uint64_t unconfirmed = 0;                  // triggers missed since the last matched frame
  std::int64_t trigger_ns = 0;                    // host time of the trigger being waited for
  std::int64_t previous_trigger_ns = 0;           // and of the one before
  std::optional<std::int64_t> trigger_offset_ns;  // host trigger time - device timestamp, last match
  std::uint64_t resyncs = 0;                      // matched frames whose id was below the expected one
};

enum class FrameMatch {
  kThisTrigger,
  kEarlierTrigger,  // stale: discard and keep waiting
};

// A new trigger fired at host time trigger_ns.
void begin_trigger(FrameTrack& track, std::int64_t trigger_ns);
// Which trigger the delivered frame answers; does not change the track.
FrameMatch match_frame(const FrameTrack& track, const Frame& frame);
// The frame was taken as the current trigger's: ids continue from it (a resync when it is below
// the expected id, i.e. the camera spent no id on a missed trigger).
void accept_frame(FrameTrack& track, const Frame& frame);
// No frame came for the current trigger: the camera may or may not have spent an id on it.
void miss_frame(FrameTrack& track);

}  // namespace rigcal
