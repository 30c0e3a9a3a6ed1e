#pragma once
// The daemon's operator guidance (docs/protocol.md, "guidance" and "auto_capture"): the live
// uncertainty after every committed set, the rig file's targets, the suggested next board pose
// and the auto-capture state, as plain structs for the panels.

#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "rigcal/acquire/protocol_messages.h"

namespace rigcal::app {

enum class GuidanceState { kWaiting, kSolving, kSolved, kFailed, kRejected };
const char* to_string(GuidanceState state);

// The figures the panels show as they are on the wire: a glass parameter (n, d) with its 1 sigma
// (absent when fixed), the 1 sigma per kind of parameter (absent: no target / not estimated), a
// camera's figures and a point of the history.
using EstimatedParameter = protocol::GuidanceParameter;
using SigmaFigures = protocol::SigmaFigures;
using GuidanceCamera = protocol::GuidanceCamera;
using GuidancePoint = protocol::GuidancePoint;

struct PoseSuggestionView {
  bool intrinsic = false;
  std::string camera;  // intrinsic suggestions
  SigmaFigures predicted;
  bool predicted_enough = false;
  // Per camera that would see the board: its checker area's 4 outer corners, full-resolution px.
  std::map<std::string, std::vector<cv::Point2d>> outline;
};

struct Guidance {
  GuidanceState state = GuidanceState::kWaiting;
  std::string message;
  // kRejected: the sets to look at (the set list marks them) and the cameras concerned;
  // kSolved: the views the solve took out as inconsistent.
  std::vector<int> suspect_sets;
  std::vector<std::string> suspect_cameras;
  std::string rejection;  // kRejected: "rejected: <why>; look at sets 5, 11", as rigcal-ctl says it
  int update = 0;         // the daemon's update these figures come from (0 before the first)
  int global_sets = 0;
  int intrinsic_sets = 0;
  double rms_px = 0;
  double solve_ms = 0;
  std::optional<EstimatedParameter> index;
  std::optional<EstimatedParameter> thickness_mm;
  SigmaFigures targets;
  std::vector<GuidanceCamera> cameras;
  bool has_targets = false;
  bool enough = false;
  std::string limiting;
  std::vector<GuidancePoint> history;  // one per solved update: empty until a first solution
  std::optional<PoseSuggestionView> suggestion;
  std::vector<PoseSuggestionView> intrinsic_suggestions;
};

enum class AutoCaptureKind { kGlobal, kIntrinsic };

struct AutoCaptureStatus {
  bool enabled = false;
  AutoCaptureKind kind = AutoCaptureKind::kGlobal;
  std::string camera;  // intrinsic
  double still_s = 0;
  double still_px = 0;
  double min_distance_mm = 0;
  double min_distance_deg = 0;
  std::string state;  // off, no_board, moving, still, duplicate, captured (shown as the daemon says)
  std::string message;
};

struct AutoCaptureEvent {
  int set = 0;
  AutoCaptureKind kind = AutoCaptureKind::kGlobal;
  std::string camera;
  std::string message;
};

// The panels' view of G and A, read through the protocol's readers (protocol_messages.h): each
// throws std::invalid_argument naming the member (e.g. "guidance.cameras[2].focal_px: expected a
// number, got string") when the JSON is not of the protocol's shape: a wrong type, a negative
// sigma, an unknown state, an outline that is not 4 points. Missing optional members take their
// defaults; null marks what is not estimated or has no target.
Guidance parse_guidance(const nlohmann::json& g);
AutoCaptureStatus parse_auto_capture(const nlohmann::json& a);
AutoCaptureEvent parse_auto_capture_event(const nlohmann::json& event);

// Every figure is a solution's (before the first one the daemon sends zeros). A rejected
// solution's are not: they are never shown.
inline bool has_figures(const Guidance& g) {
  return !g.history.empty() && g.state != GuidanceState::kRejected;
}

// Is this set one the guidance names as suspect (rejected: to look at; solved: taken out)?
bool is_suspect(const Guidance& g, int set_id);

// What to show when `incoming` arrives while `current` is shown. Status replies and events can
// cross: an older update's G is dropped, and within one update (published first without, then
// with the suggestions) the suggestions already shown are kept.
Guidance newer_guidance(const Guidance& current, Guidance incoming);

// The suggestion to draw on the tiles: in intrinsic mode the one for `intrinsic_camera`, else the
// global one; nullptr when there is none.
const PoseSuggestionView* shown_suggestion(const Guidance& g, bool intrinsic_mode,
                                           const std::string& intrinsic_camera);

// Is `sigma` within `target`? No target: met.
inline bool within(double sigma, const std::optional<double>& target) { return !target || sigma <= *target; }

}  // namespace rigcal::app
