// rigcal-app end to end: the daemon (rigcal-acquire, fake backend) replays a session rendered by
// the simulator; rigcal-app runs under Xvfb with Mesa's software OpenGL, presses its own capture
// button (--capture-after) and saves a screenshot. The screenshot must show every camera tile
// with the board overlay, and the captured set must be in the daemon's session on disk.
// The Doctor tab shows the report of the control protocol's doctor request; the Guidance tab the
// daemon's live uncertainty, and the suggested pose as an outline on the tiles.

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "rigcal/app/control_client.h"
#include "rigcal/app/daemon_state.h"
#include "rigcal/app/guidance.h"
#include "rigcal/calib/formats/session.h"
#include "support/child_process.h"
#include "support/daemon_process.h"
#include "support/scratch_dir.h"

namespace fs = std::filesystem;

namespace {

const std::string kDaemon = std::string(RIGCAL_BINARY_DIR) + "/acquire/rigcal-acquire";
const std::string kApp = std::string(RIGCAL_BINARY_DIR) + "/app/rigcal-app";
const std::string kSim = std::string(RIGCAL_BINARY_DIR) + "/calib/rigcal-sim";
const char* kCameras[] = {"cam1", "cam2", "cam3", "cam4"};

std::string rig_yaml(const std::string& backend_lines, const fs::path& dir) {
  std::ostringstream y;
  y << "rig:\n  name: apptest\n  master: cam1\ncameras:\n";
  const char* sides[] = {"front", "front", "back", "back"};
  for (int k = 0; k < 4; ++k) {
    y << "  - name: " << kCameras[k] << "\n    side: " << sides[k] << "\n    image_size: [640, 512]\n"
      << backend_lines;
  }
  y << "board:\n  inner_corners: [9, 6]\n  square_mm: 20\n  glass:\n    thickness_mm: 4\n"
    << "trigger:\n  mode: software\n  timeout_ms: 2000\n  max_spread_ms: 1000\n"
    << "storage:\n  root: " << (dir / "sessions").string() << "\n"
    << "daemon:\n  socket: " << (dir / "acquire.sock").string() << "\n";
  return y.str();
}

void write_file(const fs::path& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
  ASSERT_TRUE(out.good()) << path;
}

using rigcal::test::ChildProcess;

// The GUI under xvfb-run in a process group of its own (Xvfb goes with it), with software OpenGL.
const rigcal::test::ChildOptions kGui{{"LIBGL_ALWAYS_SOFTWARE=1"}, true};

// rigcal-acquire on the rig file that rig_yaml wrote into `dir`.
rigcal::test::DaemonLaunch daemon_on(const fs::path& rig, const fs::path& dir) {
  return {kDaemon, rig.string(), (dir / "acquire.sock").string(), (dir / "daemon.log").string()};
}

// The GUI's own client, started and connected to the daemon (up already), within 10 s.
bool connect(rigcal::app::ControlClient& client) {
  client.start();
  for (int i = 0; i < 200 && !client.connected(); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  return client.connected();
}

std::string read_text(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

rigcal::app::Reply ask(rigcal::app::ControlClient& client, const nlohmann::json& command) {
  auto future = client.request(command);
  return future.get();
}

// The suggested outline's colour (kSuggestionColour (255, 130, 0), camera_tile.h) in a BGR image.
cv::Mat outline_colour(const cv::Mat& bgr) {
  cv::Mat m;
  cv::inRange(bgr, cv::Scalar(0, 100, 230), cv::Scalar(60, 160, 255), m);
  return m;
}

// Points sampled along the outline's edges (full-resolution pixels of a `full_width` wide image,
// mapped into the tile's rectangle) that lie inside the tile, and how many of them have the
// outline colour within 3 px.
std::pair<int, int> outline_drawn(const cv::Mat& mask, const cv::Rect& tile,
                                  const std::vector<cv::Point2d>& outline, int full_width) {
  const double s = static_cast<double>(tile.width) / full_width;
  int sampled = 0;
  int hit = 0;
  for (std::size_t k = 0; k < outline.size(); ++k) {
    const cv::Point2d a = outline[k];
    const cv::Point2d b = outline[(k + 1) % outline.size()];
    for (int t = 1; t < 20; ++t) {
      const cv::Point2d f = a + (b - a) * (t / 20.0);
      const cv::Point p(tile.x + static_cast<int>(std::lround((f.x + 0.5) * s)),
                        tile.y + static_cast<int>(std::lround((f.y + 0.5) * s)));
      const cv::Rect near(p.x - 3, p.y - 3, 7, 7);
      if ((near & tile) != near) continue;
      ++sampled;
      if (cv::countNonZero(mask(near)) > 0) ++hit;
    }
  }
  return {sampled, hit};
}

cv::Rect tile_rect(const nlohmann::json& layout, const std::string& camera) {
  const auto& r = layout.at("tiles").at(camera);
  return cv::Rect(cv::Point(r[0].get<int>(), r[1].get<int>()), cv::Point(r[2].get<int>(), r[3].get<int>()));
}

}  // namespace

TEST(RigcalApp, CapturesThroughTheGuiAndShowsEveryTileWithItsOverlay) {
  ASSERT_TRUE(fs::exists(kDaemon)) << "the daemon " << kDaemon
                                   << " is not built: this test needs rigcal-acquire";
  ASSERT_TRUE(fs::exists(kApp)) << kApp << " is not built";
  ASSERT_TRUE(fs::exists(kSim)) << kSim << " is not built";
  const rigcal::test::ScratchDir scratch("app-test");
  const fs::path dir = scratch.path();

  // The recording the fake cameras replay: global sets only, so that every camera's n-th frame
  // shows the same board pose.
  write_file(dir / "sim_rig.yaml", rig_yaml("    device: unused\n    backend: fake\n", dir));
  {
    ChildProcess sim(
        {kSim, "render", "--rig", (dir / "sim_rig.yaml").string(), "--out", (dir / "replay").string(),
         "--sets", "3", "--intrinsic-sets", "0", "--seed", "7", "--threads", "2"},
        (dir / "sim.log").string());
    ASSERT_EQ(sim.wait_for(std::chrono::seconds(120)), 0) << read_text((dir / "sim.log").string());
  }
  ASSERT_EQ(rigcal::list_set_ids((dir / "replay").string()).size(), 3u);

  const fs::path rig = dir / "rig.yaml";
  write_file(rig, rig_yaml("    device: " + (dir / "replay").string() + "\n    backend: fake\n", dir));
  rigcal::test::DaemonProcess daemon(daemon_on(rig, dir));
  ASSERT_TRUE(daemon.up()) << daemon.failure();
  rigcal::app::ControlClient client(daemon.socket());
  ASSERT_TRUE(connect(client)) << "the GUI's client never connected to " << daemon.socket() << ":\n"
                               << daemon.log();
  const rigcal::app::Reply before = ask(client, {{"cmd", "list_sets"}});
  ASSERT_TRUE(before.ok) << before.error;
  ASSERT_TRUE(before.body["sets"].empty()) << "a fresh session has no sets";

  const fs::path shot = dir / "shot.png";
  ChildProcess app(
      {"xvfb-run", "-a", "-s", "-screen 0 1600x1000x24", kApp, "--config", rig.string(), "--screenshot",
       shot.string(), "--frames", "30", "--capture-after", "20", "--timeout", "90", "--max-fps", "30"},
      (dir / "app.log").string(), kGui);
  ASSERT_TRUE(app.started());
  const int app_status = app.wait_for(std::chrono::seconds(150));
  const std::string app_log = read_text(dir / "app.log");
  ASSERT_EQ(app_status, 0) << "rigcal-app failed:\n"
                           << app_log << "\ndaemon:\n"
                           << read_text(dir / "daemon.log");
  EXPECT_NE(app_log.find("captured"), std::string::npos) << app_log;
  // One set is too few for the live estimate: the Guidance tab (the first) has the daemon's reason.
  EXPECT_NE(app_log.find("rigcal-app: guidance: waiting, "), std::string::npos) << app_log;

  // The set the GUI captured is in the session, on disk, with a frame of every camera.
  const rigcal::app::Reply status = ask(client, {{"cmd", "status"}});
  ASSERT_TRUE(status.ok) << status.error;
  const std::string session = status.body.value("session", std::string());
  const std::vector<int> ids = rigcal::list_set_ids(session);
  ASSERT_EQ(ids.size(), 1u) << "exactly the one set the GUI captured, in " << session;
  const rigcal::SetRecord set =
      rigcal::load_set_record((fs::path(session) / "sets" / rigcal::set_dir_name(ids[0])).string());
  EXPECT_EQ(set.kind, rigcal::SetKind::kGlobal);
  ASSERT_EQ(set.frames.size(), 4u);
  for (const rigcal::FrameRecord& f : set.frames) {
    EXPECT_TRUE(fs::exists(fs::path(session) / "sets" / rigcal::set_dir_name(ids[0]) / f.file)) << f.file;
  }

  // The screenshot: every tile drawn where the layout says, with an image (not flat) and the
  // found-board overlay (pure green corners, the yellow origin ring) over a grey image.
  const cv::Mat img = cv::imread(shot.string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(img.empty()) << shot;
  EXPECT_EQ(img.cols, 1600);
  EXPECT_EQ(img.rows, 1000);
  cv::Scalar mean, sd;
  cv::meanStdDev(img, mean, sd);
  EXPECT_GT(sd[0] + sd[1] + sd[2], 30.0) << "the screenshot is nearly uniform";
  const nlohmann::json layout = nlohmann::json::parse(read_text(shot.string() + ".json"));
  for (const char* cam : kCameras) {
    SCOPED_TRACE(cam);
    ASSERT_TRUE(layout["tiles"].contains(cam)) << layout.dump();
    const auto& r = layout["tiles"][cam];
    const cv::Rect rect(cv::Point(r[0].get<int>(), r[1].get<int>()),
                        cv::Point(r[2].get<int>(), r[3].get<int>()));
    ASSERT_GT(rect.area(), 100 * 80);
    const cv::Mat tile = img(rect & cv::Rect(0, 0, img.cols, img.rows));
    cv::Mat gray;
    cv::cvtColor(tile, gray, cv::COLOR_BGR2GRAY);
    cv::Scalar tm, ts;
    cv::meanStdDev(gray, tm, ts);
    EXPECT_GT(ts[0], 20.0) << "the tile shows no image";
    cv::Mat green, yellow;
    cv::inRange(tile, cv::Scalar(0, 200, 0), cv::Scalar(60, 255, 60), green);
    cv::inRange(tile, cv::Scalar(0, 190, 220), cv::Scalar(60, 240, 255), yellow);
    EXPECT_GT(cv::countNonZero(green), 9 * 6 * 5) << "no green corner overlay";
    EXPECT_GT(cv::countNonZero(yellow), 20) << "no origin marker";
  }
}

// The Doctor tab: the GUI asks the daemon for rigcal-doctor's report (the control protocol's
// doctor request) and shows it; its counts are those of the same request sent directly.
TEST(RigcalApp, DoctorTabShowsTheDaemonsReport) {
  ASSERT_TRUE(fs::exists(kDaemon)) << kDaemon << " is not built";
  ASSERT_TRUE(fs::exists(kApp)) << kApp << " is not built";
  const rigcal::test::ScratchDir scratch("app-doctor");
  const fs::path dir = scratch.path();
  fs::create_directories(dir / "frames");
  for (int k = 0; k < 2; ++k) {
    cv::Mat noise(512, 640, CV_8UC1);
    cv::randu(noise, 0, 256);
    cv::imwrite((dir / "frames" / ("f" + std::to_string(k) + ".png")).string(), noise);
  }
  const fs::path rig = dir / "rig.yaml";
  write_file(rig, rig_yaml("    device: " + (dir / "frames").string() + "\n    backend: fake\n", dir));
  rigcal::test::DaemonProcess daemon(daemon_on(rig, dir));
  ASSERT_TRUE(daemon.up()) << daemon.failure();
  rigcal::app::ControlClient client(daemon.socket());
  ASSERT_TRUE(connect(client)) << "the GUI's client never connected to " << daemon.socket() << ":\n"
                               << daemon.log();
  const rigcal::app::Reply direct = ask(client, {{"cmd", "doctor"}});
  ASSERT_TRUE(direct.ok) << direct.error;
  const rigcal::app::DoctorResult expected = rigcal::app::parse_doctor(direct.body);
  ASSERT_FALSE(expected.checks.empty());

  const fs::path shot = dir / "doctor.png";
  ChildProcess app({"xvfb-run", "-a", "-s", "-screen 0 1600x1000x24", kApp, "--config", rig.string(),
                    "--screenshot", shot.string(), "--frames", "10", "--tab", "doctor", "--doctor-after", "2",
                    "--timeout", "90", "--max-fps", "30"},
                   (dir / "app.log").string(), kGui);
  ASSERT_TRUE(app.started());
  const int app_status = app.wait_for(std::chrono::seconds(150));
  const std::string app_log = read_text(dir / "app.log");
  ASSERT_EQ(app_status, 0) << app_log << "\ndaemon:\n" << read_text(dir / "daemon.log");
  const std::string counts = "rigcal-app: doctor: " + std::to_string(expected.errors) + " errors, " +
                             std::to_string(expected.warnings) + " warnings, " +
                             std::to_string(expected.checks.size()) + " checks";
  EXPECT_NE(app_log.find(counts), std::string::npos) << counts << "\n" << app_log;

  // The side panel shows the lines in their verdicts' colours: ok lines green (0.4, 1, 0.4),
  // errors red (1, 0.35, 0.35).
  const cv::Mat img = cv::imread(shot.string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(img.empty()) << shot;
  // The side panel: right of the camera tiles (62 % of the width, app.cc), above the status bar.
  const cv::Mat side = img(cv::Rect(img.cols * 62 / 100, 0, img.cols * 38 / 100, img.rows * 9 / 10));
  cv::Mat green, red;
  cv::inRange(side, cv::Scalar(80, 230, 80), cv::Scalar(120, 255, 120), green);
  cv::inRange(side, cv::Scalar(70, 70, 230), cv::Scalar(110, 110, 255), red);
  EXPECT_GT(cv::countNonZero(green), 30) << "no ok line drawn";
  if (expected.errors > 0) {
    EXPECT_GT(cv::countNonZero(red), 30) << "no error line drawn";
  }
}

// The Guidance tab end to end: the daemon solves the live estimate after every captured set and
// publishes the 1 sigma figures and a suggested next pose; the GUI shows them against the rig
// file's targets and draws the suggested pose's outline on the tiles of the cameras that would
// see it (and on no other), mapped from full-resolution pixels to the shrunk preview.
TEST(RigcalApp, GuidanceTabShowsTheLiveSigmaAndTheSuggestedOutlineOnTheTiles) {
  ASSERT_TRUE(fs::exists(kDaemon)) << kDaemon << " is not built";
  ASSERT_TRUE(fs::exists(kApp)) << kApp << " is not built";
  ASSERT_TRUE(fs::exists(kSim)) << kSim << " is not built";
  const rigcal::test::ScratchDir scratch("app-guidance");
  const fs::path dir = scratch.path();
  constexpr int kSets = 5;
  write_file(dir / "sim_rig.yaml", rig_yaml("    device: unused\n    backend: fake\n", dir));
  {
    ChildProcess sim(
        {kSim, "render", "--rig", (dir / "sim_rig.yaml").string(), "--out", (dir / "replay").string(),
         "--sets", std::to_string(kSets), "--intrinsic-sets", "0", "--seed", "11", "--threads", "2"},
        (dir / "sim.log").string());
    ASSERT_EQ(sim.wait_for(std::chrono::seconds(120)), 0) << read_text((dir / "sim.log").string());
  }
  // Targets no handful of sets reaches: the panel must say what holds the session back.
  const fs::path rig = dir / "rig.yaml";
  write_file(rig, rig_yaml("    device: " + (dir / "replay").string() + "\n    backend: fake\n", dir) +
                      "quality:\n  target_sigma_mm: 0.0001\n  target_sigma_deg: 0.00001\n");
  rigcal::test::DaemonProcess daemon(daemon_on(rig, dir));
  ASSERT_TRUE(daemon.up()) << daemon.failure();
  rigcal::app::ControlClient client(daemon.socket());
  ASSERT_TRUE(connect(client)) << "the GUI's client never connected to " << daemon.socket() << ":\n"
                               << daemon.log();
  for (int k = 0; k < kSets; ++k) {
    const rigcal::app::Reply r = ask(client, {{"cmd", "capture_global"}});
    ASSERT_TRUE(r.ok) << r.error;
  }
  // The live estimate runs beside the daemon's work: wait until it has taken every set and
  // published the suggestions that follow the figures (the global one, then the intrinsic ones).
  rigcal::app::Guidance expected;
  nlohmann::json raw;
  for (int i = 0; i < 600; ++i) {
    const rigcal::app::Reply s = ask(client, {{"cmd", "status"}});
    ASSERT_TRUE(s.ok) << s.error;
    ASSERT_TRUE(s.body.contains("guidance")) << "the daemon publishes no guidance: " << s.body.dump();
    raw = s.body["guidance"];
    expected = rigcal::app::parse_guidance(raw);
    if (expected.global_sets == kSets && expected.state != rigcal::app::GuidanceState::kSolving &&
        (expected.state != rigcal::app::GuidanceState::kSolved ||
         (expected.suggestion && !expected.intrinsic_suggestions.empty()))) {
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  ASSERT_EQ(expected.state, rigcal::app::GuidanceState::kSolved) << expected.message << "\n"
                                                                 << read_text(dir / "daemon.log");
  ASSERT_EQ(expected.global_sets, kSets);
  ASSERT_TRUE(expected.has_targets);
  ASSERT_FALSE(expected.enough);
  ASSERT_FALSE(expected.limiting.empty());
  ASSERT_TRUE(expected.suggestion) << "no suggested pose after " << kSets << " sets: " << raw.dump();
  ASSERT_FALSE(expected.suggestion->outline.empty());

  // Previews at half the width: the outline must be scaled from full resolution.
  const fs::path shot = dir / "guidance.png";
  ChildProcess app({"xvfb-run",    "-a",
                    "-s",          "-screen 0 1600x1000x24",
                    kApp,          "--config",
                    rig.string(),  "--screenshot",
                    shot.string(), "--frames",
                    "20",          "--tab",
                    "guidance",    "--preview-width",
                    "320",         "--auto-capture-after",
                    "5",           "--timeout",
                    "90",          "--max-fps",
                    "30"},
                   (dir / "app.log").string(), kGui);
  ASSERT_TRUE(app.started());
  const int app_status = app.wait_for(std::chrono::seconds(150));
  const std::string app_log = read_text(dir / "app.log");
  ASSERT_EQ(app_status, 0) << app_log << "\ndaemon:\n" << read_text(dir / "daemon.log");
  std::string on;
  for (const auto& [camera, outline] : expected.suggestion->outline) on += " " + camera;
  const std::string line = "rigcal-app: guidance: solved, " + std::to_string(kSets) +
                           " global + 0 intrinsic sets, limiting " + expected.limiting +
                           ", next pose on:" + on;
  EXPECT_NE(app_log.find(line), std::string::npos) << line << "\n" << app_log;
  // The toggle reached the daemon.
  EXPECT_NE(app_log.find("rigcal-app: auto-capture: on"), std::string::npos) << app_log;
  const rigcal::app::Reply after = ask(client, {{"cmd", "status"}});
  ASSERT_TRUE(after.ok) << after.error;
  EXPECT_TRUE(rigcal::app::parse_auto_capture(after.body.at("auto_capture")).enabled);

  const cv::Mat img = cv::imread(shot.string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(img.empty()) << shot;
  const nlohmann::json layout = nlohmann::json::parse(read_text(shot.string() + ".json"));
  const cv::Mat mask = outline_colour(img);
  for (const char* cam : kCameras) {
    SCOPED_TRACE(cam);
    ASSERT_TRUE(layout["tiles"].contains(cam)) << layout.dump();
    const cv::Rect rect = tile_rect(layout, cam);
    const auto it = expected.suggestion->outline.find(cam);
    if (it == expected.suggestion->outline.end()) {
      EXPECT_EQ(cv::countNonZero(mask(rect)), 0) << "an outline on a camera that would not see the pose";
      continue;
    }
    // Along every edge of the outline (where it lies inside the image), the outline colour.
    const auto [sampled, hit] = outline_drawn(mask, rect, it->second, 640);
    ASSERT_GT(sampled, 20) << "the outline lies outside the image";
    EXPECT_GE(hit, sampled * 9 / 10) << hit << " of " << sampled << " points of the outline drawn";
  }
  // The side panel (right of the tiles, above the status bar): the not-met colour (NOT YET and
  // the figures above their targets), kNotMetColour (1, 0.6, 0.2).
  const cv::Mat side = img(cv::Rect(img.cols * 62 / 100, 0, img.cols * 38 / 100, img.rows * 9 / 10));
  cv::Mat not_met;
  cv::inRange(side, cv::Scalar(30, 140, 240), cv::Scalar(70, 165, 255), not_met);
  EXPECT_GT(cv::countNonZero(not_met), 100) << "no figure above its target shown";

  // Intrinsic capture mode for a camera: its intrinsic suggestion, on its tile only.
  const rigcal::app::PoseSuggestionView* intrinsic = nullptr;
  for (const auto& i : expected.intrinsic_suggestions) {
    if (!intrinsic && i.outline.count(i.camera)) intrinsic = &i;
  }
  ASSERT_NE(intrinsic, nullptr) << "no intrinsic suggestion with an outline: " << raw.dump();
  const fs::path ishot = dir / "intrinsic.png";
  ChildProcess iapp({"xvfb-run",
                     "-a",
                     "-s",
                     "-screen 0 1600x1000x24",
                     kApp,
                     "--config",
                     rig.string(),
                     "--screenshot",
                     ishot.string(),
                     "--frames",
                     "20",
                     "--tab",
                     "guidance",
                     "--preview-width",
                     "320",
                     "--intrinsic",
                     intrinsic->camera,
                     "--timeout",
                     "90",
                     "--max-fps",
                     "30"},
                    (dir / "iapp.log").string(), kGui);
  ASSERT_TRUE(iapp.started());
  ASSERT_EQ(iapp.wait_for(std::chrono::seconds(150)), 0) << read_text(dir / "iapp.log");
  EXPECT_NE(read_text(dir / "iapp.log").find("next pose on: " + intrinsic->camera + "\n"), std::string::npos)
      << read_text(dir / "iapp.log");
  const cv::Mat iimg = cv::imread(ishot.string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(iimg.empty()) << ishot;
  const nlohmann::json ilayout = nlohmann::json::parse(read_text(ishot.string() + ".json"));
  const cv::Mat imask = outline_colour(iimg);
  for (const char* cam : kCameras) {
    SCOPED_TRACE(std::string("intrinsic mode, ") + cam);
    const cv::Rect rect = tile_rect(ilayout, cam);
    if (cam != intrinsic->camera) {
      EXPECT_EQ(cv::countNonZero(imask(rect)), 0) << "an intrinsic outline on another camera's tile";
      continue;
    }
    const auto [sampled, hit] = outline_drawn(imask, rect, intrinsic->outline.at(cam), 640);
    ASSERT_GT(sampled, 20) << "the outline lies outside the image";
    EXPECT_GE(hit, sampled * 9 / 10) << hit << " of " << sampled << " points of the outline drawn";
  }
}

// Auto-capture through the GUI: the box ticked, the daemon takes the board held still (a
// recording of one pose) once, and the GUI announces that capture in its status bar and log with
// the daemon's text.
TEST(RigcalApp, AnnouncesTheAutoCaptureItTurnedOn) {
  ASSERT_TRUE(fs::exists(kDaemon)) << kDaemon << " is not built";
  ASSERT_TRUE(fs::exists(kApp)) << kApp << " is not built";
  ASSERT_TRUE(fs::exists(kSim)) << kSim << " is not built";
  const rigcal::test::ScratchDir scratch("app-auto");
  const fs::path dir = scratch.path();
  write_file(dir / "sim_rig.yaml", rig_yaml("    device: unused\n    backend: fake\n", dir));
  {
    ChildProcess sim(
        {kSim, "render", "--rig", (dir / "sim_rig.yaml").string(), "--out", (dir / "replay").string(),
         "--sets", "1", "--intrinsic-sets", "0", "--seed", "5", "--threads", "2"},
        (dir / "sim.log").string());
    ASSERT_EQ(sim.wait_for(std::chrono::seconds(120)), 0) << read_text((dir / "sim.log").string());
  }
  const fs::path rig = dir / "rig.yaml";
  write_file(rig, rig_yaml("    device: " + (dir / "replay").string() + "\n    backend: fake\n", dir));
  rigcal::test::DaemonProcess daemon(daemon_on(rig, dir));
  ASSERT_TRUE(daemon.up()) << daemon.failure();
  rigcal::app::ControlClient client(daemon.socket());
  ASSERT_TRUE(connect(client)) << "the GUI's client never connected to " << daemon.socket() << ":\n"
                               << daemon.log();

  const fs::path shot = dir / "auto.png";
  ChildProcess app({"xvfb-run", "-a", "-s", "-screen 0 1600x1000x24", kApp, "--config", rig.string(),
                    "--screenshot", shot.string(), "--frames", "10", "--auto-capture-after", "2",
                    "--wait-auto-captures", "1", "--timeout", "90", "--max-fps", "30"},
                   (dir / "app.log").string(), kGui);
  ASSERT_TRUE(app.started());
  const int app_status = app.wait_for(std::chrono::seconds(150));
  const std::string app_log = read_text(dir / "app.log");
  ASSERT_EQ(app_status, 0) << app_log << "\ndaemon:\n" << read_text(dir / "daemon.log");

  // Exactly the one set the still board gave, announced with its id.
  const rigcal::app::Reply status = ask(client, {{"cmd", "status"}});
  ASSERT_TRUE(status.ok) << status.error;
  const std::vector<int> ids = rigcal::list_set_ids(status.body.value("session", std::string()));
  ASSERT_EQ(ids.size(), 1u) << app_log;
  const std::string announced = "rigcal-app: 1 auto-captures announced, the last: ";
  const std::size_t at = app_log.find(announced);
  ASSERT_NE(at, std::string::npos) << app_log;
  const std::string rest =
      app_log.substr(at + announced.size(), app_log.find('\n', at) - at - announced.size());
  EXPECT_NE(rest.find("global set " + std::to_string(ids[0])), std::string::npos) << rest;
  EXPECT_NE(app_log.find("[info] auto-capture: auto-captured"), std::string::npos) << "no log line:\n"
                                                                                   << app_log;

  // The status bar (the bottom tenth) shows it in the announcement's green (0.4, 1, 0.4), which
  // no other status-bar text uses.
  const cv::Mat img = cv::imread(shot.string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(img.empty()) << shot;
  const cv::Mat bar = img(cv::Rect(0, img.rows * 9 / 10, img.cols, img.rows / 10));
  cv::Mat green;
  cv::inRange(bar, cv::Scalar(90, 240, 90), cv::Scalar(115, 255, 115), green);
  EXPECT_GT(cv::countNonZero(green), 50) << "no announcement in the status bar";
}
