#pragma once
// What rigcal-ctl prints for status and cameras (docs/daemon.md, "rigcal-ctl status"): the state
// of the daemon for an operator, problems first, then one aligned row per camera; scripts read
// the same replies with --json.

#include <nlohmann/json.hpp>
#include <string>

#include "rigcal/acquire/protocol_messages.h"

namespace rigcal {

// rigcal-ctl status. One line for the daemon and its session; "problems:", each a line (a camera
// disconnected, with its last error; frames or packets a camera lost; a rejected or failed live
// guidance) or "none"; the cameras as a table, the disconnected ones first, then those that lost
// frames, each in the rig's order: connected, fps, exposure, gain, frames completed, missing and
// incomplete, last error; the sets and the board; the live guidance and auto-capture
// (guidance_to_text).
std::string status_to_text(const protocol::Status& status);

// rigcal-ctl cameras: a line with how many are connected, the disconnected ones as problems,
// then one row per camera in the same order as status_to_text: side, connected, backend,
// device, serial, image size, pixel format; the master camera marked.
std::string cameras_to_text(const protocol::Cameras& cameras);

// The live guidance G and auto-capture A of docs/protocol.md as a short table: per camera the
// 1 sigma of position, orientation, focal length and principal point against the targets, the
// sets used, enough or what limits, the suggestion's predicted sigma. Either may be null (not in
// the reply: nothing printed for it); a malformed one prints why.
std::string guidance_to_text(const nlohmann::json& guidance, const nlohmann::json& auto_capture);

}  // namespace rigcal
