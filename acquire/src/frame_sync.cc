#include "rigcal/acquire/frame_sync.h"

#include <algorithm>

namespace rigcal {

void begin_trigger(FrameTrack& track, std::int64_t trigger_ns) {
  track.previous_trigger_ns = track.trigger_ns;
  track.trigger_ns = trigger_ns;
}

FrameMatch match_frame(const FrameTrack& track, const Frame& frame) {
  if (frame.system_timestamp_ns < track.trigger_ns) return FrameMatch::kEarlierTrigger;
  if (!track.expected_id || frame.frame_id >= *track.expected_id) return FrameMatch::kThisTrigger;
  // Below the expected id. Ids older than every missed trigger's were matched already.
  const std::uint64_t expected = *track.expected_id;
  const std::uint64_t oldest_open = expected - std::min(expected, track.unconfirmed);
  if (frame.frame_id < oldest_open) return FrameMatch::kEarlierTrigger;
  // The id of a missed trigger: its late frame, or this trigger's if the camera spent no id.
  // The device timestamp decides, mapped to the host trigger that would have exposed it, against
  // the midpoint of the two candidate triggers (robust to clock drift and latency jitter below
  // half the trigger interval). Without a device clock, prefer capturing to discarding forever.
  if (!track.trigger_offset_ns || frame.device_timestamp_ns == 0) return FrameMatch::kThisTrigger;
  const std::int64_t exposed_ns = frame.device_timestamp_ns + *track.trigger_offset_ns;
  const std::int64_t midpoint_ns =
      track.previous_trigger_ns + (track.trigger_ns - track.previous_trigger_ns) / 2;
  return exposed_ns < midpoint_ns ? FrameMatch::kEarlierTrigger : FrameMatch::kThisTrigger;
}

void accept_frame(FrameTrack& track, const Frame& frame) {
  if (track.expected_id && frame.frame_id < *track.expected_id) ++track.resyncs;
  track.expected_id = frame.frame_id + 1;
  track.unconfirmed = 0;
  if (frame.device_timestamp_ns != 0) track.trigger_offset_ns = track.trigger_ns - frame.device_timestamp_ns;
}

void miss_frame(FrameTrack& track) {
  // Assume the id was spent, so that a late frame of this trigger is not taken for the next
  // one's; match_frame() corrects that when the camera did not spend it.
  if (track.expected_id) ++*track.expected_id;
  ++track.unconfirmed;
}

}  // namespace rigcal
