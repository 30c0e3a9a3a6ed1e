// The report in a real browser: headless Chromium (Debian's chromium) opens a report written from
// a rig of known figures that has every kind of plot, and reads back what the page's script says
// it did (report.js: on <body> data-errors, data-plots-drawn and, with ?check, data-worst-hover;
// on each plot container data-drawn and data-ink, its coloured pixels): no script error, every
// plot drawn over its PNG with data in it, and the hover text of the worst corner naming its set,
// camera, corner and residual. The screenshot goes to the test's output directory
// (BUILD/tests/calib/report_browser_test-output/). A page with a script error and a broken plot is caught.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <future>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <random>
#include <regex>
#include <string>
#include <vector>

#include "rigcal/calib/formats/atomic_file.h"
#include "rigcal/calib/geometry/pose.h"
#include "rigcal/calib/pipeline/report.h"

namespace rigcal {
namespace {

namespace fs = std::filesystem;

const fs::path kOut = RIGCAL_BINARY_DIR "/tests/calib/report_browser_test-output";

// The worst corner: back1's corner 17 in set 4, 0.74 px off where the others scatter 0.05 px.
constexpr int kWorstSet = 4, kWorstCamera = 2, kWorstCorner = 17;
const Eigen::Vector2d kWorstResidual(0.61, -0.42);

// Three cameras (two in front of the glass, one behind it, facing them), six global sets of a
// 9 x 6 board tilted in turn, every corner's residual drawn from N(0, 0.05 px), two outliers, and
// every optional section: the 3D acceptance test, the uncertainty maps, validation, comparison.
ReportInput every_plot() {
  ReportInput in;
  CalibrationResult& cal = in.calibration;
  cal.master = "front1";
  cal.refractive_index = {1.5, 0.001, true};
  cal.inputs.session = (kOut / "session").string();
  const char* names[] = {"front1", "front2", "back1"};
  for (int k = 0; k < 3; ++k) {
    CameraCalibration c;
    c.name = names[k];
    c.side = k < 2 ? Side::kFront : Side::kBack;
    c.width = 1280;
    c.height = 960;
    c.K << 1500, 0, 640, 0, 1500, 480, 0, 0, 1;
    if (k == 1) c.t_mm = Eigen::Vector3d(-200, 0, 0);
    if (k == 2) {
      c.R = angle_axis_to_rotation(Eigen::Vector3d(0, M_PI, 0));
      c.t_mm = Eigen::Vector3d(100, 0, 800);
    }
    cal.cameras.push_back(c);
  }
  std::mt19937 random(7);
  std::normal_distribution<double> noise(0, 0.05);
  for (int id = 1; id <= 6; ++id) {
    SetResult s;
    s.id = id;
    s.board_R = angle_axis_to_rotation(Eigen::Vector3d(0.3 * std::sin(id), 0.3 * std::cos(id), 0.1 * id));
    s.board_t_mm = Eigen::Vector3d(-20 + 10 * id, -40, 400);
    s.rms_px = 0.05;
    s.count = 3 * 54;
    cal.sets.push_back(s);
    cal.inputs.set_ids.push_back(id);
    for (int cam = 0; cam < 3; ++cam) {
      const fs::path image = kOut / "session" / "sets" / ("00000" + std::to_string(id)) /
                             ("cam" + std::to_string(cam + 1) + ".png");
      in.images.push_back({id, cam, image.string()});
      for (int corner = 0; corner < 54; ++corner) {
        ResidualSample r;
        r.set_id = id;
        r.camera = cam;
        r.corner = corner;
        r.pixel = Eigen::Vector2d(200 + 100 * (corner % 9) + 15 * id, 150 + 110 * (corner / 9) + 10 * id);
        r.before = Eigen::Vector2d(0.8 + noise(random), -0.3 + noise(random));
        r.after = Eigen::Vector2d(noise(random), noise(random));
        r.outlier = cam == 1 && id == 2 && (corner == 5 || corner == 40);
        if (r.outlier) r.after = Eigen::Vector2d(2.5, -1.5);
        if (id == kWorstSet && cam == kWorstCamera && corner == kWorstCorner) r.after = kWorstResidual;
        in.samples.push_back(r);
      }
    }
  }
  in.board_cols = 9;
  in.board_rows = 6;
  in.square_mm = 20;
  in.quality_verdict = "passed";
  in.intrinsic_corners.resize(3);
  for (int k = 0; k < 200; ++k) in.intrinsic_corners[0].push_back(Eigen::Vector2d(6.4 * k, 4.8 * k));
  Validation3dResult v;
  v.figures.pairs = {{"front1", "front2", {6, 2000, {0.004, 0.02, 0.0035}, {0.008, 0.03, 0.007}}}};
  v.figures.all = v.figures.pairs[0].figures;
  v.all = {{20, 60, 100, 140}, {0.003, 0.004, 0.0045, 0.005}, {0.0028, 0.0035, 0.004, 0.0048}};
  in.validation_3d = v;
  ReportInput::PairMaps maps{"front1", "front2", {}, {}};
  for (double offset : {-10.0, 0.0, 10.0}) {
    Eigen::MatrixXd sigma(6, 8);
    for (int r = 0; r < 6; ++r)
      for (int c = 0; c < 8; ++c) sigma(r, c) = 0.01 + 0.001 * (r + c) + 1e-4 * offset;
    sigma(0, 0) = std::nan("");  // not seen by both
    maps.planes.push_back({Pose{}, -50, 150, -50, 100, sigma});
    maps.offsets_mm.push_back(offset);
  }
  in.pair_maps = {maps};
  in.projection_maps = {Eigen::MatrixXd::Constant(6, 8, 0.04), Eigen::MatrixXd(), Eigen::MatrixXd()};
  in.projection_maps[0](2, 3) = 0.09;
  in.projection_distance_mm = {400, 400, 400};
  CrossValidation cv;
  cv.folds = 3;
  cv.spread_dof = 12;
  cv.cameras.resize(3);
  for (int k = 0; k < 3; ++k) {
    cv.cameras[k].in_sample.rms_px = 0.05;
    cv.cameras[k].held_out.rms_px = 0.055 + 0.002 * k;
    cv.cameras[k].spread_ratio = k == 0 ? 0 : 0.9 + 0.2 * k;
  }
  in.validation = cv;
  CalibrationDifference d;
  for (int k = 0; k < 3; ++k) {
    CameraDifference c;
    c.name = names[k];
    c.chi2 = k == 0 ? 0 : 4.0 * k;
    c.dof = k == 0 ? 0 : 6;
    d.cameras.push_back(c);
  }
  in.comparison = d;
  in.comparison_path = "other/calibration.yaml";
  return in;
}

// Chromium as a closed machine needs it: as root, no sandbox; the networking it does by itself
// off, or its refused connections stall it; a fresh profile of its own.
std::string chromium(const fs::path& dir) {
  fs::remove_all(dir / "profile");
  return std::string("timeout 60 ") + RIGCAL_CHROMIUM +
         " --headless --no-sandbox --disable-gpu --disable-quic --no-first-run"
         " --disable-background-networking --disable-component-update --disable-sync --hide-scrollbars"
         " --user-data-dir='" +
         (dir / "profile").string() + "'";
}

// What Chromium made of a page: its DOM once the scripts ran (with ?check, so that report.js
// counts each plot's coloured pixels), or the command that failed.
struct Opened {
  std::string dom;
  std::string failed;
};

// Opens `page` in Chromium with the files of the run in `dir`; `screenshot` non-empty: the top of
// the page as a PNG there.
Opened open_in_chromium(const fs::path& page, const fs::path& dir, const fs::path& screenshot = {}) {
  fs::create_directories(dir);
  const fs::path dom = dir / "dom.html";
  std::string command = chromium(dir) + " --dump-dom";
  if (!screenshot.empty()) command += " --window-size=1400,2200 --screenshot='" + screenshot.string() + "'";
  command += " 'file://" + page.string() + "?check' > '" + dom.string() + "' 2> '" +
             (dir / "chromium.log").string() + "'";
  if (std::system(command.c_str()) != 0) return {"", command + "\nsee " + (dir / "chromium.log").string()};
  return {read_file(dom.string()), ""};
}

// The report with a script error and a plot of a kind report.js does not know.
std::string broken(std::string html) {
  const std::size_t lines = html.find("\"kind\":\"lines\"");
  if (lines == std::string::npos) throw std::runtime_error("the report has no line plot to break");
  html.replace(lines, 14, "\"kind\":\"nosuch\"");
  html.replace(html.rfind("</body>"), 7, "<script>rigcalNoSuchFunction();</script></body>");
  return html;
}

// The attributes of the first element `open` ("<body", "<div class=\"plot\"") at or after `from`.
std::map<std::string, std::string> attributes(const std::string& html, const std::string& open,
                                              std::size_t from) {
  std::map<std::string, std::string> out;
  const std::size_t at = html.find(open, from);
  if (at == std::string::npos) return out;
  const std::string tag = html.substr(at, html.find('>', at) - at);
  const std::regex attribute("([a-z-]+)=\"([^\"]*)\"");
  for (auto m = std::sregex_iterator(tag.begin(), tag.end(), attribute); m != std::sregex_iterator(); ++m) {
    out[(*m)[1]] = (*m)[2];
  }
  return out;
}

// Every plot container after the page's head (the head's script text names them too).
std::vector<std::map<std::string, std::string>> plot_containers(const std::string& html) {
  std::vector<std::map<std::string, std::string>> out;
  const std::string open = "<div class=\"plot\"";
  for (std::size_t at = html.find(open, html.find("</head>")); at != std::string::npos;
       at = html.find(open, at + 1)) {
    out.push_back(attributes(html, open, at));
  }
  return out;
}

// The report and its broken copy, opened at once: most of a browser's start is waiting.
class ReportInBrowser : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    fs::remove_all(kOut);
    fs::create_directories(kOut / "broken");
    index_ = write_report(every_plot(), (kOut / "report").string());
    write_file_atomically((kOut / "broken" / "index.html").string(), broken(read_file(index_)));
    auto page = std::async(std::launch::async, open_in_chromium, fs::path(index_), kOut / "every-plot",
                           kOut / "report.png");
    auto broken_page = std::async(std::launch::async, open_in_chromium, kOut / "broken" / "index.html",
                                  kOut / "broken", fs::path());
    page_ = page.get();
    broken_ = broken_page.get();
  }
  static inline std::string index_;
  static inline Opened page_, broken_;
};

