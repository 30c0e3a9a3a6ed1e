#pragma once
// An AcquisitionDaemon in this process over fake cameras the test holds (to inject faults), with
// its control socket in a scratch directory, served on a thread of its own.

#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "rigcal/acquire/acquisition_daemon.h"
#include "rigcal/acquire/fake_camera.h"
#include "rigcal/calib/formats/rig_config.h"
#include "support/test_rig.h"
#include "support/third_party_threads.h"

namespace rigcal::test {

struct InProcessDaemon {
  ScratchDir dir{"inproc"};
  RigConfig rig;
  std::vector<FakeCamera*> fakes;
  std::unique_ptr<AcquisitionDaemon> daemon;
  std::thread loop;

  // Small noise recordings (no board: captures go with check_board:false).
  InProcessDaemon(const std::vector<std::string>& cameras, const std::function<void(RigConfig&)>& tweak = {},
                  const std::function<void(DaemonOptions&)>& tweak_options = {}) {
    write_recordings(dir.path() / "rec", cameras, 3, 64, 48);
    rig = fake_rig(dir.path() / "rec", cameras, 64, 48);
    rig.storage.root = (dir.path() / "sessions").string();
    rig.daemon.socket = (dir.path() / "acq.sock").string();
    if (tweak) tweak(rig);
    save_rig_config(config(), rig);
    std::vector<std::unique_ptr<Camera>> cams;
    for (const CameraConfig& c : rig.cameras) {
      auto cam = std::make_unique<FakeCamera>(c);
      fakes.push_back(cam.get());
      cams.push_back(std::move(cam));
    }
    DaemonOptions options;
    options.config_path = config();
    options.session_dir = session();
    if (tweak_options) tweak_options(options);
    daemon = std::make_unique<AcquisitionDaemon>(options, std::move(cams));
    loop = std::thread([this] { daemon->run(); });
  }
  ~InProcessDaemon() { stop(); }
  // Stops and destroys the daemon (releasing its session), keeping the scratch directory.
  void stop() {
    if (!daemon) return;
    daemon->request_stop();
    loop.join();
    daemon.reset();
  }
  std::string config() const { return (dir.path() / "rig.yaml").string(); }
  std::string session() const { return (dir.path() / "session").string(); }
  std::string socket() const { return rig.daemon.socket; }
};

}  // namespace rigcal::test
