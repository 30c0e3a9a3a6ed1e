#pragma once
// The session directory (docs/formats.md, "Session directory"): what the daemon writes, the
// simulator renders and rigcal-run reads.
//
//   SESSION/session.yaml          the rig file as used, creation time, rigcal version, host
//   SESSION/sets/NNNNNN/set.yaml  one captured set
//   SESSION/sets/NNNNNN/<camera>.png
//   SESSION/trash/NNNNNN/         deleted sets (kept, never reused)

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "rigcal/calib/formats/rig_config.h"

namespace rigcal {

enum class SetKind { kGlobal, kIntrinsic };
const char* to_string(SetKind kind);

struct FrameRecord {
  std::string camera;
  std::string file;  // relative to the set directory
  std::string serial;
  std::uint64_t frame_id = 0;
  std::int64_t device_timestamp_ns = 0;
  std::int64_t system_timestamp_ns = 0;
  double exposure_us = 0;
  double gain = 0;
  std::string status = "success";  // buffer status as Aravis reports it, lower case
  std::string pixel_format = "Mono8";
  std::string bayer_pattern;  // RGGB/BGGR/GRBG/GBRG for raw Bayer frames, empty otherwise
  // How far the board's corners moved in this camera's preview just before the set was taken
  // (the daemon's motion at capture); absent when not known (older sets, simulated sessions).
  std::optional<double> motion_px;
};

struct SetRecord {
  int id = 0;
  SetKind kind = SetKind::kGlobal;
  std::string camera;  // intrinsic sets: the one camera
  std::vector<FrameRecord> frames;
  double spread_ms = 0;
  std::string created;  // ISO 8601
};

struct SessionInfo {
  RigConfig rig;
  std::string created;  // ISO 8601, UTC
  std::string rigcal_version;
  std::string host;
};

std::string set_dir_name(int id);  // 42 -> "000042"

std::string session_info_to_yaml(const SessionInfo& info);
SessionInfo parse_session_info(const std::string& yaml_text, const std::string& source_name);
SessionInfo load_session_info(const std::string& session_dir);

std::string set_record_to_yaml(const SetRecord& set);
SetRecord parse_set_record(const std::string& yaml_text, const std::string& source_name);
SetRecord load_set_record(const std::string& set_dir);

// Ids of the complete, visible sets in ascending order (temporaries are ignored).
std::vector<int> list_set_ids(const std::string& session_dir);

std::string now_iso8601();
std::string rigcal_version();

}  // namespace rigcal
