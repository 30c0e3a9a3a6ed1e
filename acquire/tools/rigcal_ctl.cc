// rigcal-ctl: sends one request to rigcal-acquire and prints the reply (docs/protocol.md);
// list_sets without OFFSET fetches every page and prints them as one reply.
// Exit 0 on ok, 1 on an error reply, 2 when the daemon cannot be reached or the command is wrong.

#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "rigcal/acquire/control_protocol.h"
#include "rigcal/acquire/protocol_messages.h"
#include "rigcal/acquire/status_text.h"
#include "rigcal/calib/formats/rig_config.h"
#include "rigcal/version.h"

namespace {

int unreachable(const std::string& socket, const std::string& why) {
  std::cerr << "rigcal-ctl: cannot reach rigcal-acquire at " << socket << ": " << why << "\n";
  return 2;
}

// One request on an open connection: its reply (lines that are events or replies to other ids,
// as a subscribed connection carries, are skipped), or the reason there is none in *why.
std::optional<nlohmann::json> request_reply(int fd, const nlohmann::json& request, std::string& buffer,
                                            std::chrono::steady_clock::time_point deadline, double timeout_s,
                                            std::string* why) {
  const std::string line = rigcal::to_line(request);
  for (std::size_t sent = 0; sent < line.size();) {
    const ssize_t n = ::send(fd, line.data() + sent, line.size() - sent, MSG_NOSIGNAL);
    if (n <= 0) {
      *why = std::strerror(errno);
      return std::nullopt;
    }
    sent += static_cast<std::size_t>(n);
  }
  for (;;) {
    std::size_t nl;
    while ((nl = buffer.find('\n')) != std::string::npos) {
      const std::string reply_line = buffer.substr(0, nl);
      buffer.erase(0, nl + 1);
      nlohmann::json reply = nlohmann::json::parse(reply_line, nullptr, false);
      if (reply.is_discarded() || !reply.is_object() || reply.contains("event")) continue;
      if (reply.value("id", nlohmann::json()) != request["id"] && !reply["id"].is_null()) continue;
      return reply;
    }
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) {
      *why = "no reply within " + std::to_string(timeout_s) + " s";
      return std::nullopt;
    }
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, static_cast<int>(left.count())) <= 0) continue;
    char chunk[65536];
    const ssize_t n = ::recv(fd, chunk, sizeof(chunk), 0);
    if (n <= 0) {
      *why = "the daemon closed the connection without replying";
      return std::nullopt;
    }
    buffer.append(chunk, static_cast<std::size_t>(n));
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"rigcal-ctl: one request to rigcal-acquire, the reply on stdout"};
  app.set_version_flag("--version", std::string("rigcal-ctl ") + rigcal::kVersion);
  std::string config, socket_path;
  bool raw_json = false;
  double timeout_s = 60;
  std::vector<std::string> words;
  auto* config_opt = app.add_option("--config", config, "rig.yaml (its daemon.socket is used)");
  app.add_option("--socket", socket_path, "control socket path")->excludes(config_opt);
  app.add_flag("--json", raw_json, "print the reply as pretty JSON");
  bool no_board_check = false;
  app.add_flag("--no-board-check", no_board_check,
               "capture_*: store the set even if a camera misses the board");
  bool force = false;
  app.add_flag("--force", force, "capture_*: store the set even if the board moves (quality.max_motion_px)");
  double wait_still_s = 0;
  app.add_option("--wait-still", wait_still_s,
                 "capture_*: wait up to SECONDS for the board to be still, then capture")
      ->check(CLI::PositiveNumber);
  std::string intrinsic_camera;
  app.add_option("--intrinsic", intrinsic_camera,
                 "auto-capture: of intrinsic sets of this camera (default: global sets)");
  app.add_option("--timeout", timeout_s, "seconds to wait for the reply")->check(CLI::PositiveNumber);
  app.add_option(
         "command", words,
         "COMMAND [ARGS]: status, cameras, list_sets [OFFSET [LIMIT]] (without OFFSET: every set, all "
         "pages as one reply), reload, capture_global, capture_intrinsic CAMERA (both take --force and "
         "--wait-still SECONDS), "
         "set_feature CAMERA FEATURE VALUE, delete_set ID, doctor, auto-capture on|off [--intrinsic CAMERA]. "
         "status prints the daemon and its session in one line, the problems (a camera disconnected or "
         "losing frames, a rejected live guidance), one row per camera (connected, fps, exposure, gain, "
         "frames completed, missing and incomplete, last error), the sets, then the live guidance: per "
         "camera the 1 sigma of position, orientation, focal length and principal point against the rig "
         "file's targets (value / target), enough or what limits, and the next suggested pose's predicted "
         "sigma. cameras prints one row per camera (side, backend, serial, image size, pixel format, "
         "device)")
      ->required();
  app.allow_extras(false);
  app.prefix_command(false);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }

  if (no_board_check) words.push_back("--no-board-check");
  if (force) words.push_back("--force");
  if (wait_still_s > 0) {
    words.push_back("--wait-still");
    words.push_back(std::to_string(wait_still_s));
    timeout_s += wait_still_s;  // the reply comes after the wait
  }
  if (!intrinsic_camera.empty()) {
    words.push_back("--intrinsic");
    words.push_back(intrinsic_camera);
  }
  nlohmann::json request;
  try {
    request = rigcal::request_from_args(words);
  } catch (const std::invalid_argument& e) {
    std::cerr << "rigcal-ctl: " << e.what() << "\n";
    return 2;
  }
  if (socket_path.empty()) {
    if (config.empty()) {
      std::cerr << "rigcal-ctl: give --config rig.yaml or --socket PATH\n";
      return 2;
    }
    try {
      socket_path = rigcal::load_rig_config(config).daemon.socket;
    } catch (const std::exception& e) {
      std::cerr << "rigcal-ctl: " << e.what() << "\n";
      return 2;
    }
  }

  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  if (socket_path.size() >= sizeof(addr.sun_path)) return unreachable(socket_path, "path too long");
  std::memcpy(addr.sun_path, socket_path.c_str(), socket_path.size() + 1);
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0 || ::connect(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) != 0) {
    return unreachable(socket_path, std::strerror(errno));
  }
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                             std::chrono::duration<double>(timeout_s));
  std::string buffer;
  std::string why;
  std::optional<nlohmann::json> reply = request_reply(fd, request, buffer, deadline, timeout_s, &why);
  if (!reply) return unreachable(socket_path, why);
  // list_sets without OFFSET: every page, fetched back to back on this connection, as one reply
  // (a set stored or deleted meanwhile may be missed).
  if (request["cmd"] == "list_sets" && !request.contains("offset")) {
    while (reply->value("ok", false) && (*reply)["sets"].is_array() && !(*reply)["sets"].empty() &&
           (*reply)["sets"].size() < reply->value("total", std::size_t{0})) {
      nlohmann::json next = request;
      next["id"] = request["id"].get<int>() + 1;
      next["offset"] = (*reply)["sets"].size();
      std::optional<nlohmann::json> page = request_reply(fd, next, buffer, deadline, timeout_s, &why);
      if (!page) return unreachable(socket_path, why);
      if (!page->value("ok", false)) {
        reply = std::move(page);
        break;
      }
      if ((*page)["sets"].empty()) break;
      for (auto& set : (*page)["sets"]) (*reply)["sets"].push_back(std::move(set));
      (*reply)["total"] = (*page)["total"];
      (*reply)["next_set_id"] = (*page)["next_set_id"];
      request = std::move(next);
    }
  }
  ::close(fd);
  const bool ok = reply->value("ok", false);
  if (raw_json) {
    std::cout << reply->dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
  } else if (ok &&
             (request["cmd"] == "doctor" || request["cmd"] == "status" || request["cmd"] == "cameras")) {
    try {
      if (request["cmd"] == "doctor") {
        // The report as rigcal-doctor prints it: one line per check.
        const rigcal::protocol::DoctorReply report =
            rigcal::protocol::read_doctor_reply(*reply, "doctor reply");
        for (const auto& c : report.checks) std::cout << c.line << "\n";
        std::cout << report.errors << " errors, " << report.warnings << " warnings\n";
      } else if (request["cmd"] == "status") {
        std::cout << rigcal::status_to_text(rigcal::protocol::read_status(*reply, "status reply"));
      } else {
        std::cout << rigcal::cameras_to_text(rigcal::protocol::read_cameras(*reply, "cameras reply"));
      }
    } catch (const std::invalid_argument& e) {
      std::cerr << "rigcal-ctl: " << e.what() << " (--json prints the reply as it came)\n";
      return 1;
    }
  } else {
    (ok ? std::cout : std::cerr) << rigcal::reply_to_text(*reply);
  }
  return ok ? 0 : 1;
}
