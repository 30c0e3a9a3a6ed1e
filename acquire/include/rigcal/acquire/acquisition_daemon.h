#pragma once
// rigcal-acquire's core: owns the rig's cameras (RigCapture) and the session (SessionStore),
// serves the control protocol (docs/protocol.md) on a ControlServer, keeps previews and board
// detections flowing, reconnects lost cameras and reports them.
//
// Threads: the server loop (run(), answers quick commands inline from published state, never
// waiting on a camera), one capture worker (one set at a time, so that status and previews go on
// while a set is taken), the preview pump (previews of the connected cameras), the reconnect
// worker (lost cameras, outside rig_mutex_), the preview detector (the latest frame of each
// camera; it also feeds auto-capture), the board check's pool (the frames of a captured set) and
// the live guidance's worker (live_guidance.h: the live estimate after every committed set).
// Every use of a connected camera holds rig_mutex_; the pump yields to a waiting capture.

#include <oneapi/tbb/task_arena.h>

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "rigcal/acquire/auto_capture.h"
#include "rigcal/acquire/board_motion.h"
#include "rigcal/acquire/control_protocol.h"
#include "rigcal/acquire/control_server.h"
#include "rigcal/acquire/loop_progress.h"
#include "rigcal/acquire/protocol_messages.h"
#include "rigcal/acquire/rig_capture.h"
#include "rigcal/acquire/session_store.h"
#include "rigcal/acquire/set_index.h"
#include "rigcal/calib/detect/board_detector.h"
#include "rigcal/calib/formats/rig_config.h"
#include "rigcal/calib/guidance/live_estimate.h"

namespace rigcal {

class LiveGuidance;

// Start-up failure with the message to print and the exit status: 2 for a bad rig file (as every
// rigcal tool, docs/formats.md; systemd does not restart on it), 1 for anything else.
class DaemonError : public std::runtime_error {
 public:
  explicit DaemonError(const std::string& what, int exit_status = 1)
      : std::runtime_error(what), exit_status_(exit_status) {}
  int exit_status() const { return exit_status_; }

 private:
  int exit_status_;
};

struct DaemonOptions {
  std::string config_path;
  std::string session_dir;                 // empty: a new directory under storage.root
  std::string socket_path;                 // empty: daemon.socket of the rig file
  double detect_hz = 2;                    // board detection per camera when nobody needs more
  double auto_capture_detect_hz = 5;       // at least this while auto-capture is on
  int guidance_global_candidates = 64;     // candidate poses of a global suggestion
  int guidance_intrinsic_candidates = 32;  // of each camera's intrinsic suggestion
  double reconnect_period_s = 2;           // between attempts to reach a lost camera
  double idle_timeout_s = 60;              // a client without a complete request this long is closed
  std::function<void()> before_request;    // test hook: runs on the control loop before each request
  std::function<void(LiveUncertainty&)> review_estimate;  // test hook: LiveGuidanceOptions::review
};

// The board detector's view of one full-resolution frame.
struct Sighting {
  BoardDetection detection;
  std::uint64_t seq = 0;  // the preview frame it was computed on (0: a captured set's frame)
};

// "Aravis sees: Aravis-Fake-X (serial X, model M, 127.0.0.2), ..." (or that it sees nothing).
std::string describe_aravis_devices();

// 8-bit grey shrunk by area averaging to at most max_width pixels wide (never enlarged);
// scale receives full pixels per shrunk pixel.
cv::Mat shrink_to_gray8(const Frame& frame, int max_width, double* scale);

// The quality object of the protocol for one sighting.
protocol::FrameQuality sighting_quality(const Sighting& sighting, int expected);

class AcquisitionDaemon {
 public:
  // Loads the rig file, opens every camera (injected ones, for tests and benchmarks, replace
  // make_camera), opens or creates the session and binds the socket. Throws DaemonError.
  explicit AcquisitionDaemon(DaemonOptions options, std::vector<std::unique_ptr<Camera>> cameras = {});
  ~AcquisitionDaemon();
  AcquisitionDaemon(const AcquisitionDaemon&) = delete;
  AcquisitionDaemon& operator=(const AcquisitionDaemon&) = delete;

