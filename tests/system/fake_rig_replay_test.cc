// The whole chain, as the README demo runs it, against the simulator's ground truth:
// rigcal-sim render -> rigcal-acquire with fake cameras replaying the frames, driven by rigcal-ctl
// -> rigcal-run -> the calibration beside truth.yaml. Every step is the real executable.

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <chrono>
#include <filesystem>
#include <fstream>

#include "rigcal/calib/formats/calibration_file.h"
#include "rigcal/calib/formats/rig_config.h"
#include "rigcal/calib/formats/session.h"
#include "rigcal/calib/pipeline/calibration_comparison.h"
#include "support/daemon_process.h"
#include "support/scratch_dir.h"

namespace rigcal {
namespace {

namespace fs = std::filesystem;

int run(const std::string& command) {
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(FakeRigReplay, FarSideCamerasAsAccurateAsNearSideOnes) {
  const rigcal::test::ScratchDir scratch("replay");
  const fs::path work = scratch.path();
  const std::string sim = RIGCAL_SIM_EXE, acquire = RIGCAL_ACQUIRE_EXE, ctl = RIGCAL_CTL_EXE,
                    rigcal_run = RIGCAL_RUN_EXE;
  const std::string rig = std::string(RIGCAL_SOURCE_DIR) + "/config/paper-rig.yaml";
  const fs::path recorded = work / "recorded", captured = work / "captured",
                 replay_rig = work / "replay-rig.yaml";

  ASSERT_EQ(
      run(sim + " render --rig " + rig + " --out " + recorded.string() + " --sets 12 --intrinsic-sets 10" +
          " --seed 3 --truth " + (work / "truth.yaml").string() + " --replay-rig " + replay_rig.string()),
      0);
  const RigConfig replay = load_rig_config(replay_rig.string());

  test::DaemonProcess daemon(test::DaemonLaunch{acquire, replay_rig.string(), replay.daemon.socket,
                                                (work / "acquire.log").string(), captured.string()});
  ASSERT_TRUE(daemon.up()) << daemon.failure();
  const std::string ctl_cmd = ctl + " --config " + replay_rig.string() + " ";
  // Replay in the recorded order, so every fake camera serves the frame of the set being captured.
  const std::vector<int> ids = list_set_ids(recorded.string());
  for (int id : ids) {
    const SetRecord set = load_set_record((recorded / "sets" / set_dir_name(id)).string());
    const std::string cmd =
        set.kind == SetKind::kGlobal ? "capture_global" : "capture_intrinsic " + set.camera;
    ASSERT_EQ(run(ctl_cmd + cmd + " > /dev/null"), 0) << cmd << " for recorded set " << id;
  }
  EXPECT_EQ(daemon.terminate(std::chrono::seconds(60)), 0)
      << "rigcal-acquire did not exit cleanly on SIGTERM";
  ASSERT_EQ(list_set_ids(captured.string()).size(), ids.size());

  ASSERT_EQ(run(rigcal_run + " " + captured.string() + " --out " + (work / "calibration").string() + " > " +
                (work / "run.log").string() + " 2>&1"),
            0)
      << "see " << (work / "run.log");
  const CalibrationResult result = load_calibration((work / "calibration" / "calibration.yaml").string());
  const CalibrationResult truth = load_calibration((work / "truth.yaml").string());
  const CalibrationComparison cmp = compare_calibrations(result, truth);
  ASSERT_EQ(cmp.cameras.size(), replay.cameras.size());
  for (const CameraError& c : cmp.cameras) {
    EXPECT_LE(c.translation_mm, 0.1) << c.name << " (" << to_string(c.side) << ")";
    EXPECT_LE(c.rotation_deg, 0.01) << c.name << " (" << to_string(c.side) << ")";
  }
  ASSERT_TRUE(result.refractive_index.estimated);
  ASSERT_GT(result.refractive_index.sigma, 0);
  EXPECT_LE(std::abs(cmp.index_error), 3 * cmp.index_sigma)
      << "n = " << result.refractive_index.value << " +- " << result.refractive_index.sigma;
  EXPECT_TRUE(fs::exists(work / "calibration" / "report" / "index.html"));
}

}  // namespace
}  // namespace rigcal
