#include "rigcal/acquire/service_notify.h"

#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <systemd/sd-daemon.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include "rigcal/acquire/control_protocol.h"

namespace rigcal {

namespace {

class Fd {
 public:
  explicit Fd(int fd) : fd_(fd) {}
  ~Fd() {
    if (fd_ >= 0) ::close(fd_);
  }
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  int get() const { return fd_; }

 private:
  int fd_;
};

std::string errno_text(const char* what) { return std::string(what) + ": " + std::strerror(errno); }

}  // namespace

std::string probe_control_socket(const std::string& socket_path, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  const auto left_ms = [&] {
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    return static_cast<int>(std::max<std::int64_t>(left.count(), 0));
  };
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  if (socket_path.size() >= sizeof(addr.sun_path)) return "socket path too long: " + socket_path;
  std::memcpy(addr.sun_path, socket_path.c_str(), socket_path.size() + 1);
  // Non-blocking throughout: a loop that never accepts or never answers must not hang the probe.
  const Fd fd(::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0));
  if (fd.get() < 0) return errno_text("socket");
  if (::connect(fd.get(), reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) != 0) {
    return errno_text("connect");  // EAGAIN: the listen backlog is full, nobody accepts
  }
  const std::string line = to_line(nlohmann::json{{"id", "watchdog"}, {"cmd", "status"}});
  for (std::size_t sent = 0; sent < line.size();) {
    const ssize_t n = ::send(fd.get(), line.data() + sent, line.size() - sent, MSG_NOSIGNAL);
    if (n > 0) {
      sent += static_cast<std::size_t>(n);
      continue;
    }
    // A crowded daemon writes its refusal and closes at once, maybe before the request is out:
    // the reply is then already waiting to be read.
    if (n < 0 && (errno == EPIPE || errno == ECONNRESET)) break;
    if (n < 0 && errno != EAGAIN && errno != EINTR) return errno_text("send");
    pollfd p{fd.get(), POLLOUT, 0};
    if (::poll(&p, 1, left_ms()) == 0)
      return "request not taken within " + std::to_string(timeout.count()) + " ms";
  }
  std::string buffer;
  for (;;) {
    pollfd p{fd.get(), POLLIN, 0};
    const int ready = ::poll(&p, 1, left_ms());
    if (ready == 0) return "no reply within " + std::to_string(timeout.count()) + " ms";
    if (ready < 0) {
      if (errno == EINTR) continue;
      return errno_text("poll");
    }
    char chunk[4096];
    const ssize_t n = ::recv(fd.get(), chunk, sizeof chunk, 0);
    if (n < 0 && (errno == EAGAIN || errno == EINTR)) continue;
    if (n <= 0) return "connection closed without a reply";
    buffer.append(chunk, static_cast<std::size_t>(n));
    const std::size_t nl = buffer.find('\n');
    if (nl == std::string::npos) continue;
    // An error reply (too many clients, out of descriptors) comes from a running loop as well:
    // clients crowding the daemon must not get it restarted.
    const nlohmann::json reply = nlohmann::json::parse(buffer.substr(0, nl), nullptr, false);
    if (reply.is_object() && reply.contains("ok")) return "";
    return "unexpected reply: " + buffer.substr(0, std::min<std::size_t>(nl, 200));
  }
}

ServiceWatchdog::ServiceWatchdog(const AcquisitionDaemon& daemon) : daemon_(daemon) {
  sd_notifyf(0, "READY=1\nSTATUS=serving %s", daemon_.socket_path().c_str());
  std::uint64_t usec = 0;
  if (sd_watchdog_enabled(0, &usec) <= 0 || usec == 0) return;
  interval_ = std::chrono::microseconds(usec);
  last_pump_ = daemon_.progress().pump.rounds();
  last_reconnect_ = daemon_.progress().reconnect.rounds();
  thread_ = std::thread([this] { run(); });
}

ServiceWatchdog::~ServiceWatchdog() {
  sd_notify(0, "STOPPING=1");
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
}

std::string ServiceWatchdog::check() {
  // Half a check period for the reply: far more than a status takes, little enough that a
  // stalled loop is seen within the period.
  const auto timeout = std::chrono::duration_cast<std::chrono::milliseconds>(interval_ / 6);
  std::string problem = probe_control_socket(daemon_.socket_path(), timeout);
  if (!problem.empty()) problem = "the control loop does not answer (" + problem + ")";
  const std::uint64_t pump = daemon_.progress().pump.rounds();
  const std::uint64_t reconnect = daemon_.progress().reconnect.rounds();
  const auto stuck = [&](const char* name) {
    problem += (problem.empty() ? "" : "; ") + std::string(name) + " made no progress";
  };
  if (pump == last_pump_) stuck("the preview pump (camera access)");
  if (reconnect == last_reconnect_) stuck("the reconnect worker");
  last_pump_ = pump;
  last_reconnect_ = reconnect;
  return problem;
}

void ServiceWatchdog::run() {
  // Three checks per interval: one failed check (a long reconnect attempt, say) costs one ping, not
  // the restart; systemd restarts after a whole interval without one.
  const auto period = interval_ / 3;
  std::string reported;
  std::unique_lock<std::mutex> lock(mutex_);
  while (!cv_.wait_for(lock, period, [&] { return stopping_; })) {
    lock.unlock();
    const std::string problem = check();
    if (problem.empty()) {
      sd_notify(0, "WATCHDOG=1");
      if (!reported.empty()) spdlog::info("watchdog: the daemon makes progress again");
    } else if (problem != reported) {
      spdlog::warn("watchdog: not telling systemd the daemon is alive: {}", problem);
    }
    reported = problem;
    lock.lock();
  }
}

}  // namespace rigcal