  const std::string& session_dir() const { return store_->dir(); }
  const std::string& socket_path() const { return server_->path(); }
  // Rounds of the periodic threads, for the service watchdog (service_notify.h).
  const DaemonProgress& progress() const { return progress_; }

  // Serves until request_stop(); a capture in flight is finished and answered first.
  void run();
  void request_stop();    // thread-safe (a signal-watching thread calls it)
  void request_reload();  // thread-safe: exposure/gain from the rig file, as the reload command

  // reload: the reply body.
  nlohmann::json reload();

  // Updates of the live guidance so far (tests and benchmarks wait on it).
  std::uint64_t guidance_updates() const;

 private:
  struct CameraState {
    std::string name;
    bool connected = false;
    std::string last_error;
    std::int64_t lost_at_ns = 0;
    std::int64_t last_reconnect_try_ns = 0;
    double exposure_us = 0;  // wanted values, re-applied after a reconnect
    double gain_db = 0;
    std::uint64_t seq = 0;
    std::uint64_t missing = 0;
    std::deque<std::int64_t> arrivals;  // host ns of recent frames, for fps
    std::int64_t last_frame_ns = 0;
    std::int64_t last_detect_ns = 0;
    std::optional<Sighting> sighting;
  };
  struct Subscription {
    bool preview = false;
    bool events = false;
    std::set<std::string> cameras;  // empty: all
    double max_fps = 5;
    int max_width = 648;
    std::map<std::string, std::int64_t> last_sent_ns;
  };
  struct CaptureJob {
    ClientId client = 0;
    Request request;
    bool automatic = false;  // fired by auto-capture: announced, no client to reply to
    double still_s = 0;
  };

  void on_line(ClientId client, std::string_view line);
  void on_disconnect(ClientId client);
  nlohmann::json handle(ClientId client, const Request& req);  // quick commands
  protocol::Status status_reply();
  protocol::Cameras cameras_reply();
  protocol::ListSetsPage list_sets_reply(int offset, int limit);
  nlohmann::json set_feature(const Request& req);
  nlohmann::json delete_set(const Request& req);
  nlohmann::json doctor(const Request& req);  // daemon_doctor.cc

  // A capture's stages: check the request, trigger and collect, check the board, write the set,
  // feed the live guidance; capture() replies and announces.
  struct BoardCheck {
    std::vector<Sighting> sightings;  // one per frame of the set
    nlohmann::json frame_quality;     // the protocol's quality object per camera
    std::vector<std::string> blind;   // "camera X does not see the whole board: why", per camera
  };
  struct CommittedSet {
    int id = 0;
    SetRecord record;
    protocol::SetInfo entry;  // the set as list_sets shows it
    std::size_t sets = 0;     // visible sets after it
    std::string not_durable;  // why the set may not survive a power cut (empty: it will)
  };
  struct CommitFailed : std::runtime_error {
    using std::runtime_error::runtime_error;
  };
  void capture_worker();
  nlohmann::json capture(const Request& req);
  std::optional<std::string> refuse_disconnected(const Request& req) const;
  CapturedSet trigger_and_collect(const Request& req);
  std::string incomplete_set_error(const CapturedSet& set);
  BoardCheck check_board(const CapturedSet& set, bool global);
  CommittedSet write_set(const CapturedSet& set, const nlohmann::json& frame_quality,
                         const std::map<std::string, double>& motion_px);
  // Motion at capture (board_motion.h): the set's cameras, what their previews say now, the wait
  // for a still board (why it ended without one), the refusal of a moving board.
  std::vector<std::size_t> set_cameras(const Request& req) const;
  std::vector<CameraMotion> motion_now(const std::vector<std::size_t>& cameras) const;
  std::optional<std::string> wait_still(const Request& req, const std::vector<std::size_t>& cameras);
  std::optional<std::string> refuse_moving(const std::vector<std::size_t>& cameras,
                                           const std::vector<CameraMotion>& motion) const;
  double detect_hz() const;
  void feed_guidance(int id, const Request& req, const CapturedSet& set,
                     const std::vector<Sighting>& sightings);
  void pump();
  void detect_worker();
  void pump_camera(std::size_t index, std::int64_t now_ns);
  void reconnect_worker();
  void reconnect_camera(std::size_t index);
  void note_connection(std::size_t index, bool connected, const std::string& reason);
  void publish_preview(std::size_t index, const Frame& frame, const std::optional<Sighting>& sighting);
  void broadcast_event(const nlohmann::json& event);
  Sighting detect(const Frame& frame, bool global) const;
  void apply_feature(std::size_t index, Feature feature, double value, double* read_back);
  void record_quality(int id, const nlohmann::json& frames);
  void load_sets();
  protocol::AutoCaptureState auto_capture_state() const;
  void on_sighting(std::size_t index, std::int64_t time_ns, const Sighting& sighting);
  void announce_auto_capture(const CaptureJob& job, const nlohmann::json& reply);

