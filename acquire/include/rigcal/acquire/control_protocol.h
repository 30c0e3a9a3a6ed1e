#pragma once
// The control protocol of rigcal-acquire (docs/protocol.md): parsing and validating request
// lines, building replies and events. Pure functions, no I/O, so that every hostile input can be
// unit-tested without a socket.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

namespace rigcal {

inline constexpr int kProtocolVersion = 1;
inline constexpr std::size_t kMaxRequestLine = 65536;

enum class Command {
  kStatus,
  kCameras,
  kSetFeature,
  kCaptureGlobal,
  kCaptureIntrinsic,
  kListSets,
  kDeleteSet,
  kReload,
  kPreview,
  kWatch,
  kDoctor,
  kAutoCapture,
};
const char* to_string(Command cmd);

enum class Feature { kExposureUs, kGainDb };
const char* to_string(Feature feature);

inline constexpr double kMinExposureUs = 10;
inline constexpr double kMaxExposureUs = 10'000'000;
inline constexpr double kMinGainDb = 0;
inline constexpr double kMaxGainDb = 48;
inline constexpr double kMaxPreviewFps = 30;
inline constexpr int kMinPreviewWidth = 16;
inline constexpr int kMaxPreviewWidth = 4096;
// list_sets pages: a page of 1000 sets of a few cameras is well under a MiB, far from the 16 MiB
// a client may have queued.
inline constexpr int kMaxListSetsLimit = 1000;
// capture_*'s wait for a still board: long enough to put the board down and let go, short enough
// that a forgotten request does not hold the capture worker.
inline constexpr double kMaxWaitStillS = 600;

// One validated request; only the members of its command are meaningful.
struct Request {
  nlohmann::json id;  // echoed in the reply; null when absent
  Command cmd = Command::kStatus;
  std::string camera;  // set_feature, capture_intrinsic
  Feature feature = Feature::kExposureUs;
  double value = 0;                  // set_feature
  bool check_board = true;           // capture_*
  bool force = false;                // capture_*: store it even if the board moves
  double wait_still_s = 0;           // capture_*: wait up to this long for a still board first
  int set_id = 0;                    // delete_set
  int offset = 0;                    // list_sets: sets skipped (in id order)
  int limit = kMaxListSetsLimit;     // list_sets: at most this many
  std::vector<std::string> cameras;  // preview; empty = every camera
  double max_fps = 5;                // preview
  int max_width = 648;               // preview
  bool stop = false;                 // preview, watch
  bool enabled = false;              // auto_capture
  bool intrinsic = false;            // auto_capture: kind intrinsic (camera) rather than global
};

// Either a request or the error reply to send back. Never throws, whatever the bytes.
struct ParsedRequest {
  std::optional<Request> request;
  nlohmann::json error_reply;  // set when request is empty
};

// camera_names: the rig's cameras, so that an unknown name is refused here with the list.
ParsedRequest parse_request(std::string_view line, const std::vector<std::string>& camera_names);

nlohmann::json ok_reply(const nlohmann::json& id, nlohmann::json results = nlohmann::json::object());
nlohmann::json error_reply(const nlohmann::json& id, const std::string& error);

// One protocol line: compact JSON (invalid UTF-8 replaced, never throws) plus '\n'.
std::string to_line(const nlohmann::json& message);

// rigcal-ctl: turns "capture_intrinsic cam2", "set_feature cam1 exposure_us 8000", "delete_set 5",
// "preview cam1 cam2" into a request object. Throws std::invalid_argument with a usage message.
nlohmann::json request_from_args(const std::vector<std::string>& args);

// rigcal-ctl: a reply as readable lines, "member.member: value" (the fallback for scripts is
// --json). Its guidance (G) and auto_capture (A) are printed by guidance_to_text
// (status_text.h), not flattened; rigcal-ctl prints status and cameras with status_text.h.
std::string reply_to_text(const nlohmann::json& reply);

}  // namespace rigcal
