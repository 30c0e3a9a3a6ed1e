#include "rigcal/acquire/acquisition_daemon.h"

#include <signal.h>

#include <atomic>
#include <thread>

#include <spdlog/spdlog.h>

namespace rigcal {

using nlohmann::json;

namespace {
sigset_t daemon_signals() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGTERM);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGHUP);
  return set;
}
}  // namespace

void block_daemon_signals() {
  const sigset_t set = daemon_signals();
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
  signal(SIGPIPE, SIG_IGN);
}

void run_with_signals(AcquisitionDaemon& daemon) {
  std::atomic<bool> done{false};
  std::thread watcher([&] {
    const sigset_t set = daemon_signals();
    const timespec tick{0, 200'000'000};
    while (!done) {
      const int sig = sigtimedwait(&set, nullptr, &tick);
      if (sig == SIGHUP) {
        spdlog::info("SIGHUP: reloading exposure/gain");
        daemon.request_reload();
      } else if (sig == SIGTERM || sig == SIGINT) {
        spdlog::info("{}: finishing the set in flight, then exiting", sig == SIGTERM ? "SIGTERM" : "SIGINT");
        daemon.request_stop();
      }
    }
  });
  try {
    daemon.run();
  } catch (...) {
    done = true;
    watcher.join();
    throw;
  }
  done = true;
  watcher.join();
}

}  // namespace rigcal