  DaemonOptions options_;
  RigConfig rig_;
  std::vector<std::string> names_;
  std::unique_ptr<RigCapture> capture_;
  std::unique_ptr<SessionStore> store_;
  std::unique_ptr<ControlServer> server_;
  // The board check of a set's frames, one task a frame, on the capture thread and TBB's workers:
  // at most one thread a camera, and no more than the cores (TBB's default worker count). TBB's workers live
  // as long as the process, unlike a thread started per frame (std::async): OpenCV keeps the thread-local
  // data of every thread that ran one of its parallel loops (~0.8 kB) after the thread has ended, a leak of 3
  // kB a set of four cameras. And not cv::parallel_for_: OpenCV runs a parallel loop started while another
  // one runs anywhere in the process (the preview detector's) serially, one frame after the other.
  oneapi::tbb::task_arena board_checks_;

  std::mutex rig_mutex_;                  // every use of the cameras
  std::atomic<int> captures_waiting_{0};  // the pump yields while > 0
  mutable std::mutex state_mutex_;        // cameras_, sets_
  std::vector<CameraState> cameras_;
  SetIndex sets_;  // what list_sets shows, with each frame's board check

  // The live guidance (its own worker thread) and auto-capture (fed by the preview detector).
  std::unique_ptr<LiveGuidance> guidance_;
  std::unique_ptr<AutoCapture> auto_;
  std::unique_ptr<BoardMotion> motion_;     // fed by the preview detector, for every camera
  std::atomic<bool> waiting_still_{false};  // a capture waits for a still board: detect faster

  std::mutex subs_mutex_;
  std::map<ClientId, Subscription> subs_;

  std::mutex job_mutex_;
  std::condition_variable job_cv_;
  std::optional<CaptureJob> job_;
  int capturing_set_ = 0;  // next id when the job started (for the busy message)
  bool job_running_ = false;

  std::mutex pump_mutex_;
  std::condition_variable pump_cv_;
  std::atomic<bool> stopping_{false};
  std::atomic<bool> reload_requested_{false};
  DaemonProgress progress_;
  std::thread capture_thread_;
  std::thread pump_thread_;
  std::thread reconnect_thread_;

  // Detection is slow (tens to hundreds of ms): its own thread, the latest frame per camera.
  struct DetectSlot {
    std::optional<Frame> frame;
    std::uint64_t seq = 0;
    bool busy = false;
  };
  std::mutex detect_mutex_;
  std::condition_variable detect_cv_;
  std::vector<DetectSlot> detect_slots_;
  std::thread detect_thread_;
};

// Blocks SIGTERM, SIGINT and SIGHUP in every thread (call before creating any), then serves
// until SIGTERM/SIGINT (stop after the set in flight) with SIGHUP reloading exposure/gain.
void block_daemon_signals();
void run_with_signals(AcquisitionDaemon& daemon);

}  // namespace rigcal
