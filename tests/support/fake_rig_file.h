#pragma once
// A rig file for a daemon under test, in a scratch directory: <dir>/rig.yaml, its sessions under
// <dir>/sessions, its control socket <dir>/acq.sock, the session the test names <dir>/session.

#include <filesystem>
#include <string>
#include <vector>

#include "rigcal/calib/formats/rig_config.h"
#include "support/test_rig.h"

namespace rigcal::test {

struct FakeRigFile {
  std::filesystem::path dir;
  RigConfig rig;

  FakeRigFile() = default;
  // `rig` with its storage and socket moved into `dir` (save() writes it).
  FakeRigFile(const std::filesystem::path& directory, RigConfig config)
      : dir(directory), rig(std::move(config)) {
    rig.storage.root = (dir / "sessions").string();
    rig.daemon.socket = (dir / "acq.sock").string();
  }
  void save() const { save_rig_config(config(), rig); }

  std::string config() const { return (dir / "rig.yaml").string(); }
  std::string session() const { return (dir / "session").string(); }
  std::string socket() const { return rig.daemon.socket; }
};

// Fake cameras replaying n noise frames of width x height each (no board: captures go with
// check_board:false), recorded under <dir>/rec; the rig file saved.
inline FakeRigFile noise_rig_file(const std::filesystem::path& dir, const std::vector<std::string>& cameras,
                                  int frames = 3, int width = 64, int height = 48) {
  write_recordings(dir / "rec", cameras, frames, width, height);
  FakeRigFile file(dir, fake_rig(dir / "rec", cameras, width, height));
  file.save();
  return file;
}

}  // namespace rigcal::test
