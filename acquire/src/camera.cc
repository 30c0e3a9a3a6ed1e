#include "rigcal/acquire/camera.h"

#include <time.h>

#include "rigcal/acquire/aravis_camera.h"
#include "rigcal/acquire/fake_camera.h"

namespace rigcal {

const char* to_string(FrameStatus status) {
  switch (status) {
    case FrameStatus::kSuccess:
      return "success";
    case FrameStatus::kCleared:
      return "cleared";
    case FrameStatus::kTimeout:
      return "timeout";
    case FrameStatus::kMissingPackets:
      return "missing_packets";
    case FrameStatus::kWrongPacketId:
      return "wrong_packet_id";
    case FrameStatus::kSizeMismatch:
      return "size_mismatch";
    case FrameStatus::kFilling:
      return "filling";
    case FrameStatus::kAborted:
      return "aborted";
    case FrameStatus::kUnsupportedFormat:
      return "unsupported_format";
    case FrameStatus::kUnknown:
      break;
  }
  return "unknown";
}

std::unique_ptr<Camera> make_camera(const CameraConfig& config) {
  if (config.backend == Backend::kFake) return std::make_unique<FakeCamera>(config);
  return std::make_unique<AravisCamera>(config);
}

std::int64_t host_time_ns() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000LL + ts.tv_nsec;
}

}  // namespace rigcal
