#pragma once
// rigcal-acquire as a child process of the test, as systemd or an operator runs it: started on a
// rig file, up once its control socket answers status, stopped (SIGTERM, then SIGKILL) and reaped
// when the object goes, whatever the test asserted.

#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "support/child_process.h"
#include "support/protocol_client.h"

namespace rigcal::test {

struct DaemonLaunch {
  std::string binary = {};             // rigcal-acquire
  std::string config = {};             // --config
  std::string socket = {};             // where the rig file (or --socket in args) puts the control socket
  std::string log = {};                // the daemon's stdout and stderr
  std::string session = {};            // --session, unless empty
  std::vector<std::string> args = {};  // more arguments
  ChildOptions child = {};
  std::chrono::milliseconds startup = std::chrono::seconds(60);
};

class DaemonProcess {
 public:
  // Starts it and waits until it answers on its socket: up() says whether it did, failure() why not.
  explicit DaemonProcess(DaemonLaunch launch) : launch_(std::move(launch)) {
    std::vector<std::string> argv = {launch_.binary, "--config", launch_.config};
    if (!launch_.session.empty()) argv.insert(argv.end(), {"--session", launch_.session});
    argv.insert(argv.end(), launch_.args.begin(), launch_.args.end());
    child_ = std::make_unique<ChildProcess>(argv, launch_.log, launch_.child);
    up_ = child_->started() && wait_until_up();
  }

  bool up() const { return up_; }
  // What went wrong at start-up: the rig file, the socket, how it ended, its log.
  std::string failure() {
    const std::optional<int> code = child_->exit_status();
    const std::string how = !child_->started() ? "could not be started"
                            : code             ? "exited with status " + std::to_string(*code)
                                               : "is still running but did not answer status";
    return launch_.binary + " --config " + launch_.config + " " + how + " (control socket " + launch_.socket +
           "); its log " + launch_.log + ":\n" + child_->log();
  }

  pid_t pid() const { return child_->pid(); }
  const std::string& socket() const { return launch_.socket; }
  std::string log() const { return child_->log(); }
  bool running() { return child_->running(); }
  void signal(int sig) { child_->signal(sig); }
  // Exit status after SIGTERM; -1 if it had to be killed.
  int terminate(std::chrono::milliseconds limit = std::chrono::seconds(10)) {
    return child_->terminate(limit);
  }
  // Exit status of a daemon already told to stop; -1 (killed) if it did not within `limit`.
  int wait_for(std::chrono::milliseconds limit) {
    const int code = child_->wait_for(limit);
    if (code < 0) child_->kill();
    return code;
  }
  void kill() { child_->kill(); }

 private:
  bool wait_until_up() {
    const auto deadline = std::chrono::steady_clock::now() + launch_.startup;
    while (std::chrono::steady_clock::now() < deadline && child_->running()) {
      ProtocolClient c;
      if (c.connect(launch_.socket)) {
        auto reply = c.request({{"cmd", "status"}}, 5000);
        if (reply && reply->value("ok", false)) return true;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return false;
  }

  DaemonLaunch launch_;
  std::unique_ptr<ChildProcess> child_;
  bool up_ = false;
};

}  // namespace rigcal::test
