#pragma once
// An AcquisitionDaemon in this process over fake cameras the test holds (to inject faults), with
// its rig file and control socket in a scratch directory, served on a thread of its own.

#include <functional>
#include <string>
#include <vector>

#include "support/daemon_thread.h"
#include "support/fake_rig_file.h"
#include "support/scratch_dir.h"

namespace rigcal::test {

struct InProcessDaemon {
  ScratchDir dir{"inproc"};
  FakeRigFile file;
  std::vector<FakeCamera*> fakes;
  DaemonThread daemon;

  // Small noise recordings (no board: captures go with check_board:false).
  InProcessDaemon(const std::vector<std::string>& cameras, const std::function<void(RigConfig&)>& tweak = {},
                  const std::function<void(DaemonOptions&)>& tweak_options = {}) {
    file = noise_rig_file(dir.path(), cameras);
    if (tweak) {
      tweak(file.rig);
      file.save();
    }
    DaemonOptions options;
    options.config_path = config();
    options.session_dir = session();
    if (tweak_options) tweak_options(options);
    daemon.start(options, fake_cameras(file.rig, &fakes));
  }
  // Stops and destroys the daemon (releasing its session), keeping the scratch directory.
  void stop() { daemon.stop(); }
  std::string config() const { return file.config(); }
  std::string session() const { return file.session(); }
  std::string socket() const { return file.socket(); }
};

}  // namespace rigcal::test
