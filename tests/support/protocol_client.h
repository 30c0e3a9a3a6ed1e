#pragma once
// A raw connection speaking the control protocol's lines (docs/protocol.md), for tests that talk
// to a daemon (in this process or not) as any client would: requests and their replies, events
// of one type, status polled until it says what the test waits for.

#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <functional>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

namespace rigcal::test {

class ProtocolClient {
 public:
  ProtocolClient() = default;
  ~ProtocolClient() { close(); }
  ProtocolClient(const ProtocolClient&) = delete;
  ProtocolClient& operator=(const ProtocolClient&) = delete;

  bool connect(const std::string& path) {
    close();
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::strncpy(addr.sun_path, path.c_str(), sizeof(addr.sun_path) - 1);
    fd_ = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (fd_ < 0) return false;
    if (::connect(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) != 0) {
      close();
      return false;
    }
    return true;
  }
  void close() {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
    buffer_.clear();
  }
  int fd() const { return fd_; }

  // False when the peer is gone.
  bool send_raw(const std::string& bytes) {
    std::size_t sent = 0;
    while (sent < bytes.size()) {
      const ssize_t n = ::send(fd_, bytes.data() + sent, bytes.size() - sent, MSG_NOSIGNAL);
      if (n <= 0) return false;
      sent += static_cast<std::size_t>(n);
    }
    return true;
  }

  // The next line, or nullopt on timeout / closed connection (closed() tells which).
  std::optional<std::string> read_line(int timeout_ms) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
    for (;;) {
      const std::size_t nl = buffer_.find('\n');
      if (nl != std::string::npos) {
        std::string line = buffer_.substr(0, nl);
        buffer_.erase(0, nl + 1);
        return line;
      }
      const int left = ms_until(deadline);
      if (left <= 0) return std::nullopt;
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, left) <= 0) continue;
      char chunk[65536];
      const ssize_t n = ::recv(fd_, chunk, sizeof(chunk), 0);
      if (n <= 0) {
        closed_ = true;
        return std::nullopt;
      }
      buffer_.append(chunk, static_cast<std::size_t>(n));
    }
  }
  bool closed() const { return closed_; }

  // The next line that is not an event, parsed.
  std::optional<nlohmann::json> read_reply(int timeout_ms) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
    for (;;) {
      auto line = read_line(std::max(0, ms_until(deadline)));
      if (!line) return std::nullopt;
      nlohmann::json j = nlohmann::json::parse(*line, nullptr, false);
      if (j.is_object() && !j.contains("event")) return j;
    }
  }

  std::optional<nlohmann::json> request(const nlohmann::json& req, int timeout_ms = 10000) {
    if (!send_raw(req.dump() + "\n")) return std::nullopt;
    return read_reply(timeout_ms);
  }

  // The next event of `type` (skipping every other line), or nullopt on timeout.
  std::optional<nlohmann::json> read_event(const std::string& type, int timeout_ms) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
    for (;;) {
      auto line = read_line(std::max(0, ms_until(deadline)));
      if (!line) return std::nullopt;
      nlohmann::json e = nlohmann::json::parse(*line, nullptr, false);
      if (e.is_object() && e.value("event", "") == type) return e;
    }
  }

  // The events of `type` among the lines that arrive until none has for quiet_ms.
  std::vector<nlohmann::json> events_until_quiet(const std::string& type, int quiet_ms) {
    std::vector<nlohmann::json> out;
    while (auto line = read_line(quiet_ms)) {
      nlohmann::json e = nlohmann::json::parse(*line, nullptr, false);
      if (e.is_object() && e.value("event", "") == type) out.push_back(std::move(e));
    }
    return out;
  }

  // The first status reply that `done` accepts, asking every poll_ms; nullopt after timeout_ms or
  // when a status request goes unanswered.
  std::optional<nlohmann::json> wait_for_status(const std::function<bool(const nlohmann::json&)>& done,
                                                int timeout_ms, int poll_ms = 20) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
    for (;;) {
      auto status = request({{"cmd", "status"}});
      if (!status) return std::nullopt;
      if (done(*status)) return status;
      if (ms_until(deadline) <= 0) return std::nullopt;
      std::this_thread::sleep_for(std::chrono::milliseconds(poll_ms));
    }
  }

 private:
  static int ms_until(std::chrono::steady_clock::time_point deadline) {
    return static_cast<int>(
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now())
            .count());
  }

  int fd_ = -1;
  std::string buffer_;
  bool closed_ = false;
};

}  // namespace rigcal::test
