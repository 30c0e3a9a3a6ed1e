// write_report: what index.html states for a calibration of known figures, section by section,
// the plots it links, the data its scripts draw them from and the images of the views it links.
#include "rigcal/calib/pipeline/report.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <set>

#include "rigcal/calib/formats/atomic_file.h"
#include "rigcal/calib/formats/camera_centre.h"
#include "rigcal/calib/geometry/pose.h"
#include "support/report_page.h"
#include "support/scratch_dir.h"

namespace rigcal {
namespace {

namespace fs = std::filesystem;

// A two-camera rig of known figures; the back camera's name is HTML's every special character.
const char* const kHostile = "<b>back&\"cam\"</b>";

ReportInput known_input() {
  ReportInput in;
  CalibrationResult& cal = in.calibration;
  cal.master = "front1";
  cal.refractive_index = {1.5123456, 0.0001234, true};
  cal.thickness_mm = {4.25, 0, false};
  CameraCalibration front;
  front.name = "front1";
  front.side = Side::kFront;
  front.width = 640;
  front.height = 480;
  front.K << 800.126, 0, 320.5, 0, 801.25, 240.75, 0, 0, 1;
  front.dist = {-0.12345, 0.0625, 0.001, -0.002, 0.0};
  front.residuals = {0.1234, 0.1111, 0.0567, 400, 3};
  front.intrinsic_rms_px = 0.0789;
  CameraCalibration back = front;
  back.name = kHostile;
  back.side = Side::kBack;
  back.R = angle_axis_to_rotation(Eigen::Vector3d(0.1, -0.2, 0.3));
  back.t_mm = Eigen::Vector3d(10.5, -2.25, 300.125);
  back.sigma.t_mm = Eigen::Vector3d(0.0125, 0.025, 0.05);
  back.sigma.rotation_deg = Eigen::Vector3d(0.00125, 0.0025, 0.005);
  back.sigma.intrinsics[0] = 1.5;
  back.residuals = {0.2345, 0.2, 0.1, 380, 0};
  cal.cameras = {front, back};
  cal.residuals = {0.1807, 0.1557, 0.0801, 780, 3};
  for (int id : {3, 7, 5}) {
    SetResult s;
    s.id = id;
    s.board_t_mm = Eigen::Vector3d(0, 0, 150);
    s.rms_px = 0.01 * id;
    s.count = 100 + id;
    cal.sets.push_back(s);
  }
  cal.inputs.session = "/data/session & co";
  cal.inputs.set_ids = {3, 5, 7};
  cal.inputs.rigcal_version = "9.8.7";
  in.board_cols = 9;
  in.board_rows = 6;
  in.square_mm = 20;
  in.quality_verdict = "passed";
  // Corners of each camera: inliers on a line across the image, two outliers of the back camera.
  for (int cam = 0; cam < 2; ++cam) {
    for (int k = 0; k < 20; ++k) {
      ResidualSample s;
      s.set_id = 3;
      s.camera = cam;
      s.corner = k;
      s.pixel = Eigen::Vector2d(30 + 29 * k, 20 + 21 * k);
      s.before = Eigen::Vector2d(1.0, -0.5);
      s.after = Eigen::Vector2d(0.05, 0.02);
      s.outlier = cam == 1 && (k == 4 || k == 11);
      if (s.outlier) s.after = Eigen::Vector2d(3, 4);
      in.samples.push_back(s);
    }
  }
  in.warnings = {"sets/000004/cam2.png: no board used (blurred <edge>)", "second warning"};
  return in;
}

// The text between <h2>`title` and the next <h2> (or the end).
std::string section(const std::string& html, const std::string& title) {
  const std::size_t at = html.find("<h2>" + title);
  if (at == std::string::npos) return "";
  const std::size_t next = html.find("<h2>", at + 4);
  return html.substr(at, next == std::string::npos ? std::string::npos : next - at);
}

// Every text between `open` and the next `close` on one line of `text`, in order.
std::vector<std::string> between(const std::string& text, const std::string& open, const std::string& close) {
  std::vector<std::string> out;
  std::size_t at = text.find(open);
  while (at != std::string::npos) {
    const std::size_t begin = at + open.size();
    const std::size_t end = text.find(close, begin);
    if (end == std::string::npos) break;
    const std::string inner = text.substr(begin, end - begin);
    if (inner.find('\n') == std::string::npos) {
      out.push_back(inner);
      at = text.find(open, end + close.size());
    } else {
      at = text.find(open, at + 1);
    }
  }
  return out;
}

// The cells (<td> and <th>, with or without attributes) of a row's inner text, in order.
std::vector<std::string> cells(const std::string& row) {
  std::vector<std::string> out;
  std::size_t at = row.find("<t");
  while (at != std::string::npos) {
    const bool cell = at + 2 < row.size() && (row[at + 2] == 'd' || row[at + 2] == 'h');
    const std::size_t open_end = cell ? row.find('>', at) : std::string::npos;
    const std::size_t close = open_end == std::string::npos ? std::string::npos : row.find("</t", open_end);
    if (close == std::string::npos) {
      at = row.find("<t", at + 2);
      continue;
    }
    out.push_back(row.substr(open_end + 1, close - open_end - 1));
    at = row.find("<t", close + 3);
  }
  return out;
}

// The cells (<td> and <th>) of every table row of `text`, in order.
std::vector<std::vector<std::string>> rows(const std::string& text) {
  std::vector<std::vector<std::string>> out;
  for (const std::string& row : between(text, "<tr>", "</tr>")) out.push_back(cells(row));
  return out;
}

// Every percent-escape of `href` decoded, the way a browser resolves a link.
std::string percent_decoded(const std::string& href) {
  std::string out;
  for (std::size_t k = 0; k < href.size(); ++k) {
    if (href[k] == '%' && k + 2 < href.size()) {
      out += static_cast<char>(std::stoi(href.substr(k + 1, 2), nullptr, 16));
      k += 2;
    } else {
      out += href[k];
    }
  }
  return out;
}

class Report : public ::testing::Test {
 protected:
  std::string write(const ReportInput& input) {
    const std::string index = write_report(input, (dir_.path() / "report").string());
    EXPECT_EQ(index, (dir_.path() / "report" / "index.html").string());
    return read_file(index);
  }
  // An image file for camera's view of set in a session beside the report, as the pipeline
  // names it (absolute).
  ViewImage image(int set, int camera) {
    const fs::path path = dir_.path() / "session & co" / "sets" / ("00000" + std::to_string(set)) /
                          ("cam" + std::to_string(camera + 1) + ".png");
    fs::create_directories(path.parent_path());
    write_file_atomically(path.string(), "png");
    return {set, camera, path.string()};
  }
  // The file a link of the report leads to.
  fs::path linked(const std::string& href) const {
    return (dir_.path() / "report" / percent_decoded(href)).lexically_normal();
  }
  test::ScratchDir dir_{"report-test"};
};

TEST_F(Report, StatesTheSessionTheMasterAndTheVerdict) {
  ReportInput in = known_input();
  std::string html = write(in);
  EXPECT_NE(html.find("Session <code>/data/session &amp; co</code>, 3 global sets, rigcal 9.8.7"),
            std::string::npos);
  EXPECT_NE(html.find("Master camera <b>front1</b>"), std::string::npos);
  EXPECT_NE(html.find("Quality gate: <b class=\"ok\">passed</b>"), std::string::npos);
  in.quality_verdict = "failed: overall RMS 2 px exceeds quality.max_rms_px 1";
  html = write(in);
  EXPECT_NE(html.find("Quality gate: <b class=\"bad\">failed: overall RMS 2 px"), std::string::npos);
}

TEST_F(Report, NamesTheViewsTakenOutAndTheCamerasThatMovedUnderTheVerdict) {
  ReportInput in = known_input();
  EXPECT_EQ(write(in).find("Views taken out"), std::string::npos);  // nothing to say: no section
  in.calibration.rejected_views = {{5, "back&\"cam\"", false, 31.25, "set 5: a frame of <another> trigger?"}};
  in.calibration.camera_moves = {{"front1", 10, 11, 0.3, 0.04}};
  const std::string html = write(in);
  EXPECT_LT(html.find("Quality gate"), html.find("Cameras that moved"));
  EXPECT_LT(html.find("Cameras that moved"), html.find("Views taken out"));
  const auto moves = rows(section(html, "Cameras that moved"));
  ASSERT_EQ(moves.size(), 2u);
  EXPECT_EQ(moves[1], (std::vector<std::string>{"front1", "10", "11", "0.300", "0.0400"}));
  const auto views = rows(section(html, "Views taken out"));
  ASSERT_EQ(views.size(), 2u);
  EXPECT_EQ(views[1], (std::vector<std::string>{"5", "global", "back&amp;&quot;cam&quot;", "31.250",
                                                "set 5: a frame of &lt;another&gt; trigger?"}));
}

// The trigger's spread with the board's motion: the shift between two cameras' exposures they
// give, v x spread with v = motion / 0.2 s; a simulated session (no spread, no motion) has none.
TEST_F(Report, CaptureTableStatesTheSpreadTheMotionAndTheirShift) {
  ReportInput in = known_input();
  in.captures = {{3, 0, std::nullopt, ""}};
  EXPECT_EQ(write(in).find("<h2>Capture"), std::string::npos);
  in.captures = {{3, 1.5, 0.4, "front1"}, {4, 0.8, std::nullopt, ""}};
  const auto r = rows(section(write(in), "Capture"));
  ASSERT_EQ(r.size(), 3u);
  EXPECT_EQ(r[1], (std::vector<std::string>{"3", "1.50", "0.400", "front1", "0.0030"}));
  EXPECT_EQ(r[2], (std::vector<std::string>{"4", "0.80", "not known", "", ""}));
}

TEST_F(Report, GlassTableHoldsTheIndexAndThicknessWithTheirSigma) {
  const auto r = rows(section(write(known_input()), "Glass"));
  ASSERT_EQ(r.size(), 3u);  // header, n, d
  EXPECT_EQ(r[1], (std::vector<std::string>{"refractive index n", "1.512346", "0.000123", "yes"}));
  EXPECT_EQ(r[2], (std::vector<std::string>{"thickness d [mm]", "4.2500", "0.0000", "no"}));
}

TEST_F(Report, ResidualTableHasARowPerCameraAndTheTotal) {
  const auto r = rows(section(write(known_input()), "Residuals"));
  ASSERT_EQ(r.size(), 4u);  // header, two cameras, all
  EXPECT_EQ(r[1], (std::vector<std::string>{"front1", "front", "0.1234", "0.1111", "0.0567", "400", "3",
                                            "0.0789"}));
  EXPECT_EQ(r[2][0], "&lt;b&gt;back&amp;&quot;cam&quot;&lt;/b&gt;");
  EXPECT_EQ(r[2][1], "back");
  EXPECT_EQ(r[2][2], "0.2345");
  EXPECT_EQ(r[3], (std::vector<std::string>{"all", "", "0.1807", "0.1557", "0.0801", "780", "3", ""}));
}

TEST_F(Report, CameraTableHoldsPoseIntrinsicsAndTheirSigma) {
  const auto r = rows(section(write(known_input()), "Cameras relative"));
  // header, two cameras (the correlations table is a sub-section with none here)
  ASSERT_EQ(r.size(), 3u);
  const std::vector<std::string>& back = r[2];
  ASSERT_EQ(back.size(), 11u);
  EXPECT_EQ(back[1], "5.7296, -11.4592, 17.1887");  // the rotation vector (0.1, -0.2, 0.3) rad in degrees
  EXPECT_EQ(back[2], "0.00125, 0.00250, 0.00500");
  EXPECT_EQ(back[3], "10.500, -2.250, 300.125");
  EXPECT_EQ(back[4], "0.0125, 0.0250, 0.0500");
  EXPECT_EQ(back[5], "800.13");
  EXPECT_EQ(back[6], "801.25");
  EXPECT_EQ(back[7], "320.50");
  EXPECT_EQ(back[8], "240.75");
  EXPECT_EQ(back[9], "1.50, 0.00, 0.00, 0.00");
  EXPECT_EQ(back[10], "-0.12345, 0.06250, 0.00100, -0.00200, 0.00000");
}

TEST_F(Report, SaysWhatTheSigmaCovers) {
  ReportInput in = known_input();
  EXPECT_NE(
      write(in).find("covers the corner noise of the global sets and the uncertainty of the intrinsics"),
      std::string::npos);
  in.sigma_includes_intrinsics = false;
  in.calibration.inputs.intrinsics_file = "/x/<given>.yaml";
  EXPECT_NE(write(in).find("The intrinsics come from /x/&lt;given&gt;.yaml and are taken as exact"),
            std::string::npos);
  EXPECT_EQ(write(in).find("Pixel errors in it"), std::string::npos);  // no covariance: nothing to say
  ParameterCovariance cov;
  cov.noise_px = 0.0142;
  cov.view_field_px = 0.0021;
  in.calibration.covariance = cov;
  EXPECT_NE(
      write(in).find("the corners' noise, 0.0142 px per coordinate, and each view's smooth error field, "
                     "0.0021 px per coefficient"),
      std::string::npos);
}

TEST_F(Report, CorrelationsAreListedWhenThereAreAny) {
  ReportInput in = known_input();
  EXPECT_EQ(write(in).find("Largest correlations"), std::string::npos);
  in.calibration.correlations = {{"n", "d", -0.987654}, {"cam<2>.tx", "n", 0.5}};
  const std::string html = write(in);
  const std::string cameras = section(html, "Cameras relative");
  const auto r = rows(cameras.substr(cameras.find("Largest correlations")));
  ASSERT_EQ(r.size(), 3u);
  EXPECT_EQ(r[1], (std::vector<std::string>{"n", "d", "-0.988"}));
  EXPECT_EQ(r[2], (std::vector<std::string>{"cam&lt;2&gt;.tx", "n", "0.500"}));
}

TEST_F(Report, SetsAreListedWorstFirst) {
  const auto r = rows(section(write(known_input()), "Sets, worst first"));
  ASSERT_EQ(r.size(), 4u);
  EXPECT_EQ(r[1], (std::vector<std::string>{"7", "0.0700", "107"}));
  EXPECT_EQ(r[2], (std::vector<std::string>{"5", "0.0500", "105"}));
  EXPECT_EQ(r[3], (std::vector<std::string>{"3", "0.0300", "103"}));
}

TEST_F(Report, OutliersTableHasARowPerOutlierGiven) {
  ReportInput in = known_input();
  auto r = rows(section(write(in), "Outliers removed"));
  ASSERT_EQ(r.size(), 3u);  // header and the two outliers
  const std::string back = "&lt;b&gt;back&amp;&quot;cam&quot;&lt;/b&gt;";
  EXPECT_EQ(r[1], (std::vector<std::string>{"3", back, "4", "146.0, 104.0", "5.000", ""}));
  EXPECT_EQ(r[2], (std::vector<std::string>{"3", back, "11", "349.0, 251.0", "5.000", ""}));
  // With the session's images, each row links its view's.
  in.images = {image(3, 0), image(3, 1)};
  r = rows(section(write(in), "Outliers removed"));
  ASSERT_EQ(r.size(), 3u);
  // The session is "/data/session & co": the image, elsewhere, is named by its whole path.
  const std::string path = in.images[1].path;
  const std::size_t amp = path.find('&');
  ASSERT_NE(amp, std::string::npos);
  EXPECT_NE(r[1][5].find(">" + path.substr(0, amp) + "&amp;" + path.substr(amp + 1) + "</a>"),
            std::string::npos)
      << r[1][5];
  const std::vector<std::string> href = between(r[1][5], "<a href=\"", "\">");
  ASSERT_EQ(href.size(), 1u) << r[1][5];
  EXPECT_EQ(href[0], "../session%20%26%20co/sets/000003/cam2.png");
  EXPECT_EQ(linked(href[0]), fs::path(in.images[1].path));
  for (ResidualSample& s : in.samples) s.outlier = false;
  const std::string none = section(write(in), "Outliers removed");
  EXPECT_TRUE(rows(none).empty());
  EXPECT_NE(none.find("<p>None.</p>"), std::string::npos);
}

// One view far worse than the rest, set 5 of front1: one corner off by 0.5 px among three of
// 0.0539 px. It heads the list with its RMS, its worst corner and the link to its image.
ReportInput with_a_bad_view(const ReportInput& known) {
  ReportInput in = known;
  for (int k = 0; k < 4; ++k) {
    ResidualSample s;
    s.set_id = 5;
    s.camera = 0;
    s.corner = k;
    s.pixel = Eigen::Vector2d(100 + 10 * k, 50);
    s.after = k == 2 ? Eigen::Vector2d(0.3, -0.4) : Eigen::Vector2d(0.05, 0.02);
    in.samples.push_back(s);
  }
  return in;
}

TEST_F(Report, ViewsAreListedWorstFirstWithTheirImages) {
  ReportInput in = with_a_bad_view(known_input());
  in.images = {image(3, 0), image(3, 1), image(5, 0)};
  const auto r = rows(section(write(in), "Views, worst first"));
  ASSERT_EQ(r.size(), 4u);           // header, (5, front1), (3, front1), (3, back)
  const std::string rms = "0.2543";  // sqrt((0.5^2 + 3 x 0.0029) / 4)
  EXPECT_EQ((std::vector<std::string>(r[1].begin(), r[1].end() - 1)),
            (std::vector<std::string>{"5", "front1", rms, "4", "2", "0.5000", "0"}));
  EXPECT_EQ(linked(between(r[1][7], "<a href=\"", "\">")[0]), fs::path(in.images[2].path));
  // In the session the calibration names, an image is named as the session names it.
  in.calibration.inputs.session = (dir_.path() / "session & co").string();
  EXPECT_NE(section(write(in), "Views, worst first").find("\">sets/000005/cam1.png</a>"), std::string::npos);
  // The other two views hold corners of 0.0539 px; the back camera's two outliers are not in its RMS.
  EXPECT_EQ(r[2][2], "0.0539");
  EXPECT_EQ(r[3][2], "0.0539");
  EXPECT_EQ(r[3][3], "18");
  EXPECT_EQ(r[3][6], "2");
}

// The page's data for its scripts: every camera by its name (a hostile one too, unescaped once
// parsed), every observation with its set, corner and residual, the views worst first with
// their images, and a spec of every plot.
TEST_F(Report, ThePageDataHoldsEveryCameraObservationAndView) {
  ReportInput in = with_a_bad_view(known_input());
  in.images = {image(5, 0)};
  const std::string html = write(in);
  const nlohmann::json data = test::report_page_data(html);
  ASSERT_EQ(data["cameras"].size(), 2u);
  EXPECT_EQ(data["cameras"][0]["name"], "front1");
  EXPECT_EQ(data["cameras"][1]["name"], kHostile);
  EXPECT_EQ(data["cameras"][1]["side"], "back");
  const Eigen::Vector3d centre = camera_centre_mm(in.calibration.cameras[1]);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(data["cameras"][1]["centre"][k].get<double>(), centre(k), 1e-3);
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(data["cameras"][1]["axes"][2][k].get<double>(), in.calibration.cameras[1].R(2, k), 1e-3);
  }
  ASSERT_EQ(data["sets"].size(), 3u);
  EXPECT_EQ(data["sets"][1]["id"], 7);
  EXPECT_EQ(data["sets"][1]["outline"][1], (nlohmann::json{160, 0, 150}));  // (8 x 20 mm, 0) at t
  // front1: its 20 corners of set 3, then the four of set 5, the bad one third of them.
  const nlohmann::json& front = data["observations"][0];
  ASSERT_EQ(front["set"].size(), 24u);
  EXPECT_EQ(front["set"][22], 5);
  EXPECT_EQ(front["corner"][22], 2);
  EXPECT_DOUBLE_EQ(front["du"][22].get<double>(), 0.3);
  EXPECT_DOUBLE_EQ(front["dv"][22].get<double>(), -0.4);
  EXPECT_DOUBLE_EQ(front["u"][22].get<double>(), 120);
  EXPECT_DOUBLE_EQ(front["before_du"][0].get<double>(), 1.0);
  EXPECT_TRUE(front["outliers"].empty());
  EXPECT_EQ(data["observations"][1]["outliers"], (nlohmann::json{4, 11}));
  const nlohmann::json& worst = data["views"][0];
  EXPECT_EQ(worst["set"], 5);
  EXPECT_EQ(worst["camera"], 0);
  EXPECT_EQ(worst["worst_corner"], 2);
  EXPECT_NEAR(worst["worst"].get<double>(), 0.5, 1e-12);
  EXPECT_NEAR(worst["rms"].get<double>(), std::sqrt((0.25 + 3 * 0.0029) / 4), 1e-12);
  EXPECT_EQ(linked(worst["image"]), fs::path(in.images[0].path));
  EXPECT_EQ(data["views"][1]["image"], "");  // no image given for it
}

// Every plot is a container holding its PNG, which shows where scripts are off and is written
// beside the page, and the ids of its specs in the page's data; every spec is some container's.
TEST_F(Report, EveryPlotHasItsImageAndItsSpec) {
  const std::string html = write(known_input());
  const nlohmann::json data = test::report_page_data(html);
  std::multiset<std::string> kinds;
  std::set<int> ids;
  std::size_t containers = 0;
  for (std::size_t at = html.find("<div class=\"plot\"", html.find("<body>")); at != std::string::npos;
       at = html.find("<div class=\"plot\"", at + 1)) {
    const std::string div = html.substr(at, html.find("</div>", at) - at);
    ++containers;
    const std::vector<std::string> images = between(div, "<img src=\"", "\">");
    ASSERT_FALSE(images.empty()) << div;
    for (const std::string& src : images)
      EXPECT_TRUE(fs::exists(dir_.path() / "report" / percent_decoded(src)));
    std::istringstream list(between(div, "data-plot=\"", "\"")[0]);
    for (int id; list >> id;) {
      EXPECT_TRUE(ids.insert(id).second) << id;
      kinds.insert(data["plots"].at(id)["kind"].get<std::string>());
    }
  }
  EXPECT_EQ(ids.size(), data["plots"].size());
  EXPECT_EQ(containers, 1u + 2u * 5u);  // the rig, five plots per camera
  EXPECT_EQ(kinds, (std::multiset<std::string>{"rig", "residuals", "residuals", "residuals", "residuals",
                                               "histogram", "histogram", "vectors", "vectors", "heatmap",
                                               "heatmap"}));
}

// index.html is the one file a browser needs for its scripts: Chart.js as Debian installs it and
// report.js inline, no script or style from elsewhere.
TEST_F(Report, ThePageCarriesItsScriptsInline) {
  const std::string html = write(known_input());
  EXPECT_NE(html.find(read_file("/usr/share/javascript/chart.js/chart.min.js")), std::string::npos);
  EXPECT_NE(html.find(read_file(RIGCAL_SOURCE_DIR "/calib/pipeline/report/report.js")), std::string::npos);
  EXPECT_EQ(html.find("<script src"), std::string::npos);
  EXPECT_EQ(html.find("<link"), std::string::npos);
  EXPECT_EQ(html.find("http://"), std::string::npos);
}

// A camera at the plot's right edge has its name on its left, inside the plot ("cam4 (back)" was
// cut at the edge of "Rig from the side"): nothing of a camera's colour right of the plot area.
TEST(RigView, NamesStayInsideThePlot) {
  CalibrationResult cal;
  CameraCalibration master;
  master.name = "cam1";
  master.side = Side::kFront;
  CameraCalibration right = master;
  right.name = "cam4";
  right.side = Side::kBack;
  right.t_mm = Eigen::Vector3d(-400, 0, 0);  // its centre at x = +400 mm: the right edge
  cal.cameras = {master, right};
  for (const bool above : {true, false}) {
    const cv::Mat img = plot_rig_view(cal, 9, 6, 20, above);
    const int area_right = 64 + (img.cols - 84);  // make_plot's area
    int coloured = 0;
    for (int y = 0; y < img.rows; ++y) {
      for (int x = area_right + 1; x < img.cols; ++x) {
        const cv::Vec3b p = img.at<cv::Vec3b>(y, x);  // BGR: the back camera's green is (40, 140, 40)
        coloured += p[1] > p[2] + 40 && p[1] > p[0] + 40;
      }
    }
    EXPECT_EQ(coloured, 0) << (above ? "from above" : "from the side");
  }
}

TEST_F(Report, WarningsAreListedEscapedAndOnlyWhenThereAreAny) {
  ReportInput in = known_input();
  const std::string warnings = section(write(in), "Warnings");
  const std::vector<std::string> items = between(warnings, "<li>", "</li>");
  EXPECT_EQ(items, (std::vector<std::string>{"sets/000004/cam2.png: no board used (blurred &lt;edge&gt;)",
                                             "second warning"}));
  in.warnings.clear();
  EXPECT_EQ(write(in).find("<h2>Warnings"), std::string::npos);
}

TEST_F(Report, NoCameraNameReachesThePageUnescaped) {
  const std::string html = write(known_input());
  EXPECT_EQ(html.find(kHostile), std::string::npos);
  EXPECT_EQ(html.find("<b>back"), std::string::npos);
  EXPECT_NE(html.find("<h2>Camera &lt;b&gt;back&amp;&quot;cam&quot;&lt;/b&gt; (back)</h2>"),
            std::string::npos);
}

// Every image the page links is a PNG beside it (a camera name that is no file name, too), and
// every camera has its five plots.
TEST_F(Report, EveryLinkedImageIsWrittenBesideThePage) {
  const std::string html = write(known_input());
  std::set<std::string> files;
  for (const std::string& src : between(html, "<img src=\"", "\">")) {
    // Percent-decoding, the way a browser resolves the link.
    std::string name;
    for (std::size_t k = 0; k < src.size(); ++k) {
      if (src[k] == '%' && k + 2 < src.size()) {
        name += static_cast<char>(std::stoi(src.substr(k + 1, 2), nullptr, 16));
        k += 2;
      } else {
        name += src[k];
      }
    }
    files.insert(name);
  }
  EXPECT_EQ(files.size(), 2u + 2u * 5u);  // the rig from above and the side, five plots per camera
  for (const std::string& f : files) {
    const cv::Mat image = cv::imread((dir_.path() / "report" / f).string());
    EXPECT_FALSE(image.empty()) << f;
  }
  EXPECT_TRUE(files.count("front1_coverage.png"));
}

TEST_F(Report, ValidationAndComparisonSectionsOnlyWhenGiven) {
  ReportInput in = known_input();
  std::string html = write(in);
  EXPECT_EQ(html.find("Validation on held-out sets"), std::string::npos);
  EXPECT_EQ(html.find("<h2>Beside"), std::string::npos);
  CrossValidation v;
  v.folds = 4;
  v.spread_dof = 18;
  v.cameras.resize(2);
  v.cameras[1].in_sample.rms_px = 0.2;
  v.cameras[1].held_out.rms_px = 0.25;
  v.cameras[1].spread_ratio = 1.1;
  in.validation = v;
  CalibrationDifference d;
  CameraDifference cd;
  cd.name = "front1";  // the master: no row
  d.cameras.push_back(cd);
  cd.name = kHostile;
  cd.chi2 = 12;
  cd.dof = 6;
  cd.distance_mm = 0.0123;
  d.cameras.push_back(cd);
  d.chi2 = 12;
  d.dof = 6;
  in.comparison = d;
  in.comparison_path = "other/calibration.yaml";
  html = write(in);
  const auto vr = rows(section(html, "Validation on held-out sets (4 folds)"));
  ASSERT_EQ(vr.size(), 4u);  // header, two cameras, all
  EXPECT_EQ(vr[1][4], "master");
  EXPECT_EQ(vr[2][2], "0.2500");
  EXPECT_EQ(vr[2][3], "1.250");
  EXPECT_EQ(vr[2][4], "1.100");
  const std::string beside = section(html, "Beside other/calibration.yaml");
  EXPECT_NE(beside.find("Overall &chi;&sup2; 12.0 for 6 degrees of freedom"), std::string::npos);
  const auto cr = rows(beside);
  ASSERT_EQ(cr.size(), 2u);  // header and the one non-master camera
  EXPECT_EQ(cr[1][6], "0.0123");
  EXPECT_EQ(cr[1][7], "12.0 / 6");
  EXPECT_TRUE(fs::exists(dir_.path() / "report" / "validation.png"));
  EXPECT_TRUE(fs::exists(dir_.path() / "report" / "comparison.png"));
}

// The 3D acceptance test: a row per pair with its figures, the all-pairs and held-out rows, the
// length-error curve; a measured RMS over twice its prediction is marked; the maps when given.
TEST_F(Report, AcceptanceTestAndUncertaintyMapsWhenGiven) {
  ReportInput in = known_input();
  std::string html = write(in);
  EXPECT_EQ(html.find("3D acceptance test"), std::string::npos);
  EXPECT_EQ(html.find("Uncertainty where you measure"), std::string::npos);
  Validation3dResult v;
  v.figures.pairs = {{"front1", kHostile, {20, 74620, {0.0042, 0.031, 0.004}, {0.0091, 0.052, 0.0085}}}};
  v.figures.all = {20, 74620, {0.0042, 0.031, 0.004}, {0.0091, 0.052, 0.0030}};
  v.figures.held_out = Validation3dFigures{20, 74620, {0.0051, 0.040, 0.0045}, {0.0101, 0.061, 0.0090}};
  v.all = {{18, 30}, {0.002, 0.003}, {0.002, 0.0031}};
  in.validation_3d = v;
  ReportInput::PairMaps maps{"front1", kHostile, {}, {}};
  for (double offset : {-5.0, 0.0, 5.0}) {
    maps.planes.push_back({Pose{}, 0, 100, 0, 80, Eigen::MatrixXd::Constant(4, 4, 0.01 + offset * 1e-3)});
    maps.offsets_mm.push_back(offset);
  }
  in.pair_maps = {maps};
  in.projection_maps = {Eigen::MatrixXd::Constant(3, 4, 0.05), Eigen::MatrixXd()};
  in.projection_distance_mm = {350, 380};
  html = write(in);
  const auto r = rows(section(html, "3D acceptance test"));
  ASSERT_EQ(r.size(), 4u);  // header, the pair, all pairs, held-out
  EXPECT_EQ(r[1][0], "front1 + &lt;b&gt;back&amp;&quot;cam&quot;&lt;/b&gt;");
  EXPECT_EQ(r[1][1], "20");
  EXPECT_EQ(r[1][2], "74620");
  EXPECT_EQ(r[1][3], "0.0042");
  EXPECT_EQ(r[1][5], "0.0040");
  EXPECT_EQ(r[2][6], "0.0091");  // over twice its prediction 0.0030: marked
  EXPECT_NE(section(html, "3D acceptance test").find("class=bad>0.0091"), std::string::npos);
  EXPECT_EQ(r[3][3], "0.0051");
  EXPECT_TRUE(fs::exists(dir_.path() / "report" / "length_error.png"));
  EXPECT_NE(html.find("Uncertainty where you measure"), std::string::npos);
  EXPECT_TRUE(fs::exists(dir_.path() / "report" / "front1_projection_sigma.png"));
  // The second camera's map is empty (no covariance): no image for it.
  std::size_t maps_linked = 0;
  for (const std::string& src : between(html, "<img src=\"", "\">")) {
    maps_linked += src.find("_sigma3d.png") != std::string::npos ||
                   src.find("_projection_sigma.png") != std::string::npos;
  }
  EXPECT_EQ(maps_linked, 2u);
}

// A second report replaces the first whole: no plot of the first is left.
TEST_F(Report, ReplacesAnEarlierReportWhole) {
  ReportInput in = known_input();
  write(in);
  ASSERT_TRUE(fs::exists(dir_.path() / "report" / "front1_hist.png"));
  in.calibration.cameras[0].name = "front2";
  in.calibration.master = "front2";
  write(in);
  EXPECT_FALSE(fs::exists(dir_.path() / "report" / "front1_hist.png"));
  EXPECT_TRUE(fs::exists(dir_.path() / "report" / "front2_hist.png"));
  for (const auto& e : fs::directory_iterator(dir_.path())) {
    EXPECT_EQ(e.path().filename(), "report") << "left behind: " << e.path();
  }
}

}  // namespace
}  // namespace rigcal
