#pragma once
// The operator GUI's state and the actions its panels trigger. One App lives on the UI thread;
// the control client, the set analyser and the calibration job run on their own threads and
// hand results back through the UiQueue, so frame() never waits on any of them.

#include <chrono>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <imgui.h>

#include "preview_textures.h"
#include "rigcal/app/calibration_job.h"
#include "rigcal/app/control_client.h"
#include "rigcal/app/coverage.h"
#include "rigcal/app/daemon_state.h"
#include "rigcal/app/guidance.h"
#include "rigcal/app/preview_feed.h"
#include "rigcal/app/residuals.h"
#include "rigcal/app/set_analyzer.h"
#include "rigcal/calib/formats/rig_config.h"
#include "ui_queue.h"

namespace rigcal::app {

struct AppOptions {
  std::string rig_path;
  std::string socket;       // empty: daemon.socket of the rig file
  double preview_fps = 10;  // per camera, asked of the daemon
  int preview_width = 648;
  double status_period_s = 1.0;
  std::string
      initial_tab;  // "guidance", "sets", "coverage", "calibrate" or "doctor": selected in the first frame
  std::string intrinsic_camera;  // non-empty: start in intrinsic capture mode for this camera of the rig
};

struct CameraView {
  PreviewFeed::Slot slot;  // latest preview frame uploaded to the texture
  bool has_frame = false;
  float exposure_us = 0;  // slider values; synced from status until the operator drags them
  float gain_db = 0;
  bool controls_synced = false;
  std::string feature_message;
  bool feature_error = false;
};

enum class CaptureMode { kGlobal, kIntrinsic };

struct CaptureState {
  CaptureMode mode = CaptureMode::kGlobal;
  int intrinsic_camera = 0;  // index into rig.cameras
  bool in_flight = false;
  int requests = 0;  // captures asked for
  int answered = 0;  // replies received
  int succeeded = 0;
  std::string message;
  bool message_error = false;
  bool forceable = false;  // the last refusal was the board's motion: "capture anyway" is offered
};

// The Doctor tab: the last report the daemon made on request.
struct DoctorState {
  bool in_flight = false;
  bool has_result = false;
  DoctorResult result;
  std::string error;    // why there is no report (not connected, refused, unreadable)
  std::string made_at;  // local time of the reply, HH:MM:SS
};

// The daemon's live guidance (status replies and guidance events).
struct GuidanceView {
  bool received = false;  // a guidance object has been read
  Guidance guidance;
  std::string error;  // why the last one could not be read (the previous one stays shown)
};

// Auto-capture as the daemon reports it, the toggle's request, and the announcements.
struct AutoCaptureView {
  bool known = false;  // the daemon has reported its auto-capture state
  AutoCaptureStatus status;
  bool in_flight = false;
  std::string error;         // the daemon's refusal of the last toggle
  int announcements = 0;     // auto-captures announced since the start
  std::string announcement;  // the last one, with its local time
  std::chrono::steady_clock::time_point announced_at{};
};

struct UiRect {
  ImVec2 min;
  ImVec2 max;
};

class App {
 public:
  App(AppOptions options, RigConfig rig);
  ~App();
  App(const App&) = delete;
  App& operator=(const App&) = delete;

  void start();
  // One UI frame: takes over finished work, draws every panel into the current ImGui frame.
  void frame();

  // Actions (UI thread).
  // The capture path of the button, the space key and --capture-after; force: also of a moving
  // board (the daemon refused the last one for its motion and the operator insists).
  void capture(bool force = false);
  void set_feature(const std::string& camera, const std::string& feature, double value);
  void request_delete(int set_id);
  void calibrate();
  void run_doctor();  // asks the daemon for rigcal-doctor's report (the Doctor tab's button)
  // auto_capture for the capture mode selected (global, or intrinsic of the camera selected).
  void set_auto_capture(bool enabled);

  // State for the panels (UI thread).
  const RigConfig& rig() const { return rig_; }
  const AppOptions& options() const { return options_; }
  const ControlClient& client() const { return *client_; }
  const DaemonStatus& status() const { return status_; }
  const std::vector<SetSummary>& sets() const { return sets_; }
  const std::map<int, SetAnalysis>& analyses() const { return analyses_; }
  int analyses_pending() const { return analyzer_.pending(); }
  const RigCoverage& coverage() const { return coverage_; }
  const CoverageThresholds& thresholds() const { return thresholds_; }
  CameraView& view(const std::string& camera) { return views_[camera]; }
  CaptureState& capture_state() { return capture_; }
  const CaptureState& capture_state() const { return capture_; }
  const DoctorState& doctor() const { return doctor_; }
  const GuidanceView& guidance() const { return guidance_; }
  const AutoCaptureView& auto_capture() const { return auto_capture_; }
  // The suggested pose for the capture mode selected, nullptr when there is none.
  const PoseSuggestionView* suggestion() const;
  const CalibrationJob::Snapshot& calibration() const { return calibration_; }
  const std::optional<ResidualSet>& residuals() const { return residuals_; }
  PreviewTextures& textures() { return textures_; }
  const PreviewFeed& feed() const { return *feed_; }
  double ui_fps() const { return ui_fps_; }
  std::optional<int>& pending_delete() { return pending_delete_; }
  const std::string& delete_message() const { return delete_message_; }
  std::map<std::string, UiRect>& tile_rects() { return tile_rects_; }

  // For --screenshot: every camera has shown a preview frame with a detection.
  bool all_previews_arrived() const;
  bool sets_settled() const;      // no capture in flight, every listed set analysed
  bool guidance_settled() const;  // guidance received and not in the middle of an update

 private:
  void take_over_previews();
  void poll_status();
  void fetch_sets(std::size_t offset, std::shared_ptr<std::vector<SetSummary>> sets);
  void take_over_analyses();
  void take_over_calibration();
  void take_guidance(const nlohmann::json& g);
  void take_auto_capture(const nlohmann::json& a);
  void announce(const AutoCaptureEvent& event);
  void follow_capture_mode();

  AppOptions options_;
  RigConfig rig_;
  UiQueue ui_;
  std::shared_ptr<PreviewFeed> feed_;
  std::unique_ptr<ControlClient> client_;
  SetAnalyzer analyzer_;
  CalibrationJob job_;
  PreviewTextures textures_;

  DaemonStatus status_;
  bool status_in_flight_ = false;
  std::chrono::steady_clock::time_point last_status_{};
  int seen_connects_ = 0;
  std::vector<SetSummary> sets_;
  bool sets_in_flight_ = false;
  bool sets_dirty_ = true;
  std::map<std::string, CameraView> views_;
  CaptureState capture_;
  DoctorState doctor_;
  GuidanceView guidance_;
  AutoCaptureView auto_capture_;
  std::optional<std::pair<CaptureMode, int>> followed_selection_;  // the capture mode of the last frame
  std::optional<int> pending_delete_;
  std::string delete_message_;

  std::uint64_t analyses_generation_ = ~std::uint64_t{0};
  std::map<int, SetAnalysis> analyses_;
  CoverageThresholds thresholds_;
  RigCoverage coverage_;
  CalibrationJob::Snapshot calibration_;
  bool residuals_stale_ = false;
  std::optional<ResidualSet> residuals_;
  std::map<std::string, UiRect> tile_rects_;

  bool tab_applied_ = false;
  std::chrono::steady_clock::time_point fps_window_start_{};
  int fps_window_frames_ = 0;
  double ui_fps_ = 0;
};

}  // namespace rigcal::app
