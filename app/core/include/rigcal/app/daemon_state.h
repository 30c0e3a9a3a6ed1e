#pragma once
// What the daemon last told us (replies to status, list_sets and doctor, docs/protocol.md), as plain
// structs for the panels.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "rigcal/acquire/protocol_messages.h"

namespace rigcal::app {

struct CameraState {
  std::string name;
  std::string side;  // "front" / "back"
  bool connected = false;
  double fps = 0;
  double exposure_us = 0;
  double gain_db = 0;
  std::uint64_t completed = 0;
  std::uint64_t failed = 0;
  std::uint64_t underruns = 0;
  std::uint64_t missing = 0;
  std::string last_error;
};

struct DaemonStatus {
  bool valid = false;  // a status reply has been parsed
  int protocol = 0;
  std::string rig;
  std::string trigger_mode;
  std::string session;
  int next_set_id = 0;
  int sets = 0;
  bool capturing = false;
  bool rig_complete = false;
  int board_cols = 0;
  int board_rows = 0;
  double square_mm = 0;
  std::vector<CameraState> cameras;
};

struct FrameQuality {
  std::string camera;
  std::string file;
  std::string status;
  bool has_quality = false;  // the daemon may not know (quality: null)
  bool found = false;
  std::string reason;
  int corners = 0;
  int expected = 0;
  std::optional<double> motion_px;  // the board's motion in this camera just before the set
};

struct SetSummary {
  int id = 0;
  std::string kind;    // "global" / "intrinsic"
  std::string camera;  // intrinsic sets
  std::string created;
  double spread_ms = 0;
  std::vector<FrameQuality> frames;
};

// The doctor reply (rigcal-doctor's report, made by the daemon) as the protocol has it.
using DoctorCheck = protocol::DoctorCheck;
using DoctorResult = protocol::DoctorReply;

// Throw std::invalid_argument naming the member (e.g. "list_sets reply.sets[3].id: missing").
DaemonStatus parse_status(const nlohmann::json& reply);
SetSummary parse_set(const nlohmann::json& set);
std::vector<SetSummary> parse_list_sets(const nlohmann::json& reply);
DoctorResult parse_doctor(const nlohmann::json& reply);

}  // namespace rigcal::app
