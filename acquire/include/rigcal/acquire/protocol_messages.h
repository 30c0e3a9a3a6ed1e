#pragma once
// The replies and events of the control protocol (docs/protocol.md) as plain structs, with
// to_json / from_json found by nlohmann's ADL: the daemon builds its messages from them,
// rigcal-ctl and the GUI read them through them. Members are named as on the wire; their types
// are the wire's (a double stays a double: 8000.0, a count an integer), so that a message built
// from a struct is byte for byte what the protocol documents.
//
// from_json throws std::invalid_argument naming the member ("status.cameras[2].fps: expected a
// number, got string"). Missing members take their defaults, as a newer daemon may add members
// and an older one lack some; a member of the wrong type is an error. The read_* functions do
// the same with the member's place given (a message inside another).
//
// The live guidance G (status.guidance, the guidance event) is written by the daemon's
// LiveGuidance and read by the GUI (app/core/include/rigcal/app/guidance.h) through Guidance.

#include <array>
#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "rigcal/acquire/doctor_reply.h"

namespace rigcal::protocol {

// ---- the live guidance G -------------------------------------------------------------------

// A glass parameter (n, d) with its 1 sigma: "index", "thickness_mm" (null when fixed).
struct GuidanceParameter {
  double value = 0;
  double sigma = 0;
  std::optional<double> target;  // null: no target
  bool met = true;
};

// One 1 sigma per kind of parameter: the rig file's targets (null: none), a point of the history
// or a suggestion's prediction (the worst camera; null: not estimated).
struct SigmaFigures {
  std::optional<double> position_mm;
  std::optional<double> orientation_deg;
  std::optional<double> index;
  std::optional<double> focal_px;
  std::optional<double> principal_px;
};

struct GuidanceCamera {
  std::string name;
  bool master = false;
  double position_mm = 0;
  double orientation_deg = 0;
  double focal_px = 0;
  double principal_px = 0;
  bool met = true;
};

// One solved update of "history".
struct GuidancePoint {
  int global_sets = 0;
  int intrinsic_sets = 0;
  SigmaFigures sigma;  // the members of the point itself on the wire
};

// A suggestion's "predicted": the figures after adding it, and whether they would be enough.
struct PredictedFigures {
  SigmaFigures sigma;  // the members of "predicted" itself on the wire
  bool enough = false;
};

// X = R X_board + t (mm).
struct BoardPose {
  std::array<std::array<double, 3>, 3> R{};
  std::array<double, 3> t_mm{};
};

struct Suggestion {
  std::string kind = "global";        // "global" / "intrinsic"
  std::optional<std::string> camera;  // intrinsic: the camera (null on the wire otherwise)
  PredictedFigures predicted;
  // Per camera that would see the board: the 4 outer corners of its checker area, full-resolution px.
  std::map<std::string, std::vector<std::array<double, 2>>> outline;
  std::optional<BoardPose> pose;
};

// G.
struct Guidance {
  std::string state = "waiting";  // waiting, solving, solved, failed, rejected
  std::string message;
  // rejected: the sets to look at (ascending) and the cameras concerned; solved: the views the
  // solve took out as inconsistent.
  std::vector<int> suspect_sets;
  std::vector<std::string> suspect_cameras;
  std::uint64_t update = 0;  // 0 before the first
  int global_sets = 0;
  int intrinsic_sets = 0;
  double rms_px = 0;
  double solve_ms = 0;
  std::optional<GuidanceParameter> index;
  std::optional<GuidanceParameter> thickness_mm;
  SigmaFigures targets;
  std::vector<GuidanceCamera> cameras;
  bool has_targets = false;
  bool enough = false;
  std::string limiting;
  std::vector<GuidancePoint> history;
  std::optional<Suggestion> suggestion;
  std::vector<Suggestion> intrinsic_suggestions;
};

// ---- status ---------------------------------------------------------------------------------

struct Counters {
  std::uint64_t completed = 0;
  std::uint64_t failed = 0;
  std::uint64_t underruns = 0;
  std::uint64_t missing = 0;
  std::uint64_t missing_packets = 0;
  std::uint64_t received_packets = 0;
  std::uint64_t overflows = 0;
  std::uint64_t disconnects = 0;
  std::uint64_t resyncs = 0;
};

struct CameraStatus {
  std::string name;
  std::string side;  // "front" / "back"
  bool connected = false;
  double fps = 0;
  double exposure_us = 0;
  double gain_db = 0;
  Counters counters;
  std::string last_error;
};

struct Board {
  int cols = 0;
  int rows = 0;
  double square_mm = 0;
};

// A: the auto-capture state, in status and in the auto_capture reply.
struct AutoCaptureState {
  bool enabled = false;
  std::string kind = "global";        // "global" / "intrinsic"
  std::optional<std::string> camera;  // intrinsic: the camera (null on the wire otherwise)
  double still_s = 0;
  double still_px = 0;
  double min_distance_mm = 0;
  double min_distance_deg = 0;
  std::string state;  // off, no_board, moving, still, duplicate, captured
  std::string message;
};

struct Status {
  int protocol = 0;
  std::string rig;
  std::string trigger_mode;
  std::string session;
  int next_set_id = 0;
  std::uint64_t sets = 0;
  bool capturing = false;
  bool rig_complete = false;
  Board board;
  std::vector<CameraStatus> cameras;
  Guidance guidance;  // G
  AutoCaptureState auto_capture;
};

// ---- other replies --------------------------------------------------------------------------

struct CameraInfo {
  std::string name;
  std::string side;
  std::string backend;
  std::string device;
  std::string serial;
  int width = 0;
  int height = 0;
  std::string pixel_format;
  bool connected = false;
  bool master = false;
};

struct Cameras {
  std::vector<CameraInfo> cameras;
};

// The board check of one frame: "quality" of a set's frame.
struct FrameQuality {
  bool found = false;
  std::string reason;
  std::uint64_t corners = 0;
  int expected = 0;
  double sharpness_px = 0;
  double tilt_deg = 0;
};

// A frame of a set: in list_sets and the capture reply.
struct SetFrame {
  std::string camera;
  std::string file;
  std::string status;
  std::optional<FrameQuality> quality;  // null: not known (sets of an older daemon)
  std::optional<double> motion_px;      // the board's motion just before the set; null: not known
};

// A set as list_sets and the capture reply show it.
struct SetInfo {
  int id = 0;
  std::string kind = "global";  // "global" / "intrinsic"
  std::string camera;           // intrinsic sets; "" otherwise
  std::string created;
  double spread_ms = 0;
  std::vector<SetFrame> frames;
};

// A page of list_sets.
struct ListSetsPage {
  int next_set_id = 0;
  std::uint64_t total = 0;
  int offset = 0;
  std::vector<SetInfo> sets;
};

// The capture_global / capture_intrinsic reply.
struct CaptureResult {
  SetInfo set;
  bool durable = true;
  std::optional<std::string> warning;  // absent unless not durable
};

// The reload reply.
struct ReloadedCamera {
  std::string camera;
  double exposure_us = 0;  // what the camera reports after the change
  double gain_db = 0;
};

struct ReloadResult {
  std::vector<ReloadedCamera> applied;
  std::vector<std::string> not_applied;  // what needs a restart
  std::vector<std::string> errors;
};

struct SetFeatureResult {
  std::string camera;
  std::string feature;  // exposure_us / gain_db
  double value = 0;     // what the camera reports after the change
};

struct DeleteSetResult {
  int set = 0;
  std::string moved_to;  // "trash/NNNNNN"
};

struct PreviewSubscription {
  std::vector<std::string> cameras;
  double max_fps = 0;
  int max_width = 0;
};

// ---- events ---------------------------------------------------------------------------------

struct SetsEvent {
  std::string action;  // added / deleted
  int set = 0;
  std::string kind;
  std::string camera;
  int next_set_id = 0;
  std::uint64_t sets = 0;
};

struct CameraEvent {
  std::string camera;
  bool connected = false;
  std::string reason;
};

struct AutoCaptureEvent {
  int set = 0;
  std::string kind = "global";
  std::optional<std::string> camera;
  std::string message;
};

struct GuidanceEvent {
  Guidance guidance;  // G
};

struct PreviewDetection {
  bool found = false;
  std::string reason;
  std::uint64_t seq = 0;
  std::vector<std::array<double, 2>> corners;   // preview pixels, by corner id
  std::optional<std::array<double, 2>> origin;  // corner id 0
  std::optional<std::array<double, 2>> x_end;   // corner id cols-1
  int expected = 0;
};

struct PreviewEvent {
  std::string camera;
  std::uint64_t seq = 0;
  int width = 0;
  int height = 0;
  double scale = 1;
  std::string format = "mono8";
  std::int64_t timestamp_ns = 0;
  std::string data;  // base64 of width*height bytes
  std::optional<PreviewDetection> detection;
};

// ---- to_json / from_json --------------------------------------------------------------------

// The doctor reply (doctor_reply.h).
void from_json(const nlohmann::json& j, DoctorReply& m);
DoctorReply read_doctor_reply(const nlohmann::json& j, const std::string& where);

void to_json(nlohmann::json& j, const GuidanceParameter& m);
void to_json(nlohmann::json& j, const SigmaFigures& m);
void to_json(nlohmann::json& j, const GuidanceCamera& m);
void to_json(nlohmann::json& j, const GuidancePoint& m);
void to_json(nlohmann::json& j, const PredictedFigures& m);
void to_json(nlohmann::json& j, const BoardPose& m);
void to_json(nlohmann::json& j, const Suggestion& m);
void to_json(nlohmann::json& j, const Guidance& m);
void from_json(const nlohmann::json& j, Guidance& m);
Suggestion read_suggestion(const nlohmann::json& j, const std::string& where);
Guidance read_guidance(const nlohmann::json& j, const std::string& where);
// A rejected G in one line for the operator: "rejected: <message>; look at sets 5, 11" (also
// naming the cameras when the sets do not say it all); empty unless state is "rejected".
std::string rejection_text(const Guidance& g);

void to_json(nlohmann::json& j, const Counters& m);
void from_json(const nlohmann::json& j, Counters& m);
Counters read_counters(const nlohmann::json& j, const std::string& where);

void to_json(nlohmann::json& j, const CameraStatus& m);
void from_json(const nlohmann::json& j, CameraStatus& m);
CameraStatus read_camera_status(const nlohmann::json& j, const std::string& where);

void to_json(nlohmann::json& j, const Board& m);
void from_json(const nlohmann::json& j, Board& m);
Board read_board(const nlohmann::json& j, const std::string& where);

void to_json(nlohmann::json& j, const AutoCaptureState& m);
void from_json(const nlohmann::json& j, AutoCaptureState& m);
AutoCaptureState read_auto_capture_state(const nlohmann::json& j, const std::string& where);

void to_json(nlohmann::json& j, const Status& m);
void from_json(const nlohmann::json& j, Status& m);
Status read_status(const nlohmann::json& j, const std::string& where);

void to_json(nlohmann::json& j, const CameraInfo& m);
void from_json(const nlohmann::json& j, CameraInfo& m);
CameraInfo read_camera_info(const nlohmann::json& j, const std::string& where);

void to_json(nlohmann::json& j, const Cameras& m);
void from_json(const nlohmann::json& j, Cameras& m);
Cameras read_cameras(const nlohmann::json& j, const std::string& where);

void to_json(nlohmann::json& j, const FrameQuality& m);
void from_json(const nlohmann::json& j, FrameQuality& m);
FrameQuality read_frame_quality(const nlohmann::json& j, const std::string& where);

void to_json(nlohmann::json& j, const SetFrame& m);
void to_json(nlohmann::json& j, const SetInfo& m);
void from_json(const nlohmann::json& j, SetInfo& m);
SetInfo read_set_info(const nlohmann::json& j, const std::string& where);

void to_json(nlohmann::json& j, const ListSetsPage& m);
void from_json(const nlohmann::json& j, ListSetsPage& m);
ListSetsPage read_list_sets_page(const nlohmann::json& j, const std::string& where);

void to_json(nlohmann::json& j, const CaptureResult& m);
void from_json(const nlohmann::json& j, CaptureResult& m);
CaptureResult read_capture_result(const nlohmann::json& j, const std::string& where);

void to_json(nlohmann::json& j, const ReloadedCamera& m);
void to_json(nlohmann::json& j, const ReloadResult& m);
void from_json(const nlohmann::json& j, ReloadResult& m);
ReloadResult read_reload_result(const nlohmann::json& j, const std::string& where);

void to_json(nlohmann::json& j, const SetFeatureResult& m);
void from_json(const nlohmann::json& j, SetFeatureResult& m);
SetFeatureResult read_set_feature_result(const nlohmann::json& j, const std::string& where);

void to_json(nlohmann::json& j, const DeleteSetResult& m);
void from_json(const nlohmann::json& j, DeleteSetResult& m);
DeleteSetResult read_delete_set_result(const nlohmann::json& j, const std::string& where);

void to_json(nlohmann::json& j, const PreviewSubscription& m);
void from_json(const nlohmann::json& j, PreviewSubscription& m);
PreviewSubscription read_preview_subscription(const nlohmann::json& j, const std::string& where);

void to_json(nlohmann::json& j, const SetsEvent& m);
void from_json(const nlohmann::json& j, SetsEvent& m);
SetsEvent read_sets_event(const nlohmann::json& j, const std::string& where);

void to_json(nlohmann::json& j, const CameraEvent& m);
void from_json(const nlohmann::json& j, CameraEvent& m);
CameraEvent read_camera_event(const nlohmann::json& j, const std::string& where);

void to_json(nlohmann::json& j, const AutoCaptureEvent& m);
void from_json(const nlohmann::json& j, AutoCaptureEvent& m);
AutoCaptureEvent read_auto_capture_event(const nlohmann::json& j, const std::string& where);

void to_json(nlohmann::json& j, const GuidanceEvent& m);
void from_json(const nlohmann::json& j, GuidanceEvent& m);
GuidanceEvent read_guidance_event(const nlohmann::json& j, const std::string& where);

void to_json(nlohmann::json& j, const PreviewDetection& m);
void from_json(const nlohmann::json& j, PreviewDetection& m);
PreviewDetection read_preview_detection(const nlohmann::json& j, const std::string& where);

void to_json(nlohmann::json& j, const PreviewEvent& m);
void from_json(const nlohmann::json& j, PreviewEvent& m);
PreviewEvent read_preview_event(const nlohmann::json& j, const std::string& where);

}  // namespace rigcal::protocol
