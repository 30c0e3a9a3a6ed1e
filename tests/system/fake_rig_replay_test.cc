// The whole chain, as the README demo runs it, against the simulator's ground truth:
// rigcal-sim render -> rigcal-acquire with fake cameras replaying the frames, driven by rigcal-ctl
// -> rigcal-run -> the calibration beside truth.yaml. Every step is the real executable.

#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>

#include "rigcal/calib/formats/calibration_file.h"
#include "rigcal/calib/formats/rig_config.h"
#include "rigcal/calib/formats/session.h"
#include "rigcal/calib/pipeline/calibration_comparison.h"
#include "support/scratch_dir.h"

extern char** environ;

namespace rigcal {
namespace {

namespace fs = std::filesystem;

int run(const std::string& command) {
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

pid_t spawn(const std::vector<std::string>& argv, const std::string& log) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, args[0], &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  return rc == 0 ? pid : -1;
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

  const pid_t daemon = spawn({acquire, "--config", replay_rig.string(), "--session", captured.string()},
                             (work / "acquire.log").string());
  ASSERT_GT(daemon, 0);
  const std::string ctl_cmd = ctl + " --config " + replay_rig.string() + " ";
  bool up = false;
  for (int k = 0; k < 300 && !up; ++k) {
    up = run(ctl_cmd + "status > /dev/null 2>&1") == 0;
    if (!up) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  ASSERT_TRUE(up) << "rigcal-acquire did not come up; see " << (work / "acquire.log");
  // Replay in the recorded order, so every fake camera serves the frame of the set being captured.
  const std::vector<int> ids = list_set_ids(recorded.string());
  for (int id : ids) {
    const SetRecord set = load_set_record((recorded / "sets" / set_dir_name(id)).string());
    const std::string cmd =
        set.kind == SetKind::kGlobal ? "capture_global" : "capture_intrinsic " + set.camera;
    ASSERT_EQ(run(ctl_cmd + cmd + " > /dev/null"), 0) << cmd << " for recorded set " << id;
  }
  ::kill(daemon, SIGTERM);
  int status = 0;
  ASSERT_EQ(::waitpid(daemon, &status, 0), daemon);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0)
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
