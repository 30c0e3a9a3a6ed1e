#pragma once
// rigcal-acquire as a systemd service (Type=notify, WatchdogSec=; docs/daemon.md, "Installing the
// service"): READY=1 once the control socket is bound, then WATCHDOG=1 only while the daemon makes
// progress, so that systemd restarts a hung daemon. Progress is checked, not assumed: every third
// of the watchdog interval the control loop must answer a status request on its own socket, and the
// preview pump and the reconnect worker must have gone round since the previous check
// (DaemonProgress). Without NOTIFY_SOCKET (not started by systemd) nothing is sent.

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <string>
#include <thread>

#include "rigcal/acquire/acquisition_daemon.h"

namespace rigcal {

// Empty when the control loop behind socket_path replies to {"cmd":"status"} within timeout (an
// error reply counts: the loop runs), otherwise what went wrong ("no reply within 250 ms", ...).
std::string probe_control_socket(const std::string& socket_path, std::chrono::milliseconds timeout);

class ServiceWatchdog {
 public:
  // Call once the daemon is constructed (its socket is bound): sends READY=1 and, when systemd
  // asks for a watchdog (WATCHDOG_USEC), starts the thread that checks and pings.
  explicit ServiceWatchdog(const AcquisitionDaemon& daemon);
  ~ServiceWatchdog();  // STOPPING=1, then the thread ends
  ServiceWatchdog(const ServiceWatchdog&) = delete;
  ServiceWatchdog& operator=(const ServiceWatchdog&) = delete;

  // systemd's WatchdogSec (0: no watchdog asked for).
  std::chrono::microseconds interval() const { return interval_; }

 private:
  void run();
  // Empty when every check passes, else what is stuck (logged once when it starts).
  std::string check();

  const AcquisitionDaemon& daemon_;
  std::chrono::microseconds interval_{0};
  std::uint64_t last_pump_ = 0;
  std::uint64_t last_reconnect_ = 0;
  std::mutex mutex_;
  std::condition_variable cv_;
  bool stopping_ = false;
  std::thread thread_;
};

}  // namespace rigcal
