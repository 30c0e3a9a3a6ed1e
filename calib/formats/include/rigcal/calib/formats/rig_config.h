#pragma once
// rig.yaml: the rig file every tool reads (docs/formats.md, "rig.yaml").

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace rigcal {

enum class Side { kFront, kBack };  // front sees the print directly, back through the glass
enum class Backend { kAravis, kFake };
enum class TriggerMode { kSoftware, kAction, kHardware };

const char* to_string(Side side);
const char* to_string(Backend backend);
const char* to_string(TriggerMode mode);

// Fault injection and timing of the fake backend (only with backend: fake).
struct FakeCameraOptions {
  double latency_ms = 0;        // trigger to frame delivered
  double jitter_ms = 0;         // uniform +- jitter on that latency
  double drop_probability = 0;  // a triggered frame never arrives
  int disconnect_after = -1;    // lose the camera after this many frames (-1: never)
  std::uint64_t seed = 1;
};

struct CameraConfig {
  std::string name;    // [a-z0-9_-]+, unique in the rig
  std::string device;  // aravis: serial or device id; fake: session directory or image folder to replay
  Backend backend = Backend::kAravis;
  Side side = Side::kFront;
  int width = 0;  // image_size: [w, h]
  int height = 0;
  std::string pixel_format = "Mono8";  // GenICam PixelFormat name: Mono8, Mono12, Mono16, BayerRG8, ...
  double exposure_us = 10000;
  double gain_db = 0;
  int packet_size = 0;      // GigE only; 0 = negotiate automatically
  int packet_delay_ns = 0;  // GigE inter-packet delay (GevSCPD)
  FakeCameraOptions fake;
};

struct GlassConfig {
  double thickness_mm = 0;        // 0: an opaque board, an ordinary multi-camera rig
  double refractive_index = 1.5;  // starting value when estimated, the value used when not
  bool estimate_index = true;
  bool estimate_thickness = false;
};

struct BoardConfig {
  int cols = 0;  // inner_corners: [cols, rows]; corner (i, j) sits at (i s, j s, 0)
  int rows = 0;
  double square_mm = 0;
  GlassConfig glass;
};

struct TriggerConfig {
  TriggerMode mode = TriggerMode::kSoftware;
  std::string line = "Line1";                    // hardware mode: the input line
  int timeout_ms = 1000;                         // a frame not arrived by then is missing
  double max_spread_ms = 5;                      // sets whose timestamps spread wider are rejected
  std::uint32_t action_device_key = 0x12345678;  // action mode
  std::uint32_t action_group_key = 1;
  std::uint32_t action_group_mask = 1;
};

struct StorageConfig {
  std::string root = "sessions";  // where new session directories are created
  std::string format = "png";
  int png_compression = 1;
};

struct DaemonConfig {
  std::string socket = "/run/rigcal/acquire.sock";
};

// What rigcal-run demands of a result before exiting 0 (otherwise exit 3), and the 1 sigma the
// operator captures towards (docs/guidance.md): 0 means no target for that parameter. The session
// has "enough" sets when every target that is set is met.
struct QualityConfig {
  double max_rms_px = 1.0;
  int min_global_sets = 3;
  int min_intrinsic_sets = 3;
  double target_sigma_mm = 0;            // every non-master camera's position, its largest axis
  double target_sigma_deg = 0;           // every non-master camera's orientation, its largest axis
  double target_sigma_index = 0;         // the glass's refractive index n (when estimated)
  double target_sigma_focal_px = 0;      // every camera's fx and fy (when estimated)
  double target_sigma_principal_px = 0;  // every camera's cx and cy (when estimated)
  // A set taken by hand is refused when a camera's corners moved more than this between its last
  // two preview detections (docs/formats.md, the error budget); 0: no check.
  double max_motion_px = 0.5;
  bool has_targets() const {
    return target_sigma_mm > 0 || target_sigma_deg > 0 || target_sigma_index > 0 ||
           target_sigma_focal_px > 0 || target_sigma_principal_px > 0;
  }
};

// Capture without a button press (docs/guidance.md): a set is taken when every camera concerned
// sees the whole board, the board has been still for still_s (no corner moved more than still_px
// between two detections) and its pose is not a near-duplicate of a set already taken (closer
// than min_distance_mm in position and min_distance_deg in orientation).
struct AutoCaptureConfig {
  bool enabled = false;  // the daemon's starting state; the GUI and rigcal-ctl can toggle it
  double still_s = 1.0;
  double still_px = 1.0;
  double min_distance_mm = 20;
  double min_distance_deg = 5;
};

// How rigcal-run calibrates: the lens model of the intrinsics and the options of the global solve.
enum class RobustLossKind { kNone, kHuber, kCauchy };
const char* to_string(RobustLossKind loss);
// joint: one problem estimates every camera's intrinsics with the rig from all views (global and
// intrinsic sets); two-stage: Zhang per camera on its intrinsic sets, then the global solve with
// them fixed (the paper's method; refine_intrinsics then refines them from the global sets).
enum class CalibrationMethod { kJoint, kTwoStage };
const char* to_string(CalibrationMethod method);

struct CalibrationConfig {
  CalibrationMethod method = CalibrationMethod::kJoint;
  bool fix_aspect_ratio = false;  // fy = fx in the intrinsics
  bool fix_k3 = false;
  bool fix_tangential = false;     // p1 = p2 = 0
  bool refine_intrinsics = false;  // two-stage only: also refine the intrinsics in the global solve
  RobustLossKind robust_loss = RobustLossKind::kNone;
  double loss_scale_px = 1.0;
  double outlier_sigmas = 5.0;  // residuals beyond this many robust sigmas are outliers; 0: keep all
};

struct RigConfig {
  std::string name;
  std::string master;
  std::vector<CameraConfig> cameras;
  BoardConfig board;
  TriggerConfig trigger;
  StorageConfig storage;
  DaemonConfig daemon;
  QualityConfig quality;
  AutoCaptureConfig auto_capture;
  CalibrationConfig calibration;

  // -1 when absent.
  int camera_index(const std::string& camera_name) const;
  int master_index() const { return camera_index(master); }
};

// Parse and validate; every error is a FormatError naming source, line and key.
RigConfig parse_rig_config(const std::string& yaml_text, const std::string& source_name);
RigConfig load_rig_config(const std::string& path);
std::string rig_config_to_yaml(const RigConfig& rig);
void save_rig_config(const std::string& path, const RigConfig& rig);  // atomic

}  // namespace rigcal
