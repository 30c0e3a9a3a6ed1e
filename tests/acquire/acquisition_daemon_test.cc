// rigcal-acquire and rigcal-ctl as processes: captures through rigcal-ctl over fake cameras
// replaying drawn checkerboards and over Aravis's GigE emulators, refusals naming the camera,
// status and cameras as rigcal-ctl prints them with a camera lost,
// 10,000 hostile requests, SIGKILL during captures, SIGTERM finishing the set in flight.

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <filesystem>
#include <fstream>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <optional>
#include <random>
#include <set>
#include <sstream>
#include <thread>

#include "rigcal/acquire/base64.h"
#include "rigcal/acquire/control_protocol.h"
#include "rigcal/calib/formats/calibration_file.h"
#include "rigcal/calib/formats/rig_config.h"
#include "rigcal/calib/formats/session.h"
#include "support/daemon_process.h"
#include "support/drawn_board.h"
#include "support/fake_rig_file.h"
#include "support/gv_emulator.h"
#include "support/test_rig.h"

namespace rigcal {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using test::ProtocolClient;

constexpr int kWidth = 1296;
constexpr int kHeight = 1024;
constexpr int kCols = 9;
constexpr int kRows = 6;

// Every (visible or trashed) set directory name of a session, sorted.
std::vector<std::string> entries(const fs::path& dir) {
  std::vector<std::string> out;
  if (!fs::exists(dir)) return out;
  for (const auto& e : fs::directory_iterator(dir)) out.push_back(e.path().filename().string());
  std::sort(out.begin(), out.end());
  return out;
}

class DaemonTest : public ::testing::Test {
 protected:
  DaemonTest() : scratch_("daemon") {}

  // cameras: name -> whether its recording shows the board.
  void write_rig(const std::vector<std::pair<std::string, bool>>& cameras) {
    for (const auto& [name, sees] : cameras) {
      const fs::path dir = scratch_.path() / "rec" / name;
      fs::create_directories(dir);
      if (sees) {
        cv::imwrite((dir / "frame-00.png").string(),
                    test::drawn_board(kWidth, kHeight, kCols, kRows, 250, 250, 80));
        cv::imwrite((dir / "frame-01.png").string(),
                    test::drawn_board(kWidth, kHeight, kCols, kRows, 330, 300, 76));
      } else {
        cv::imwrite((dir / "frame-00.png").string(), test::blank_frame(kWidth, kHeight));
      }
      names_.push_back(name);
    }
    rig_ = test::fake_rig(scratch_.path() / "rec", names_, kWidth, kHeight);
    rig_.board.cols = kCols;
    rig_.board.rows = kRows;
    rig_.trigger.timeout_ms = 2000;
    file_ = test::FakeRigFile(scratch_.path(), rig_);
    file_.save();
  }

  std::string config() const { return file_.config(); }
  std::string session() const { return file_.session(); }
  std::string socket() const { return file_.socket(); }

  void start_daemon() {
    daemon_.reset();
    daemon_.emplace(test::DaemonLaunch{RIGCAL_ACQUIRE_BIN, config(), socket(),
                                       (scratch_.path() / "daemon.log").string(), session()});
    ASSERT_TRUE(daemon_->up()) << daemon_->failure();
  }

  test::RunResult ctl(std::vector<std::string> words) {
    std::vector<std::string> args = {RIGCAL_CTL_BIN, "--config", config()};
    args.insert(args.end(), words.begin(), words.end());
    return test::run_program(args, scratch_.str());
  }

  // Each committed set is whole: set.yaml parses and every frame it lists is a readable image.
  void expect_sets_whole() {
    for (int id : list_set_ids(session())) {
      const std::string dir = session() + "/sets/" + set_dir_name(id);
      SetRecord rec;
      ASSERT_NO_THROW(rec = load_set_record(dir)) << dir;
      EXPECT_EQ(rec.frames.size(), rec.kind == SetKind::kGlobal ? names_.size() : 1u) << dir;
      for (const FrameRecord& f : rec.frames) {
        const cv::Mat img = cv::imread(dir + "/" + f.file, cv::IMREAD_UNCHANGED);
        EXPECT_EQ(img.cols, kWidth) << dir << "/" << f.file;
        EXPECT_EQ(img.rows, kHeight) << dir << "/" << f.file;
      }
    }
  }

