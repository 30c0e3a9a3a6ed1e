// rigcal-doctor: finds what stops a camera before the operator does (docs/acquisition.md,
// "Before the first capture"). One line per check; exit 0 all ok, 1 warnings, 2 errors.

#include <iostream>
#include <optional>

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include "rigcal/acquire/doctor.h"
#include "rigcal/calib/formats/rig_config.h"
#include "rigcal/version.h"

int main(int argc, char** argv) {
  CLI::App app{
      "rigcal-doctor: checks USB3 ports and permissions, GigE interfaces, each camera and the host "
      "(exit 0 all ok, 1 warnings, 2 errors)"};
  app.set_version_flag("--version", std::string("rigcal-doctor ") + rigcal::kVersion);
  std::string config;
  rigcal::DoctorOptions options;
  bool json = false;
  bool no_frames = false;
  app.add_option("--config", config, "rig.yaml: check its cameras (default: every camera Aravis sees)");
  app.add_option("--service-user", options.service_user,
                 "the user rigcal-acquire runs as (checked for the socket directory; default rigcal)");
  app.add_option("--sys-root", options.sys_root, "where sysfs is mounted (default /sys)");
  app.add_option("--proc-root", options.proc_root, "where procfs is mounted (default /proc)");
  app.add_flag("--no-test-frame", no_frames, "only look: do not open the cameras nor take a test frame");
  app.add_flag("--json", json, "print the report as JSON (as the control protocol's doctor request)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  options.probe_cameras = !no_frames;
  // The report is stdout; the camera backend's own log (GainRaw notices, ...) only distracts.
  spdlog::set_default_logger(spdlog::stderr_color_mt("rigcal-doctor"));
  spdlog::set_level(spdlog::level::err);

  std::optional<rigcal::RigConfig> rig;
  if (!config.empty()) {
    try {
      rig = rigcal::load_rig_config(config);
    } catch (const std::exception& e) {
      std::cerr << "rigcal-doctor: cannot load the rig file: " << e.what() << "\n";
      return 2;
    }
  }
  const rigcal::DoctorReport report = rigcal::run_doctor(rig, options);
  if (json) {
    std::cout << rigcal::report_to_json(report).dump(1) << "\n";
  } else {
    for (const auto& c : report.checks) std::cout << rigcal::format_check(c) << "\n";
    std::cout << report.count(rigcal::CheckLevel::kError) << " errors, "
              << report.count(rigcal::CheckLevel::kWarning) << " warnings\n";
  }
  return report.exit_code();
}
