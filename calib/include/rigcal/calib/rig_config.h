#pragma once
// rig.yaml: the rig file every tool reads (docs/formats.md, "rig.yaml").

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace rigcal {

enum class Side { kFront, kBack };        // front sees the print directly, back through the glass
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
  int width = 0;       // image_size: [w, h]
  int height = 0;
  std::string pixel_format = "Mono8";  // GenICam PixelFormat name: Mono8, Mono12, Mono16, BayerRG8, ...
  double exposure_us = 10000;
  double gain_db = 0;
  int packet_size = 0;       // GigE only; 0 = negotiate automatically
  int packet_delay_ns = 0;   // GigE inter-packet delay (GevSCPD)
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
  std::string line = "Line1";       // hardware mode: the input line
  int timeout_ms = 1000;            // a frame not arrived by then is missing
  double max_spread_ms = 5;         // sets whose timestamps spread wider are rejected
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

// What rigcal-run demands of a result before exiting 0 (otherwise exit 3).
struct QualityConfig {
  double max_rms_px = 1.0;
  int min_global_sets = 3;
  int min_intrinsic_sets = 3;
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
  bool fix_aspect_ratio = false;   // fy = fx in the intrinsics
  bool fix_k3 = false;
  bool fix_tangential = false;     // p1 = p2 = 0
  bool refine_intrinsics = false;  // two-stage only: also refine the intrinsics in the global solve
  RobustLossKind robust_loss = RobustLossKind::kNone;
  double loss_scale_px = 1.0;
  double outlier_sigmas = 5.0;     // residuals beyond this many robust sigmas are outliers; 0: keep all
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