  test::ScratchDir scratch_;
  std::vector<std::string> names_;
  test::FakeRigFile file_{scratch_.path(), RigConfig{}};
  RigConfig& rig_ = file_.rig;
  std::optional<test::DaemonProcess> daemon_;
};

TEST_F(DaemonTest, CapturesListsAndDeletesThroughCtl) {
  write_rig({{"cam1", true}, {"cam2", true}, {"cam3", true}});
  start_daemon();

  test::RunResult r = ctl({"status"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("3 of 3 cameras connected"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\nproblems: none\n"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("the next is set 1;"), std::string::npos) << r.out;

  r = ctl({"capture_global"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("set.id: 1"), std::string::npos) << r.out;
  for (const auto& name : names_) {
    EXPECT_TRUE(fs::exists(session() + "/sets/000001/" + name + ".png")) << name;
  }
  r = ctl({"--json", "capture_intrinsic", "cam2"});
  ASSERT_EQ(r.code, 0) << r.err;
  const json reply = json::parse(r.out);
  EXPECT_EQ(reply["set"]["id"], 2);
  EXPECT_EQ(reply["set"]["kind"], "intrinsic");
  EXPECT_EQ(reply["set"]["frames"][0]["quality"]["found"], true);
  EXPECT_EQ(reply["set"]["frames"][0]["quality"]["corners"], kCols * kRows);
  EXPECT_EQ(load_set_record(session() + "/sets/000002").camera, "cam2");

  r = ctl({"--json", "list_sets"});
  ASSERT_EQ(r.code, 0) << r.err;
  const json sets = json::parse(r.out)["sets"];
  ASSERT_EQ(sets.size(), 2u);
  EXPECT_EQ(sets[0]["kind"], "global");
  EXPECT_EQ(sets[0]["frames"].size(), 3u);
  EXPECT_EQ(sets[0]["frames"][2]["quality"]["found"], true);

  r = ctl({"delete_set", "1"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(fs::exists(session() + "/trash/000001/set.yaml"));
  EXPECT_FALSE(fs::exists(session() + "/sets/000001"));
  r = ctl({"delete_set", "1"});
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("no set 1"), std::string::npos) << r.err;

  r = ctl({"capture_global"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("set.id: 3"), std::string::npos) << r.out;  // deleted ids are not reused

  r = ctl({"capture_intrinsic", "cam9"});
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("unknown camera \"cam9\"; cameras are cam1, cam2, cam3"), std::string::npos) << r.err;

  r = ctl({"--json", "set_feature", "cam1", "exposure_us", "8000"});
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_DOUBLE_EQ(json::parse(r.out)["value"].get<double>(), 8000);
  r = ctl({"--json", "status"});
  EXPECT_DOUBLE_EQ(json::parse(r.out)["cameras"][0]["exposure_us"].get<double>(), 8000);
  r = ctl({"--json", "reload"});
  ASSERT_EQ(r.code, 0) << r.out;
  r = ctl({"--json", "status"});
  EXPECT_DOUBLE_EQ(json::parse(r.out)["cameras"][0]["exposure_us"].get<double>(),
                   rig_.cameras[0].exposure_us);

  // SIGHUP reloads too.
  ASSERT_EQ(ctl({"set_feature", "cam2", "gain_db", "6"}).code, 0);
  daemon_->signal(SIGHUP);
  bool reverted = false;
  for (int k = 0; k < 100 && !reverted; ++k) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    reverted = json::parse(ctl({"--json", "status"}).out)["cameras"][1]["gain_db"].get<double>() ==
               rig_.cameras[1].gain_db;
  }
  EXPECT_TRUE(reverted);

  EXPECT_EQ(daemon_->terminate(), 0);
  EXPECT_FALSE(fs::exists(socket()));
  r = ctl({"status"});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("cannot reach rigcal-acquire"), std::string::npos) << r.err;
}

// rigcal-ctl status and cameras over a rig whose third camera is lost after a few frames (the fake
// backend's disconnect_after; its reconnects then fail): the lost camera is the first problem and
// the first row, with its error, above the healthy ones; one row per camera under the header.
TEST_F(DaemonTest, CtlStatusListsTheFailingCameraFirst) {
  file_ = test::noise_rig_file(scratch_.path(), {"cam1", "cam2", "cam3"});
  rig_.cameras[2].fake.disconnect_after = 2;
  file_.save();
  start_daemon();
  bool lost = false;
  for (int k = 0; k < 200 && !lost; ++k) {
    const test::RunResult r = ctl({"--json", "status"});
    ASSERT_EQ(r.code, 0) << r.err;
    lost = !json::parse(r.out)["cameras"][2]["connected"].get<bool>();
    if (!lost) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  ASSERT_TRUE(lost) << "cam3 was never lost: " << daemon_->log();

  const test::RunResult r = ctl({"status"});
  ASSERT_EQ(r.code, 0) << r.err;
  std::vector<std::string> lines;
  std::istringstream in(r.out);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  ASSERT_GE(lines.size(), 9u) << r.out;
  EXPECT_EQ(lines[0].rfind(
                "rigcal-acquire: rig " + rig_.name + ", software trigger, 2 of 3 cameras connected, ", 0),
            0u)
      << r.out;
  EXPECT_NE(lines[0].find("; session " + session()), std::string::npos) << r.out;
  EXPECT_EQ(lines[1], "problems:") << r.out;
  EXPECT_EQ(lines[2].rfind("  cam3 disconnected: lost at ", 0), 0u) << r.out;
  EXPECT_NE(lines[2].find("(capture_global is refused until it is back)"), std::string::npos) << r.out;
  const auto header = std::find(lines.begin(), lines.end(), "cameras:");
  ASSERT_NE(header, lines.end()) << r.out;
  ASSERT_GE(lines.end() - header, 5) << r.out;
  EXPECT_EQ(*(header + 1),
            "  camera  side   connected  fps  exposure us  gain dB  frames  missing  incomplete  last error")
      << r.out;
  std::istringstream cam3(*(header + 2));
  std::string name, side, connected;
  cam3 >> name >> side >> connected;
  EXPECT_EQ(name + " " + connected, "cam3 no") << r.out;
  EXPECT_NE(header[2].find("  lost at "), std::string::npos) << "cam3's error in its row: " << r.out;
  EXPECT_EQ(header[3].rfind("  cam1    front  yes ", 0), 0u) << r.out;
  EXPECT_EQ(header[4].rfind("  cam2    front  yes ", 0), 0u) << r.out;
  EXPECT_EQ(header[5].rfind("sets: 0 in the session, the next is set 1;", 0), 0u)
      << "one row per camera: " << r.out;
  EXPECT_NE(r.out.find("\nguidance: "), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("counters."), std::string::npos) << "not flattened: " << r.out;

  const test::RunResult c = ctl({"cameras"});
  ASSERT_EQ(c.code, 0) << c.err;
  EXPECT_EQ(c.out.rfind("2 of 3 cameras connected\nproblems:\n  cam3 disconnected", 0), 0u) << c.out;
  const std::size_t rows = c.out.find("cameras:\n  camera ");
  ASSERT_NE(rows, std::string::npos) << c.out;
  EXPECT_EQ(c.out.find("\n  cam3 ", rows), c.out.find('\n', c.out.find('\n', rows) + 1))
      << "cam3 first: " << c.out;

  // Scripts keep the reply itself.
  const test::RunResult j = ctl({"--json", "status"});
  ASSERT_EQ(j.code, 0) << j.err;
  EXPECT_EQ(json::parse(j.out)["cameras"][2]["connected"], false);
}

TEST_F(DaemonTest, CtlListSetsFetchesEveryPage) {
  write_rig({{"cam1", false}, {"cam2", false}});
  // A session of more than two pages (1000 sets a reply), written as session readers see it.
  constexpr int kSets = 2100;
  for (int id = 1; id <= kSets; ++id) {
    SetRecord rec;
    rec.id = id;
    rec.created = "2026-12-16T09:00:00Z";
    rec.spread_ms = 0.5;
    for (const std::string& name : names_) {
      FrameRecord f;
      f.camera = name;
      f.file = name + ".png";
      rec.frames.push_back(f);
    }
    const fs::path dir = fs::path(session()) / "sets" / set_dir_name(id);
    fs::create_directories(dir);
    std::ofstream(dir / "set.yaml") << set_record_to_yaml(rec);
  }
  start_daemon();

  test::RunResult r = ctl({"--json", "list_sets"});
  ASSERT_EQ(r.code, 0) << r.err;
  json all = json::parse(r.out);
  EXPECT_EQ(all["total"], kSets);
  ASSERT_EQ(all["sets"].size(), static_cast<std::size_t>(kSets));
  for (int k = 0; k < kSets; ++k) ASSERT_EQ(all["sets"][k]["id"], k + 1);
  EXPECT_EQ(all["sets"][kSets - 1]["frames"].size(), 2u);
  r = ctl({"list_sets"});  // the readable form lists them all too
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("sets[2100].id: 2100"), std::string::npos) << r.out.substr(0, 400);  // 1-based

  // OFFSET [LIMIT]: that page alone.
  r = ctl({"--json", "list_sets", "2000"});
  ASSERT_EQ(r.code, 0) << r.err;
  json page = json::parse(r.out);
  EXPECT_EQ(page["offset"], 2000);
  ASSERT_EQ(page["sets"].size(), 100u);
  EXPECT_EQ(page["sets"][0]["id"], 2001);
  r = ctl({"--json", "list_sets", "10", "5"});
  ASSERT_EQ(r.code, 0) << r.err;
  page = json::parse(r.out);
  ASSERT_EQ(page["sets"].size(), 5u);
  EXPECT_EQ(page["sets"][0]["id"], 11);
}

TEST_F(DaemonTest, RefusesACaptureWhenACameraDoesNotSeeTheBoard) {
  write_rig({{"cam1", true}, {"cam2", true}, {"cam3", false}});
  start_daemon();
  test::RunResult r = ctl({"capture_global"});
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("refused: camera cam3 does not see the whole board"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("camera cam1"), std::string::npos) << r.err;
  EXPECT_TRUE(list_set_ids(session()).empty());
  // The others are fine on their own, and the operator may override the check.
  EXPECT_EQ(ctl({"capture_intrinsic", "cam1"}).code, 0);
  EXPECT_EQ(ctl({"capture_global", "--no-board-check"}).code, 0);
  EXPECT_EQ(list_set_ids(session()), (std::vector<int>{1, 2}));

  // The preview carries the same verdicts, with corners in preview pixels.
  ProtocolClient c;
  ASSERT_TRUE(c.connect(socket()));
  auto ok = c.request({{"id", 1}, {"cmd", "preview"}, {"max_fps", 10}, {"max_width", 324}});
  ASSERT_TRUE(ok && ok->value("ok", false));
  std::map<std::string, json> seen;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (seen.size() < 3 && std::chrono::steady_clock::now() < deadline) {
    auto line = c.read_line(1000);
    if (!line) continue;
    json e = json::parse(*line);
    if (e.value("event", "") != "preview" || e["detection"].is_null()) continue;
    ASSERT_EQ(e["width"], 324);
    ASSERT_EQ(e["height"], 256);
    ASSERT_EQ(base64_decode(e["data"].get<std::string>()).size(), 324u * 256u);
    seen[e["camera"]] = e;
  }
  ASSERT_EQ(seen.size(), 3u);
  EXPECT_EQ(seen["cam3"]["detection"]["found"], false);
  EXPECT_FALSE(seen["cam3"]["detection"]["reason"].get<std::string>().empty());
  const json& d = seen["cam1"]["detection"];
  ASSERT_EQ(d["found"], true);
  ASSERT_EQ(d["corners"].size(), static_cast<std::size_t>(kCols * kRows));
  // Drawn corner (0,0) sits at (250, 250) or (330, 300) full-res minus half a pixel (the drawn
  // edges lie between pixels); scale 4 to the preview.
  const double x = d["origin"][0].get<double>(), y = d["origin"][1].get<double>();
  const bool first = std::abs(x - (249.5 + 0.5) / 4 + 0.5) < 1 && std::abs(y - (249.5 + 0.5) / 4 + 0.5) < 1;
  const bool second = std::abs(x - (329.5 + 0.5) / 4 + 0.5) < 1 && std::abs(y - (299.5 + 0.5) / 4 + 0.5) < 1;
  EXPECT_TRUE(first || second) << d.dump();
}

// The capture check is rigcal-run's detection on the full-resolution frame: a board whose squares
// are 12 px (3 mm squares seen from 300-400 mm by 1296x1024 cameras with f ~ 1300 px; 6 px on a
// 648 px preview, too small for the detector) is captured in every set, and rigcal-run calibrates
// the captured session.
TEST_F(DaemonTest, BoardOfTwelvePixelSquaresIsCapturedAndCalibrates) {
  constexpr double kSquareMm = 3.0;
  RigConfig planned = test::fake_rig(scratch_.path(), {"cam1", "cam2"}, kWidth, kHeight);
  planned.cameras[1].side = Side::kBack;
  planned.board.cols = 14;
  planned.board.rows = 13;
  planned.board.square_mm = kSquareMm;
  planned.board.glass.thickness_mm = 2;
  const fs::path recorded = scratch_.path() / "recorded", truth = scratch_.path() / "truth.yaml";
  save_rig_config((scratch_.path() / "planned.yaml").string(), planned);
  test::RunResult r =
      test::run_program({RIGCAL_SIM_BIN, "render", "--rig", (scratch_.path() / "planned.yaml").string(),
                         "--out", recorded.string(), "--sets", "4", "--intrinsic-sets", "4", "--seed", "3",
                         "--truth", truth.string(), "--replay-rig", config()},
                        scratch_.str());
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  rig_ = load_rig_config(config());
  rig_.daemon.socket = (scratch_.path() / "acq.sock").string();
  rig_.trigger.timeout_ms = 2000;
  file_.save();
  names_ = {"cam1", "cam2"};

  // What the renderer drew: the squares' size in pixels from the truth (focal length x square /
  // depth of the board centre), for the cameras of each set.
  const CalibrationResult truth_cal = load_calibration(truth.string());
  double min_px = 1e9, max_px = 0;
  for (const SetResult& pose : truth_cal.sets) {
    const SetRecord set = load_set_record((recorded / "sets" / set_dir_name(pose.id)).string());
    for (const FrameRecord& frame : set.frames) {
      const CameraCalibration& cam =
          truth_cal.cameras[static_cast<std::size_t>(rig_.camera_index(frame.camera))];
      const Eigen::Vector3d centre =
          pose.board_R * Eigen::Vector3d(6.5 * kSquareMm, 6 * kSquareMm, 0) + pose.board_t_mm;
      const double px = cam.K(0, 0) * kSquareMm / (cam.R * centre + cam.t_mm).z();
      min_px = std::min(min_px, px);
      max_px = std::max(max_px, px);
    }
  }
  EXPECT_GT(min_px, 9.0);
  EXPECT_LT(max_px, 15.0);

  start_daemon();
  for (int id : list_set_ids(recorded.string())) {
    const SetRecord set = load_set_record((recorded / "sets" / set_dir_name(id)).string());
    r = set.kind == SetKind::kGlobal ? ctl({"--json", "capture_global"})
                                     : ctl({"--json", "capture_intrinsic", set.camera});
    ASSERT_EQ(r.code, 0) << "recorded set " << id << ": " << r.err;
    for (const json& f : json::parse(r.out)["set"]["frames"]) {
      EXPECT_EQ(f["quality"]["found"], true) << "recorded set " << id << ": " << f.dump();
    }
  }
  EXPECT_EQ(daemon_->terminate(), 0);
  expect_sets_whole();

  const fs::path out = scratch_.path() / "calibration";
  r = test::run_program({RIGCAL_RUN_BIN, session(), "--out", out.string(), "--no-report", "--no-exports"},
                        scratch_.str());
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  const CalibrationResult result = load_calibration((out / "calibration.yaml").string());
  EXPECT_EQ(result.sets.size(), 4u);
  ASSERT_EQ(result.cameras.size(), 2u);
  const CameraCalibration& back = result.cameras[1];
  const CameraCalibration& true_back = truth_cal.cameras[1];
  for (int c = 0; c < 3; ++c) {
    EXPECT_LE(std::abs(back.t_mm(c) - true_back.t_mm(c)), 5 * back.sigma.t_mm(c) + 1e-3)
        << "cam2 t_mm[" << c << "] " << back.t_mm(c) << " +- " << back.sigma.t_mm(c) << ", truth "
        << true_back.t_mm(c);
  }
}

TEST_F(DaemonTest, SurvivesTenThousandMalformedRequests) {
  write_rig({{"cam1", true}, {"cam2", true}});
  start_daemon();
  ASSERT_EQ(ctl({"capture_global"}).code, 0);
  ASSERT_EQ(ctl({"capture_intrinsic", "cam1"}).code, 0);
  ASSERT_EQ(ctl({"delete_set", "2"}).code, 0);
  const auto sets_before = entries(session() + "/sets");
  const auto trash_before = entries(session() + "/trash");

  // A client that subscribes to everything and never reads, and one that floods requests
  // without reading their replies: both must not hold up anyone else.
  ProtocolClient lazy;
  ASSERT_TRUE(lazy.connect(socket()));
  ASSERT_TRUE(lazy.send_raw(R"({"cmd":"preview","max_fps":30,"max_width":4096})"
                            "\n"));
  ProtocolClient flooder;
  ASSERT_TRUE(flooder.connect(socket()));

  std::mt19937 rng(20261214);
  auto random_bytes = [&](std::size_t n) {
    std::string s(n, ' ');
    for (char& c : s) {
      c = static_cast<char>(rng());
      if (c == '\n') c = 'x';
    }
    return s;
  };
  const std::vector<std::string> templates = {
      R"({"cmd":"delete_set","set":"../../etc"})",
      R"({"cmd":"delete_set","set":"000001/../../../etc/passwd"})",
      R"({"cmd":"delete_set","set":-1})",
      R"({"cmd":"delete_set","set":1.5})",
      R"({"cmd":"delete_set","set":[1]})",
      R"({"cmd":"delete_set","set":99999})",
      R"({"cmd":"delete_set","set":2})",  // already in trash
      R"({"cmd":"delete_set"})",
      R"({"cmd":"capture_global","check_board":"no"})",
      R"({"cmd":"capture_global","camera":"cam1"})",
      R"({"cmd":"capture_intrinsic","camera":"../cam1"})",
      R"({"cmd":"capture_intrinsic","camera":1})",
      R"({"cmd":"capture_intrinsic"})",
      R"({"cmd":"set_feature","camera":"cam1","feature":"exposure_us","value":"8000"})",
      R"({"cmd":"set_feature","camera":"cam1","feature":"ExposureTime","value":8000})",
      R"({"cmd":"set_feature","camera":"cam1","feature":"gain_db","value":1e999})",
      R"({"cmd":"set_feature","camera":"cam1","feature":"gain_db","value":-3})",
      R"({"cmd":"preview","cameras":"all"})",
      R"({"cmd":"preview","max_fps":-1})",
      R"({"cmd":"preview","max_width":1e12})",
      R"({"cmd":"rm -rf /"})",
      R"({"cmd":null})",
      R"({"cmd":["status"]})",
      R"({"id":{"a":[1,{"b":2}]},"cmd":"reboot"})",
      R"({"cmd":"status","extra":1})",
      R"({"cmd":"status")",
      R"(["cmd","status"])",
      R"(null)",
      R"(12345)",
      R"("\ud800")",
      R"({"cmd":"\u0000status"})",
  };
  constexpr int kRequests = 10000;
  constexpr int kBatch = 250;
  ProtocolClient fuzz;
  ASSERT_TRUE(fuzz.connect(socket()));
  int answered = 0;
  for (int sent = 0; sent < kRequests; sent += kBatch) {
    std::string batch;
    for (int k = 0; k < kBatch; ++k) {
      const int kind = static_cast<int>(rng() % 4);
      std::string line;
      if (kind == 0) {
        line = random_bytes(1 + rng() % 300);
      } else if (kind == 1) {
        line = templates[rng() % templates.size()];
      } else if (kind == 2) {  // a template with bytes flipped or cut
        line = templates[rng() % templates.size()];
        const std::size_t cut = rng() % line.size();
        line = line.substr(0, cut) + random_bytes(rng() % 4);
      } else {
        line = std::string(1 + rng() % 50, '[') + "{\"cmd\":" + std::string(rng() % 5, '{');
      }
      // Blank lines get no reply by design; keep one request per line.
      if (line.find_first_not_of(" \r\t") == std::string::npos) line = "?";
      batch += line + "\n";
    }
    ASSERT_TRUE(fuzz.send_raw(batch));
    for (int k = 0; k < kBatch; ++k) {
      auto reply = fuzz.read_reply(10000);
      ASSERT_TRUE(reply) << "no reply to request " << sent + k;
      ASSERT_EQ(reply->value("ok", true), false) << reply->dump();
      ASSERT_FALSE(reply->value("error", std::string()).empty());
      ++answered;
    }
    // Meanwhile the flooder piles up unread replies.
    std::string flood;
    for (int k = 0; k < 200; ++k)
      flood += R"({"cmd":"list_sets"})"
               "\n";
    flooder.send_raw(flood);
  }
  EXPECT_EQ(answered, kRequests);

  // Oversize lines: error, then the connection is closed.
  for (int k = 0; k < 5; ++k) {
    ProtocolClient big;
    ASSERT_TRUE(big.connect(socket()));
    big.send_raw(std::string(100000 + k * 1000, 'a'));
    auto reply = big.read_reply(10000);
    ASSERT_TRUE(reply);
    EXPECT_NE(reply->value("error", std::string()).find("longer than 65536 bytes"), std::string::npos);
    EXPECT_FALSE(big.read_line(5000));
    EXPECT_TRUE(big.closed());
  }

  // Another client is still served, nothing changed on disk, and capturing still works.
  ASSERT_TRUE(daemon_->running());
  ProtocolClient other;
  ASSERT_TRUE(other.connect(socket()));
  auto status = other.request({{"id", "after"}, {"cmd", "status"}});
  ASSERT_TRUE(status);
  EXPECT_EQ(status->value("ok", false), true);
  EXPECT_EQ((*status)["id"], "after");
  EXPECT_EQ((*status)["next_set_id"], 3);
  EXPECT_EQ(entries(session() + "/sets"), sets_before);
  EXPECT_EQ(entries(session() + "/trash"), trash_before);
  EXPECT_EQ(json::parse(ctl({"--json", "capture_global"}).out)["set"]["id"], 3);
}

TEST_F(DaemonTest, SigkillDuringCapturesLeavesOnlyCompleteSetsAndNumberingContinues) {
  write_rig({{"cam1", true}, {"cam2", true}, {"cam3", true}});
  std::mt19937 rng(5);
  int highest = 0;
  for (int round = 0; round < 3; ++round) {
    start_daemon();
    if (round > 0) {
      // Numbering continues after the highest id ever committed.
      auto status = json::parse(ctl({"--json", "status"}).out);
      EXPECT_EQ(status["next_set_id"].get<int>(), highest + 1) << "round " << round;
    }
    std::atomic<bool> stop{false};
    std::atomic<int> ok{0};
    std::thread capturer([&] {
      while (!stop) {
        if (ctl({"capture_global"}).code == 0) ++ok;
      }
    });
    while (ok < 2) std::this_thread::sleep_for(std::chrono::milliseconds(5));
    std::this_thread::sleep_for(std::chrono::milliseconds(rng() % 150));
    daemon_->kill();
    stop = true;
    capturer.join();
    expect_sets_whole();
    const auto ids = list_set_ids(session());
    ASSERT_FALSE(ids.empty());
    EXPECT_GE(ids.back(), highest + 2);
    highest = ids.back();
  }
  start_daemon();  // cleans temporaries left by the last kill
  for (const auto& name : entries(session() + "/sets")) {
    EXPECT_EQ(name.find(".tmp"), std::string::npos) << name;
  }
  EXPECT_EQ(json::parse(ctl({"--json", "capture_global"}).out)["set"]["id"].get<int>(), highest + 1);
  expect_sets_whole();
}

TEST_F(DaemonTest, SigtermFinishesTheSetInFlight) {
  write_rig({{"cam1", true}, {"cam2", true}});
  // Slow frames, so that the signal arrives while the set is being taken.
  for (auto& c : rig_.cameras) c.fake.latency_ms = 400;
  file_.save();
  start_daemon();
  ProtocolClient c;
  ASSERT_TRUE(c.connect(socket()));
  ASSERT_TRUE(c.send_raw(R"({"id":"last","cmd":"capture_global"})"
                         "\n"));
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  daemon_->signal(SIGTERM);
  auto reply = c.read_reply(10000);
  ASSERT_TRUE(reply);
  EXPECT_EQ(reply->value("ok", false), true) << reply->dump();
  EXPECT_EQ((*reply)["id"], "last");
  EXPECT_EQ(daemon_->wait_for(std::chrono::seconds(30)), 0) << "exit status (-1: killed after 30 s)";
  EXPECT_EQ(list_set_ids(session()), std::vector<int>{1});
  expect_sets_whole();
}

TEST_F(DaemonTest, StartupNamesAMissingCamera) {
  write_rig({{"cam1", true}, {"cam2", true}});
  rig_.cameras[1].device = (scratch_.path() / "nowhere").string();
  file_.save();
  const test::RunResult r = test::run_program({RIGCAL_ACQUIRE_BIN, "--config", config()}, scratch_.str());
  EXPECT_EQ(r.code, 1);
  EXPECT_NE((r.out + r.err).find("camera cam2"), std::string::npos) << r.out << r.err;
  EXPECT_FALSE(fs::exists(socket()));
}

TEST_F(DaemonTest, BadRigFileExitsTwoNamingTheKeyAndTheUnitDoesNotRestartOnIt) {
  write_rig({{"cam1", true}});
  std::ofstream(config(), std::ios::app) << "trigger_typo: 1\n";
  const test::RunResult r = test::run_program({RIGCAL_ACQUIRE_BIN, "--config", config()}, scratch_.str());
  EXPECT_EQ(r.code, 2) << r.out << r.err;
  EXPECT_NE((r.out + r.err).find("trigger_typo"), std::string::npos) << r.out << r.err;
  EXPECT_FALSE(fs::exists(socket()));
  const std::string unit = test::slurp(std::string(RIGCAL_SOURCE_DIR) + "/config/rigcal-acquire.service");
  EXPECT_NE(unit.find("\nRestart=on-failure"), std::string::npos);
  EXPECT_NE(unit.find("\nRestartPreventExitStatus=2\n"), std::string::npos);
}

TEST_F(DaemonTest, SecondDaemonOnTheSameSessionIsRefusedByItsLock) {
  write_rig({{"cam1", true}});
  start_daemon();
  const std::string other_socket = (scratch_.path() / "other.sock").string();
  test::ChildProcess second(
      {RIGCAL_ACQUIRE_BIN, "--config", config(), "--session", session(), "--socket", other_socket},
      (scratch_.path() / "second.log").string());
  const int code = second.wait_for(std::chrono::seconds(20));
  const std::string log = second.log();
  EXPECT_EQ(code, 1) << log;
  EXPECT_NE(log.find("session " + session() + " is in use by another rigcal-acquire (pid " +
                     std::to_string(daemon_->pid()) + ")"),
            std::string::npos)
      << log;
  EXPECT_FALSE(fs::exists(other_socket));
  EXPECT_EQ(ctl({"capture_global"}).code, 0);  // the first is unharmed
}

TEST_F(DaemonTest, FailedStartLeavesNoSessionBehind) {
  write_rig({{"cam1", true}});
  rig_.daemon.socket = (scratch_.path() / "no-such-dir" / "acq.sock").string();
  file_.save();
  const test::RunResult r = test::run_program({RIGCAL_ACQUIRE_BIN, "--config", config()}, scratch_.str());
  EXPECT_EQ(r.code, 1) << r.out << r.err;
  EXPECT_NE((r.out + r.err).find("control socket"), std::string::npos) << r.out << r.err;
  EXPECT_TRUE(entries(rig_.storage.root).empty()) << "a failed start created a session";
}

// Over Aravis's GigE Vision emulators on loopback addresses: the real protocol, a camera lost
// mid-session and coming back.
TEST_F(DaemonTest, EmulatorLostMidSessionIsRefusedByNameThenComesBack) {
  if (!test::can_run_emulators()) GTEST_SKIP() << "needs root to add 127.0.0.N addresses to lo";
  const int w = 648, h = 512;
  std::vector<std::unique_ptr<test::LoopbackAddress>> addresses;
  std::vector<std::unique_ptr<test::GvEmulator>> emulators;
  const cv::Mat board = test::drawn_board(w, h, kCols, kRows, 140, 140, 40);
  for (int k = 0; k < 2; ++k) {
    addresses.push_back(std::make_unique<test::LoopbackAddress>("127.0.0." + std::to_string(71 + k)));
    if (!addresses.back()->usable()) GTEST_SKIP() << "cannot add " << addresses.back()->address() << " to lo";
    emulators.push_back(std::make_unique<test::GvEmulator>(
        addresses.back()->address(), "H7EMU" + std::to_string(k), w, h, std::vector<cv::Mat>{board}));
    ASSERT_TRUE(emulators.back()->running());
  }
  rig_.name = "emulated";
  rig_.master = "gv1";
  for (int k = 0; k < 2; ++k) {
    CameraConfig c;
    c.name = "gv" + std::to_string(k + 1);
    c.device = "H7EMU" + std::to_string(k);
    c.backend = Backend::kAravis;
    c.width = w;
    c.height = h;
    rig_.cameras.push_back(c);
    names_.push_back(c.name);
  }
  rig_.board.cols = kCols;
  rig_.board.rows = kRows;
  rig_.board.square_mm = 25;
  rig_.trigger.timeout_ms = 1500;
  rig_.trigger.max_spread_ms = 200;
  file_.save();
  start_daemon();

  test::RunResult r = ctl({"capture_global"});
  ASSERT_EQ(r.code, 0) << r.err << daemon_->log();

  emulators[1]->stop();
  r = ctl({"capture_global"});
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("gv2"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("gv1"), std::string::npos) << r.err;
  ASSERT_TRUE(daemon_->running());
  EXPECT_EQ(ctl({"capture_intrinsic", "gv1"}).code, 0);  // the rest of the rig still works
  EXPECT_EQ(list_set_ids(session()), (std::vector<int>{1, 2}));

  emulators[1] = std::make_unique<test::GvEmulator>(addresses[1]->address(), "H7EMU1", w, h,
                                                    std::vector<cv::Mat>{board});
  bool back = false;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(40);
  while (!back && std::chrono::steady_clock::now() < deadline) {
    r = ctl({"capture_global"});
    back = r.code == 0;
    if (!back) std::this_thread::sleep_for(std::chrono::milliseconds(500));
  }
  EXPECT_TRUE(back) << r.err << daemon_->log();
  EXPECT_EQ(list_set_ids(session()), (std::vector<int>{1, 2, 3}));
  EXPECT_EQ(daemon_->terminate(), 0);
}

}  // namespace
}  // namespace rigcal
