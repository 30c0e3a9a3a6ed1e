// rigcal-acquire: the daemon that owns the rig's cameras and serves the control protocol
// (docs/protocol.md, docs/daemon.md).

#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include "rigcal/acquire/acquisition_daemon.h"
#include "rigcal/acquire/doctor.h"
#include "rigcal/acquire/service_notify.h"
#include "rigcal/version.h"

int main(int argc, char** argv) {
  CLI::App app{"rigcal-acquire: owns the rig's cameras, captures sets on request (docs/protocol.md)"};
  app.set_version_flag("--version", std::string("rigcal-acquire ") + rigcal::kVersion);
  rigcal::DaemonOptions options;
  app.add_option("--config", options.config_path, "rig.yaml")->required();
  app.add_option("--session", options.session_dir,
                 "session directory to create or reopen (default: a new one under storage.root)");
  app.add_option("--socket", options.socket_path, "control socket (default: daemon.socket of the rig file)");
  app.add_option("--detect-hz", options.detect_hz, "board detections per camera and second")
      ->check(CLI::Range(0.1, 30.0));
  app.add_option("--auto-capture-hz", options.auto_capture_detect_hz,
                 "board detections per camera and second at least, while auto-capture is on")
      ->capture_default_str()
      ->check(CLI::Range(0.1, 30.0));
  app.add_option("--suggestion-candidates", options.guidance_global_candidates,
                 "candidate poses searched for the next global set's suggestion (0: no suggestion)")
      ->capture_default_str()
      ->check(CLI::Range(0, 10000));
  app.add_option("--intrinsic-suggestion-candidates", options.guidance_intrinsic_candidates,
                 "candidate poses searched for each camera's next intrinsic set (0: none)")
      ->capture_default_str()
      ->check(CLI::Range(0, 10000));
  app.add_option("--idle-timeout", options.idle_timeout_s,
                 "seconds a client may stay connected without a complete request (subscribers: while "
                 "they have no partial request pending)")
      ->capture_default_str()
      ->check(CLI::Range(0.1, 86400.0));
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  // Before any thread exists, so that only the signal thread sees SIGTERM/SIGHUP.
  rigcal::block_daemon_signals();
  // What would stop a camera, said before the rig is opened (docs/acquisition.md, "Before the first
  // capture").
  rigcal::log_startup_doctor(options.config_path, options.socket_path, options.session_dir);
  try {
    rigcal::AcquisitionDaemon daemon(options);
    const rigcal::ServiceWatchdog watchdog(daemon);  // READY=1: the socket is bound
    rigcal::run_with_signals(daemon);
  } catch (const rigcal::DaemonError& e) {
    spdlog::error("{}", e.what());
    return e.exit_status();
  } catch (const std::exception& e) {
    spdlog::error("rigcal-acquire: {}", e.what());
    return 1;
  }
  return 0;
}