TEST_F(ReportInBrowser, EveryPlotDrawsWithoutAScriptError) {
  const std::vector<std::map<std::string, std::string>> written = plot_containers(read_file(index_));
  // The acceptance test, a pair's maps and a camera's, --validate, --compare, the rig, five per camera.
  ASSERT_EQ(written.size(), 1u + 2u + 1u + 1u + 1u + 3u * 5u);
  ASSERT_EQ(page_.failed, "");
  const std::string& dom = page_.dom;
  const std::map<std::string, std::string> body = attributes(dom, "<body", dom.find("</head>"));
  EXPECT_EQ(body.count("data-report") ? body.at("data-report") : "", "done") << "report.js did not finish";
  EXPECT_EQ(body.count("data-errors") ? body.at("data-errors") : "none stated", "");
  EXPECT_EQ(body.count("data-plots-drawn") ? body.at("data-plots-drawn") : "",
            std::to_string(written.size()));
  const std::vector<std::map<std::string, std::string>> drawn = plot_containers(dom);
  ASSERT_EQ(drawn.size(), written.size());
  for (const auto& plot : drawn) {
    const std::string id = plot.count("data-plot") ? plot.at("data-plot") : "?";
    EXPECT_EQ(plot.count("data-drawn") ? plot.at("data-drawn") : "", "yes") << "plot " << id;
    // Coloured pixels: data, not the grey axes, grid and text of an empty chart.
    EXPECT_GT(plot.count("data-ink") ? std::stoi(plot.at("data-ink")) : 0, 100) << "plot " << id;
    EXPECT_GT(plot.count("data-points") ? std::stoi(plot.at("data-points")) : 0, 0) << "plot " << id;
  }
  // The hover text of the worst corner names it and its residual.
  const std::string hover = body.count("data-worst-hover") ? body.at("data-worst-hover") : "";
  EXPECT_NE(
      hover.find("set " + std::to_string(kWorstSet) + ", back1, corner " + std::to_string(kWorstCorner)),
      std::string::npos)
      << hover;
  EXPECT_NE(hover.find("residual after (0.6100, -0.4200) px, |r| 0.7406 px"), std::string::npos) << hover;
  const cv::Mat shot = cv::imread((kOut / "report.png").string());
  ASSERT_FALSE(shot.empty());
  EXPECT_EQ(shot.cols, 1400);
}

// The test can fail: an error in a script of the page and a plot of a kind report.js does not
// know are both stated, and that plot alone is left to its PNG.
TEST_F(ReportInBrowser, AScriptErrorAndABrokenPlotAreCaught) {
  ASSERT_EQ(broken_.failed, "");
  const std::string& dom = broken_.dom;
  const std::map<std::string, std::string> body = attributes(dom, "<body", dom.find("</head>"));
  const std::string errors = body.count("data-errors") ? body.at("data-errors") : "";
  EXPECT_NE(errors.find("rigcalNoSuchFunction"), std::string::npos) << errors;
  EXPECT_NE(errors.find("no plot of kind nosuch"), std::string::npos) << errors;
  const std::vector<std::map<std::string, std::string>> drawn = plot_containers(dom);
  EXPECT_EQ(body.count("data-plots-drawn") ? body.at("data-plots-drawn") : "",
            std::to_string(drawn.size() - 1));
  std::size_t undrawn = 0;
  for (const auto& plot : drawn) undrawn += plot.count("data-drawn") == 0;
  EXPECT_EQ(undrawn, 1u);
}

}  // namespace
}  // namespace rigcal
