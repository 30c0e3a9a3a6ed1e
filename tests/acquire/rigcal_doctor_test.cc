// The rigcal-doctor binary on this machine: three stock Aravis GigE emulators
// (arv-fake-gv-camera-0.8) on loopback addresses, found, a test frame from each, the loopback
// interface's settings reported; no device at all; libusb enumeration, whatever the machine has.
// Each run is in a network namespace of its own (root: unshare --net), so that no other test's
// emulator answers the discovery and nothing leaks onto the host's interfaces.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fstream>
#include <map>
#include <sstream>

#include <nlohmann/json.hpp>

#include "support/test_rig.h"

namespace rigcal {
namespace {

using ::testing::HasSubstr;

struct DoctorRun {
  int exit_code = -1;
  std::string out;
  std::string err;
};

std::string read_text(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

class DoctorBinary : public ::testing::Test {
 protected:
  DoctorBinary() : scratch_("doctor") {}

  void SetUp() override {
    if (geteuid() != 0) GTEST_SKIP() << "needs root for a network namespace (unshare --net)";
    if (std::system("unshare --net true 2>/dev/null") != 0)
      GTEST_SKIP() << "cannot create a network namespace";
  }

  // Runs `binary args` (rigcal-doctor by default) in a new network namespace with lo up and
  // `emulators` stock emulators on 127.0.0.11, .12, ... (serials RIGDOC1, ...).
  DoctorRun run(int emulators, const std::string& args, const std::string& binary = RIGCAL_DOCTOR_BIN) {
    const auto dir = scratch_.path();
    std::ofstream script(dir / "run.sh");
    script << "set -u\nip link set lo up\npids=\n";
    for (int i = 1; i <= emulators; ++i) {
      script << "ip addr add 127.0.0.1" << i << "/8 dev lo\n"
             << "arv-fake-gv-camera-0.8 -i 127.0.0.1" << i << " -s RIGDOC" << i << " >/dev/null 2>&1 &\n"
             << "pids=\"$pids $!\"\n";
    }
    // Wait until every emulator listens on its GVCP port (at most 10 s).
    script << "for t in $(seq 100); do [ $(ss -Hlun 'sport = :3956' | wc -l) -ge " << emulators
           << " ] && break; sleep 0.1; done\n"
           << "'" << binary << "' " << args << " > '" << (dir / "out.txt").string() << "' 2> '"
           << (dir / "err.txt").string() << "'\n"
           << "rc=$?\n"
           << "for p in $pids; do kill $p; done\nwait\nexit $rc\n";
    script.close();
    const std::string cmd = "unshare --net sh '" + (dir / "run.sh").string() + "'";
    const int status = std::system(cmd.c_str());
    DoctorRun r;
    r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.out = read_text(dir / "out.txt");
    r.err = read_text(dir / "err.txt");
    return r;
  }

  std::string write_rig(int cameras) {
    std::ofstream rig(scratch_.path() / "rig.yaml");
    rig << "rig: {name: doctor-test, master: cam1}\ncameras:\n";
    for (int i = 1; i <= cameras; ++i) {
      rig << "  - {name: cam" << i << ", device: RIGDOC" << i
          << ", backend: aravis, side: front, image_size: [512, 512], pixel_format: Mono8, exposure_us: "
             "2000}\n";
    }
    rig << "board: {inner_corners: [9, 6], square_mm: 20}\n"
        << "trigger: {mode: software, timeout_ms: 5000, max_spread_ms: 5}\n"
        << "storage: {root: " << (scratch_.path() / "sessions").string() << "}\n"
        << "daemon: {socket: " << (scratch_.path() / "run" / "acquire.sock").string() << "}\n";
    std::filesystem::create_directories(scratch_.path() / "run");
    return (scratch_.path() / "rig.yaml").string();
  }

  test::ScratchDir scratch_;
};

// The lines of one level and check name, e.g. ("ok", "test_frame").
std::vector<std::string> lines(const std::string& out, const std::string& level, const std::string& check) {
  std::vector<std::string> found;
  std::istringstream in(out);
  for (std::string line; std::getline(in, line);) {
    if (line.rfind(level + " ", 0) == 0 && line.find("  " + check + ": ") != std::string::npos)
      found.push_back(line);
  }
  return found;
}

TEST_F(DoctorBinary, FindsThreeEmulatorsTakesAFrameFromEachAndReportsLoopback) {
  const DoctorRun r = run(3, "--config '" + write_rig(3) + "'");
  SCOPED_TRACE(r.out);
  for (int i = 1; i <= 3; ++i) {
    const std::string cam = "cam" + std::to_string(i);
    bool found = false, frame = false;
    for (const auto& l : lines(r.out, "ok", "found"))
      found = found || l.find(" " + cam + " ") != std::string::npos;
    for (const auto& l : lines(r.out, "ok", "test_frame"))
      frame = frame || l.find(" " + cam + " ") != std::string::npos;
    EXPECT_TRUE(found) << cam;
    EXPECT_TRUE(frame) << cam;
  }
  for (int i = 1; i <= 3; ++i) EXPECT_THAT(r.out, HasSubstr("serial RIGDOC" + std::to_string(i)));
  // The loopback interface reaches all three; its settings are those of this kernel.
  const auto mtu = lines(r.out, "ok", "mtu");
  ASSERT_EQ(mtu.size(), 1u);
  EXPECT_THAT(mtu[0], HasSubstr("lo  mtu: MTU "));
  EXPECT_THAT(mtu[0], HasSubstr("cam1, cam2, cam3"));
  const std::string rmem_max = read_text("/proc/sys/net/core/rmem_max");
  EXPECT_THAT(r.out, HasSubstr("net.core.rmem_max " + rmem_max.substr(0, rmem_max.find('\n'))));
  EXPECT_EQ(lines(r.out, "ok", "link_speed").size(), 1u);
  EXPECT_EQ(lines(r.out, "ok", "subnet").size(), 3u);
  EXPECT_EQ(lines(r.out, "ok", "ip_conflict").size(), 3u);
  EXPECT_EQ(lines(r.out, "ok", "pixel_format").size(), 3u);
  EXPECT_EQ(lines(r.out, "ok", "trigger").size(), 3u);
  EXPECT_EQ(lines(r.out, "ok", "timing").size(), 3u);
  // 3 cameras x 512 x 512 Mono8 = 0.75 MiB per global set.
  EXPECT_THAT(r.out, HasSubstr("global sets of 0.8 MiB"));
  EXPECT_GE(r.exit_code, 0);
  EXPECT_LE(r.exit_code, 2);
}

TEST_F(DoctorBinary, WithoutARigFileChecksEveryCameraItSees) {
  const DoctorRun r = run(2, "--json");
  const auto report = nlohmann::json::parse(r.out, nullptr, false);
  ASSERT_FALSE(report.is_discarded()) << r.out;
  int frames = 0;
  for (const auto& c : report["checks"]) {
    if (c["check"] == "test_frame" && c["level"] == "ok") ++frames;
  }
  EXPECT_EQ(frames, 2) << r.out;
  EXPECT_EQ(report["exit_code"], r.exit_code);
}

TEST_F(DoctorBinary, NoDeviceAtAllSaysSoAndExits2) {
  const DoctorRun r = run(0, "");
  SCOPED_TRACE(r.out);
  EXPECT_EQ(r.exit_code, 2);
  // libusb listed whatever the machine has, without error.
  const auto usb = lines(r.out, "ok", "enumeration");
  ASSERT_EQ(usb.size(), 1u);
  // "enumeration: N USB devices, M of them Basler (vendor 2676)"
  const auto devices_at = usb[0].find(" USB devices, ");
  const auto basler_at = usb[0].find(" of them Basler");
  ASSERT_NE(devices_at, std::string::npos);
  ASSERT_NE(basler_at, std::string::npos);
  const std::string basler = usb[0].substr(devices_at + 14, basler_at - devices_at - 14);
  ASSERT_FALSE(basler.empty());
  ASSERT_EQ(basler.find_first_not_of("0123456789"), std::string::npos) << basler;
  if (basler == "0") {
    const auto none = lines(r.out, "error", "found");
    ASSERT_EQ(none.size(), 1u);
    EXPECT_THAT(none[0], HasSubstr("no camera: Aravis lists no device and libusb no Basler USB device"));
  }
  EXPECT_THAT(r.out, HasSubstr("errors,"));
}

TEST_F(DoctorBinary, ARigFileThatDoesNotLoadIsNamed) {
  std::ofstream(scratch_.path() / "bad.yaml") << "cameras: [\n";
  const DoctorRun r = run(0, "--config '" + (scratch_.path() / "bad.yaml").string() + "'");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("bad.yaml"));
}

TEST_F(DoctorBinary, AMissingRigCameraIsAnErrorNamingIt) {
  const DoctorRun r = run(1, "--config '" + write_rig(2) + "'");
  SCOPED_TRACE(r.out);
  EXPECT_EQ(r.exit_code, 2);
  const auto missing = lines(r.out, "error", "found");
  ASSERT_EQ(missing.size(), 1u);
  EXPECT_THAT(missing[0], HasSubstr("cam2"));
  EXPECT_THAT(missing[0], HasSubstr("\"RIGDOC2\""));
  EXPECT_THAT(missing[0], HasSubstr("Aravis sees Aravis-Fake-RIGDOC1"));
}

TEST_F(DoctorBinary, TheDaemonAnswersTheDoctorRequestWithItsOwnCameras) {
  const std::string rig = write_rig(3);
  const std::string sock = (scratch_.path() / "run" / "acquire.sock").string();
  // The daemon owns the emulators; rigcal-ctl asks it for the report, then it is stopped.
  std::ofstream(scratch_.path() / "with_daemon.sh")
      << "'" << RIGCAL_ACQUIRE_BIN << "' --config '" << rig << "' > '"
      << (scratch_.path() / "daemon.log").string() << "' 2>&1 &\nd=$!\n"
      << "for t in $(seq 300); do [ -S '" << sock << "' ] && break; sleep 0.1; done\n"
      << "'" << RIGCAL_CTL_BIN << "' --socket '" << sock << "' --timeout 120 \"$@\"\nrc=$?\n"
      << "kill $d; wait $d\nexit $rc\n";
  DoctorRun json_run = run(3, "'" + (scratch_.path() / "with_daemon.sh").string() + "' --json doctor", "sh");
  const std::string daemon_log = read_text(scratch_.path() / "daemon.log");
  SCOPED_TRACE(json_run.out + json_run.err + daemon_log);
  ASSERT_EQ(json_run.exit_code, 0);
  const auto reply = nlohmann::json::parse(json_run.out, nullptr, false);
  ASSERT_FALSE(reply.is_discarded());
  EXPECT_EQ(reply["ok"], true);
  std::map<std::string, int> ok_by_check;
  for (const auto& c : reply["checks"]) {
    if (c["level"] == "ok") ++ok_by_check[c["check"].get<std::string>()];
    EXPECT_FALSE(c["line"].get<std::string>().empty());
  }
  // Each camera found and a frame through the daemon's own connection (no second open).
  EXPECT_EQ(ok_by_check["found"], 3);
  EXPECT_EQ(ok_by_check["test_frame"], 3);
  EXPECT_EQ(ok_by_check["mtu"], 1);
  // Its own socket directory and session are the ones judged.
  bool socket_checked = false;
  for (const auto& c : reply["checks"]) {
    if (c["check"] == "socket_dir") {
      socket_checked =
          c["message"].get<std::string>().find((scratch_.path() / "run").string()) != std::string::npos;
    }
  }
  EXPECT_TRUE(socket_checked);
}

TEST_F(DoctorBinary, RigcalAcquireLogsTheErrorsAtStart) {
  const std::string rig = write_rig(2);
  const DoctorRun r =
      run(1, "--config '" + rig + "' --socket '" + (scratch_.path() / "run" / "a.sock").string() + "'",
          RIGCAL_ACQUIRE_BIN);
  const std::string log = r.out + r.err;
  SCOPED_TRACE(log);
  EXPECT_EQ(r.exit_code, 1);  // cam2 cannot be opened
  const auto doctor = log.find("doctor: error   camera cam2  found");
  const auto refusal = log.find("cannot open the rig");
  ASSERT_NE(doctor, std::string::npos);
  ASSERT_NE(refusal, std::string::npos);
  EXPECT_LT(doctor, refusal);
  EXPECT_EQ(log.find("doctor: error   camera cam1"),
            std::string::npos);  // found, and not opened by the doctor
}

}  // namespace
}  // namespace rigcal
