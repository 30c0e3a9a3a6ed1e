#include "rigcal/calib/formats/calibration_file.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <random>
#include <string>

#include "rigcal/calib/formats/atomic_file.h"
#include "rigcal/calib/formats/format_error.h"
#include "rigcal/calib/formats/sha256.h"
#include "support/scratch_dir.h"

namespace rigcal {
namespace {

namespace fs = std::filesystem;

Eigen::Matrix3d random_rotation(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0, 1);
  return Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized().toRotationMatrix();
}

// A result whose every double is a random full-precision value: only a bit-exact writer keeps them.
CalibrationResult random_result(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  std::uniform_real_distribution<double> pos(0, 1);
  CalibrationResult r;
  r.master = "cam1";
  r.thickness_mm = {4 + u(rng) * 1e-3, pos(rng) * 1e-3, true};
  r.refractive_index = {1.5 + u(rng) * 1e-2, pos(rng) * 1e-4, true};
  const char* names[] = {"cam1", "cam2", "cam3"};
  for (int k = 0; k < 3; ++k) {
    CameraCalibration c;
    c.name = names[k];
    c.side = k < 2 ? Side::kFront : Side::kBack;
    c.width = 2592;
    c.height = 2048;
    c.K << 2600 + u(rng), u(rng), 1296 + u(rng), 0, 2600 + u(rng), 1024 + u(rng), 0, 0, 1;
    for (double& d : c.dist) d = u(rng) * 0.1;
    c.R = k == 0 ? Eigen::Matrix3d::Identity() : random_rotation(rng);
    c.t_mm = k == 0 ? Eigen::Vector3d::Zero().eval() : (Eigen::Vector3d(u(rng), u(rng), u(rng)) * 500).eval();
    for (double& s : c.sigma.intrinsics) s = pos(rng);
    c.sigma.rotation_deg = Eigen::Vector3d(pos(rng), pos(rng), pos(rng)) * 1e-3;
    c.sigma.t_mm = Eigen::Vector3d(pos(rng), pos(rng), pos(rng)) * 1e-2;
    c.residuals = {pos(rng), pos(rng), pos(rng), 182 * 20, k};
    c.intrinsic_rms_px = pos(rng);
    r.cameras.push_back(c);
  }
  r.residuals = {pos(rng), pos(rng), pos(rng), 182 * 60, 3};
  for (int id : {1, 2, 5}) {
    SetResult s;
    s.id = id;
    s.board_R = random_rotation(rng);
    s.board_t_mm = Eigen::Vector3d(u(rng), u(rng), 400 + u(rng)) * 100;
    s.rms_px = pos(rng);
    s.count = 182 * 3;
    r.sets.push_back(s);
  }
  r.correlations = {{"cam2.tx", "cam2.ry", -0.97 + u(rng) * 1e-3}, {"n", "d", 0.5 + u(rng) * 0.1}};
  r.rejected_views = {{5, "cam3", false, 31 + pos(rng), "set 5 cam3: a frame of another trigger?"},
                      {17, "cam2", true, pos(rng), "intrinsic set 17 cam2: \"blur\": a wrong detection?"}};
  r.camera_moves = {{"cam2", 10, 11, pos(rng), pos(rng) * 1e-2}};
  if (seed % 2 == 1) {  // even seeds: a file without the measurement keys
    ParameterCovariance c;
    c.noise_px = pos(rng);
    c.view_field_px = pos(rng) * 1e-2;
    c.includes_intrinsics = seed % 4 == 1;
    c.parameters = {"cam2.rx", "cam2.tz", "n", "cam1.fx", "cam3.k3"};
    Eigen::MatrixXd A = Eigen::MatrixXd::Random(5, 5);
    c.matrix = A * A.transpose() * 1e-6;
    r.covariance = c;
    Validation3d v;
    v.pairs = {{"cam1", "cam3", {20, 74620, {pos(rng), pos(rng), pos(rng)}, {pos(rng), pos(rng), pos(rng)}}}};
    v.all = v.pairs[0].figures;
    if (seed % 4 == 1) v.held_out = Validation3dFigures{5, 1000, {pos(rng), pos(rng), pos(rng)}, {}};
    r.validation_3d = v;
  }
  r.inputs.session = "/data/sessions/20261214-032408";
  r.inputs.set_ids = {1, 2, 5, 17};
  r.inputs.session_yaml_sha256 = sha256_hex("session.yaml text");
  r.inputs.rigcal_version = "0.1.0";
  r.inputs.intrinsics_file = "/data/calibrations/lab-2026-11.yaml";
  r.inputs.corners_file = "/data/sessions/20261214-032408/corners.vnl";
  return r;
}

void expect_same_bits(double a, double b, const std::string& what) {
  if (std::isnan(a)) {
    EXPECT_TRUE(std::isnan(b)) << what;
    return;
  }
  EXPECT_EQ(a, b) << what;
  EXPECT_EQ(std::signbit(a), std::signbit(b)) << what;
}

template <typename M>
void expect_same_matrix(const M& a, const M& b, const std::string& what) {
  for (int i = 0; i < a.size(); ++i)
    expect_same_bits(a.data()[i], b.data()[i], what + "[" + std::to_string(i) + "]");
}

void expect_same_estimate(const Estimate& a, const Estimate& b, const std::string& what) {
  expect_same_bits(a.value, b.value, what + ".value");
  expect_same_bits(a.sigma, b.sigma, what + ".sigma");
  EXPECT_EQ(a.estimated, b.estimated) << what;
}

void expect_same_residuals(const ResidualStats& a, const ResidualStats& b, const std::string& what) {
  expect_same_bits(a.rms_px, b.rms_px, what + ".rms_px");
  expect_same_bits(a.mean_px, b.mean_px, what + ".mean_px");
  expect_same_bits(a.std_px, b.std_px, what + ".std_px");
  EXPECT_EQ(a.count, b.count) << what;
  EXPECT_EQ(a.outliers, b.outliers) << what;
}

void expect_equal(const CalibrationResult& x, const CalibrationResult& y) {
  EXPECT_EQ(x.master, y.master);
  expect_same_estimate(x.thickness_mm, y.thickness_mm, "thickness_mm");
  expect_same_estimate(x.refractive_index, y.refractive_index, "refractive_index");
  ASSERT_EQ(x.cameras.size(), y.cameras.size());
  for (std::size_t i = 0; i < x.cameras.size(); ++i) {
    const CameraCalibration& a = x.cameras[i];
    const CameraCalibration& b = y.cameras[i];
    const std::string w = "cameras[" + std::to_string(i) + "]";
    EXPECT_EQ(a.name, b.name);
    EXPECT_EQ(a.side, b.side);
    EXPECT_EQ(a.width, b.width);
    EXPECT_EQ(a.height, b.height);
    expect_same_matrix(a.K, b.K, w + ".K");
    for (std::size_t k = 0; k < 5; ++k) expect_same_bits(a.dist[k], b.dist[k], w + ".dist");
    expect_same_matrix(a.R, b.R, w + ".R");
    expect_same_matrix(a.t_mm, b.t_mm, w + ".t_mm");
    for (std::size_t k = 0; k < 10; ++k)
      expect_same_bits(a.sigma.intrinsics[k], b.sigma.intrinsics[k], w + ".sigma");
    expect_same_matrix(a.sigma.rotation_deg, b.sigma.rotation_deg, w + ".sigma.rotation_deg");
    expect_same_matrix(a.sigma.t_mm, b.sigma.t_mm, w + ".sigma.t_mm");
    expect_same_residuals(a.residuals, b.residuals, w + ".residuals");
    expect_same_bits(a.intrinsic_rms_px, b.intrinsic_rms_px, w + ".intrinsic_rms_px");
  }
  expect_same_residuals(x.residuals, y.residuals, "residuals");
  ASSERT_EQ(x.sets.size(), y.sets.size());
  for (std::size_t i = 0; i < x.sets.size(); ++i) {
    EXPECT_EQ(x.sets[i].id, y.sets[i].id);
    expect_same_matrix(x.sets[i].board_R, y.sets[i].board_R, "board_R");
    expect_same_matrix(x.sets[i].board_t_mm, y.sets[i].board_t_mm, "board_t_mm");
    expect_same_bits(x.sets[i].rms_px, y.sets[i].rms_px, "sets.rms_px");
    EXPECT_EQ(x.sets[i].count, y.sets[i].count);
  }
  ASSERT_EQ(x.correlations.size(), y.correlations.size());
  for (std::size_t i = 0; i < x.correlations.size(); ++i) {
    EXPECT_EQ(x.correlations[i].a, y.correlations[i].a);
    EXPECT_EQ(x.correlations[i].b, y.correlations[i].b);
    expect_same_bits(x.correlations[i].value, y.correlations[i].value, "correlation");
  }
  ASSERT_EQ(x.rejected_views.size(), y.rejected_views.size());
  for (std::size_t i = 0; i < x.rejected_views.size(); ++i) {
    EXPECT_EQ(x.rejected_views[i].set, y.rejected_views[i].set);
    EXPECT_EQ(x.rejected_views[i].camera, y.rejected_views[i].camera);
    EXPECT_EQ(x.rejected_views[i].intrinsic, y.rejected_views[i].intrinsic);
    expect_same_bits(x.rejected_views[i].rms_px, y.rejected_views[i].rms_px, "rejected view rms_px");
    EXPECT_EQ(x.rejected_views[i].reason, y.rejected_views[i].reason);
  }
  ASSERT_EQ(x.camera_moves.size(), y.camera_moves.size());
  for (std::size_t i = 0; i < x.camera_moves.size(); ++i) {
    EXPECT_EQ(x.camera_moves[i].camera, y.camera_moves[i].camera);
    EXPECT_EQ(x.camera_moves[i].last_set_before, y.camera_moves[i].last_set_before);
    EXPECT_EQ(x.camera_moves[i].first_set_after, y.camera_moves[i].first_set_after);
    expect_same_bits(x.camera_moves[i].translation_mm, y.camera_moves[i].translation_mm, "move mm");
    expect_same_bits(x.camera_moves[i].rotation_deg, y.camera_moves[i].rotation_deg, "move deg");
  }
  ASSERT_EQ(x.covariance.has_value(), y.covariance.has_value());
  if (x.covariance) {
    expect_same_bits(x.covariance->noise_px, y.covariance->noise_px, "covariance noise_px");
    expect_same_bits(x.covariance->view_field_px, y.covariance->view_field_px, "covariance view_field_px");
    EXPECT_EQ(x.covariance->includes_intrinsics, y.covariance->includes_intrinsics);
    EXPECT_EQ(x.covariance->parameters, y.covariance->parameters);
    ASSERT_EQ(x.covariance->matrix.rows(), y.covariance->matrix.rows());
    for (Eigen::Index i = 0; i < x.covariance->matrix.size(); ++i) {
      expect_same_bits(x.covariance->matrix.data()[i], y.covariance->matrix.data()[i], "covariance entry");
    }
  }
  ASSERT_EQ(x.validation_3d.has_value(), y.validation_3d.has_value());
  if (x.validation_3d) {
    const auto same = [&](const Validation3dFigures& a, const Validation3dFigures& b) {
      EXPECT_EQ(a.sets, b.sets);
      EXPECT_EQ(a.lengths, b.lengths);
      for (const auto& [e, f] :
           {std::pair{a.length_error_mm, b.length_error_mm}, {a.shape_error_mm, b.shape_error_mm}}) {
        expect_same_bits(e.rms, f.rms, "rms");
        expect_same_bits(e.max, f.max, "max");
        expect_same_bits(e.predicted_rms, f.predicted_rms, "predicted_rms");
      }
    };
    ASSERT_EQ(x.validation_3d->pairs.size(), y.validation_3d->pairs.size());
    for (std::size_t i = 0; i < x.validation_3d->pairs.size(); ++i) {
      EXPECT_EQ(x.validation_3d->pairs[i].a, y.validation_3d->pairs[i].a);
      EXPECT_EQ(x.validation_3d->pairs[i].b, y.validation_3d->pairs[i].b);
      same(x.validation_3d->pairs[i].figures, y.validation_3d->pairs[i].figures);
    }
    same(x.validation_3d->all, y.validation_3d->all);
    ASSERT_EQ(x.validation_3d->held_out.has_value(), y.validation_3d->held_out.has_value());
    if (x.validation_3d->held_out) same(*x.validation_3d->held_out, *y.validation_3d->held_out);
  }
  EXPECT_EQ(x.inputs.session, y.inputs.session);
  EXPECT_EQ(x.inputs.set_ids, y.inputs.set_ids);
  EXPECT_EQ(x.inputs.session_yaml_sha256, y.inputs.session_yaml_sha256);
  EXPECT_EQ(x.inputs.rigcal_version, y.inputs.rigcal_version);
  EXPECT_EQ(x.inputs.intrinsics_file, y.inputs.intrinsics_file);
  EXPECT_EQ(x.inputs.corners_file, y.inputs.corners_file);
}

// The n-th (0-based) ```yaml block after heading in docs/formats.md: the documented examples
// must be files the code reads.
std::string docs_example(const std::string& heading, int n = 0) {
  const std::string doc = read_file(std::string(RIGCAL_SOURCE_DIR) + "/docs/formats.md");
  std::size_t at = doc.find("\n" + heading + "\n");
  EXPECT_NE(at, std::string::npos) << heading;
  if (at == std::string::npos) return "";
  for (int k = 0; k <= n; ++k) at = doc.find("```yaml\n", at + 1);
  const std::size_t end = doc.find("```", at + 8);
  return doc.substr(at + 8, end - at - 8);
}

TEST(CalibrationFile, ExampleInDocsFormatsIsValid) {
  const CalibrationResult r = parse_calibration(docs_example("## calibration.yaml"), "docs/formats.md");
  ASSERT_EQ(r.cameras.size(), 2u);
  EXPECT_EQ(r.cameras[1].side, Side::kBack);
  EXPECT_EQ(r.correlations.at(0).b, "n");
  EXPECT_EQ(r.inputs.session_yaml_sha256, sha256_hex("example"));
}

// The validation_3d and covariance examples, added to the file example, read as documented.
TEST(CalibrationFile, MeasurementExamplesInDocsFormatsAreValid) {
  const std::string text = docs_example("## calibration.yaml") + docs_example("## calibration.yaml", 1) +
                           docs_example("## calibration.yaml", 2);
  const CalibrationResult r = parse_calibration(text, "docs/formats.md");
  ASSERT_TRUE(r.validation_3d.has_value());
  EXPECT_EQ(r.validation_3d->pairs.at(0).figures.lengths, 74620);
  ASSERT_TRUE(r.covariance.has_value());
  EXPECT_EQ(r.covariance->parameters.size(), 7u);
  EXPECT_EQ(r.covariance->matrix(6, 6), 1e-8);
}

TEST(CalibrationFile, RoundTripIsBitExact) {
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const CalibrationResult r = random_result(seed);
    expect_equal(parse_calibration(calibration_to_yaml(r), "calibration.yaml"), r);
  }
}

TEST(CalibrationFile, NonFiniteStatisticsAndEmptySectionsSurvive) {
  CalibrationResult r = random_result(7);
  r.cameras[2].sigma.intrinsics[4] = std::numeric_limits<double>::quiet_NaN();  // skew not observable
  r.cameras[2].sigma.t_mm.x() = std::numeric_limits<double>::infinity();
  r.residuals.rms_px = std::numeric_limits<double>::quiet_NaN();
  r.correlations[1].value = std::numeric_limits<double>::quiet_NaN();
  r.cameras[1].t_mm.y() = -0.0;
  expect_equal(parse_calibration(calibration_to_yaml(r), "c.yaml"), r);
  r.sets.clear();
  r.correlations.clear();
  r.inputs = CalibrationInputs();
  expect_equal(parse_calibration(calibration_to_yaml(r), "c.yaml"), r);
}

int line_of_replacement(const std::string& original, const std::string& from, const std::string& to) {
  const std::size_t pos = original.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  return 1 + static_cast<int>(
                 std::count(original.begin(), original.begin() + static_cast<std::ptrdiff_t>(pos), '\n') +
                 std::count(to.begin(), to.end(), '\n'));
}

// A small file written by hand so that replacements can address single lines.
const char* const kSmall = R"(master: cam1
glass:
  thickness_mm: {value: 4, sigma: 0.01, estimated: true}
  refractive_index: {value: 1.5, sigma: 0.001, estimated: true}
cameras:
  - name: cam1
    side: front
    image_size: [640, 480]
    K: [[500, 0, 320], [0, 500, 240], [0, 0, 1]]
    dist: [0, 0, 0, 0, 0]
    R: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
    t_mm: [0, 0, 0]
  - name: cam2
    side: back
    image_size: [640, 480]
    K: [[500, 0, 320], [0, 500, 240], [0, 0, 1]]
    dist: [0, 0, 0, 0, 0]
    R: [[0, -1, 0], [1, 0, 0], [0, 0, 1]]
    t_mm: [100, 0, 0]
sets:
  - id: 1
    board_R: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
    board_t_mm: [0, 0, 400]
correlations:
  - {a: n, b: d, value: 0.5}
rejected_views:
  - {set: 4, camera: cam2, kind: global, rms_px: 31.5, reason: "a frame of another trigger?"}
camera_moves:
  - {camera: cam2, between: [7, 8], translation_mm: 0.3, rotation_deg: 0.01}
validation_3d:
  pairs:
    - cameras: [cam1, cam2]
      sets: 1
      lengths: 3731
      length_error_mm: {rms: 0.004, max: 0.02, predicted_rms: 0.0035}
      shape_error_mm: {rms: 0.009, max: 0.03, predicted_rms: 0.008}
  all: {sets: 1, lengths: 3731, length_error_mm: {rms: 0.004, max: 0.02}, shape_error_mm: {rms: 0.009, max: 0.03}}
inputs:
  session: s
  set_ids: [1]
  session_yaml_sha256: ""
  rigcal_version: 0.1.0
covariance:
  noise_px: 0.1
  includes_intrinsics: true
  parameters: [cam2.tx, n, cam1.fx]
  matrix:
    - [1e-6, 2e-7, 0]
    - [2e-7, 4e-8, 0]
    - [0, 0, 0.25]
)";

void expect_error(const std::string& from, const std::string& to, const std::string& key,
                  const std::string& says) {
  const std::string text = [&] {
    std::string t = kSmall;
    const std::size_t pos = t.find(from);
    if (pos != std::string::npos) t.replace(pos, from.size(), to);
    return t;
  }();
  const int line = line_of_replacement(kSmall, from, to);
  try {
    parse_calibration(text, "c.yaml");
    ADD_FAILURE() << "no FormatError for " << key;
  } catch (const FormatError& e) {
    EXPECT_EQ(e.line(), line) << e.what();
    EXPECT_EQ(e.key(), key) << e.what();
    const std::string prefix = "c.yaml:" + std::to_string(line) + ": " + key + " ";
    EXPECT_EQ(std::string(e.what()).substr(0, prefix.size()), prefix) << e.what();
    EXPECT_NE(std::string(e.what()).find(says), std::string::npos) << e.what();
  }
}

TEST(CalibrationFile, SmallHandWrittenFileReadsWithDefaults) {
  const CalibrationResult r = parse_calibration(kSmall, "c.yaml");
  ASSERT_EQ(r.cameras.size(), 2u);
  EXPECT_EQ(r.cameras[1].side, Side::kBack);
  EXPECT_EQ(r.cameras[1].R(0, 1), -1);
  EXPECT_EQ(r.cameras[1].t_mm.x(), 100);
  EXPECT_EQ(r.cameras[0].K(0, 2), 320);
  EXPECT_EQ(r.cameras[0].residuals.count, 0);  // optional, default
  EXPECT_EQ(r.cameras[0].sigma.intrinsics[0], 0);
  EXPECT_EQ(r.sets.at(0).board_t_mm.z(), 400);
  EXPECT_EQ(r.refractive_index.value, 1.5);
  ASSERT_EQ(r.rejected_views.size(), 1u);
  EXPECT_EQ(r.rejected_views[0].camera, "cam2");
  EXPECT_FALSE(r.rejected_views[0].intrinsic);
  ASSERT_EQ(r.camera_moves.size(), 1u);
  EXPECT_EQ(r.camera_moves[0].first_set_after, 8);
  ASSERT_TRUE(r.covariance.has_value());
  EXPECT_EQ(r.covariance->parameters.at(2), "cam1.fx");
  EXPECT_EQ(r.covariance->matrix(1, 0), 2e-7);
  EXPECT_EQ(r.covariance->view_field_px, 0);  // a file of before the key: no such term
  ASSERT_TRUE(r.validation_3d.has_value());
  EXPECT_EQ(r.validation_3d->pairs.at(0).b, "cam2");
  EXPECT_EQ(r.validation_3d->all.length_error_mm.predicted_rms, 0);  // optional, default
  // A file from before the measurement keys still loads, with neither.
  std::string unmeasured = kSmall;
  unmeasured.erase(unmeasured.find("covariance:"));
  unmeasured.erase(unmeasured.find("validation_3d:"),
                   unmeasured.find("inputs:") - unmeasured.find("validation_3d:"));
  const CalibrationResult older = parse_calibration(unmeasured, "older.yaml");
  EXPECT_FALSE(older.covariance.has_value());
  EXPECT_FALSE(older.validation_3d.has_value());
  // A file from before the view screen (neither key) still loads, with nothing rejected.
  std::string old = kSmall;
  old.erase(old.find("rejected_views:"), old.find("inputs:") - old.find("rejected_views:"));
  const CalibrationResult before = parse_calibration(old, "old.yaml");
  EXPECT_TRUE(before.rejected_views.empty());
  EXPECT_TRUE(before.camera_moves.empty());
}

TEST(CalibrationFileErrors, EachClassNamesLineAndKey) {
  expect_error("master: cam1", "master: cam9", "master", "must be one of the cameras, got cam9");
  expect_error("  - name: cam2", "  - name: cam1", "cameras[1].name", "must be unique");
  expect_error("    side: back", "    side: left", "cameras[1].side", "must be one of front|back, got left");
  expect_error("    R: [[0, -1, 0]", "    R: [[0, -2, 0]", "cameras[1].R", "must be a rotation matrix");
  expect_error("    R: [[0, -1, 0], [1, 0, 0], [0, 0, 1]]", "    R: [[0, 1, 0], [1, 0, 0], [0, 0, 1]]",
               "cameras[1].R", "determinant +1");
  expect_error("    R: [[0, -1, 0], [1, 0, 0], [0, 0, 1]]", "    R: [[0, -1, 0], [1, 0, 0]]", "cameras[1].R",
               "must be a 3x3 matrix");
  expect_error("    t_mm: [100, 0, 0]", "    t_mm: [100, 0]", "cameras[1].t_mm",
               "must be a list of 3 numbers");
  expect_error("    t_mm: [100, 0, 0]", "    t_mm: [100, x, 0]", "cameras[1].t_mm[1]",
               "must be a number, got x");
  expect_error("    dist: [0, 0, 0, 0, 0]", "    dist: [0, 0, 0, 0]", "cameras[0].dist",
               "must be [k1, k2, p1, p2, k3]");
  expect_error("    K: [[500, 0, 320], [0, 500, 240], [0, 0, 1]]",
               "    K: [[500, 0, 320], [0, 500, 240], [0, 1, 1]]", "cameras[0].K",
               "must be [[fx, skew, cx], [0, fy, cy], [0, 0, 1]]");
  expect_error("    t_mm: [100, 0, 0]", "    t_mm: [100, 0, 0]\n    tmm: 1", "cameras[1].tmm",
               "is not a known key");
  expect_error("  refractive_index: {value: 1.5,", "  refractive_index: {value: high,",
               "glass.refractive_index.value", "must be a number, got high");
  expect_error("sigma: 0.001, estimated: true", "sigma: 0.001, estimated: 1",
               "glass.refractive_index.estimated", "must be true or false, got 1");
  expect_error("  thickness_mm: {value: 4, sigma: 0.01,", "  thickness_mm: {value: 4, sigma: -0.01,",
               "glass.thickness_mm.sigma", "must be >= 0 (or .nan), got -0.01");
  expect_error("  - id: 1", "  - id: -1", "sets[0].id", "must be in [0, 999999], got -1");
  expect_error("    board_t_mm: [0, 0, 400]", "    board_t_mm: [0, 0, 400]\n    count: -3", "sets[0].count",
               "must be >= 0, got -3");
  expect_error("value: 0.5}", "value: 1.5}", "correlations[0].value",
               "must be in [-1, 1] (or .nan), got 1.5");
  expect_error("kind: global", "kind: local", "rejected_views[0].kind", "must be global or intrinsic");
  expect_error("rms_px: 31.5", "rms_px: -1", "rejected_views[0].rms_px", "must be >= 0, got -1");
  expect_error("between: [7, 8]", "between: [7]", "camera_moves[0].between", "must be two set ids");
  expect_error("translation_mm: 0.3", "translation_mm: far", "camera_moves[0].translation_mm",
               "must be a number, got far");
  expect_error("  session_yaml_sha256: \"\"", "  session_yaml_sha256: abc", "inputs.session_yaml_sha256",
               "must be 64 lower-case hex digits");
  expect_error("  set_ids: [1]", "  set_ids: [1, b]", "inputs.set_ids[1]", "must be an integer, got b");
  expect_error("    - cameras: [cam1, cam2]", "    - cameras: [cam1, cam7]",
               "validation_3d.pairs[0].cameras[1]", "must be one of the cameras, got cam7");
  expect_error("      lengths: 3731", "      lengths: -1", "validation_3d.pairs[0].lengths", "must be >= 0");
  expect_error("  parameters: [cam2.tx, n, cam1.fx]", "  parameters: [cam2.tx, n, cam9.fx]",
               "covariance.parameters[2]", "of a listed camera, got cam9.fx");
  expect_error("  parameters: [cam2.tx, n, cam1.fx]", "  parameters: [cam2.tx, n, n]",
               "covariance.parameters[2]", "must name each parameter once");
  expect_error("    - [0, 0, 0.25]", "    - [0, 0, -0.25]", "covariance.matrix[2]",
               "has a negative variance on the diagonal");
  expect_error("    - [2e-7, 4e-8, 0]", "    - [3e-7, 4e-8, 0]", "covariance.matrix[1]",
               "is not symmetric with row 0");
  expect_error("    - [0, 0, 0.25]", "    - [0, 0]", "covariance.matrix[2]", "must be a row of 3 numbers");
  expect_error("  includes_intrinsics: true", "  includes_intrinsics: yes please",
               "covariance.includes_intrinsics", "must be true or false");
  {  // missing keys
    std::string t = kSmall;
    t.replace(t.find("    t_mm: [100, 0, 0]\n"), 22, "");
    try {
      parse_calibration(t, "c.yaml");
      ADD_FAILURE() << "no error";
    } catch (const FormatError& e) {
      EXPECT_EQ(e.key(), "cameras[1].t_mm");
      EXPECT_EQ(e.line(), line_of_replacement(kSmall, "  - name: cam2", "  - name: cam2")) << e.what();
    }
    try {
      parse_calibration("master: a\ncameras: []\n", "c.yaml");
      ADD_FAILURE() << "no error";
    } catch (const FormatError& e) {
      EXPECT_EQ(e.key(), "glass");
      EXPECT_EQ(std::string(e.what()), "c.yaml: glass is required, got nothing");
    }
  }
}

TEST(CalibrationFileErrors, MalformedYaml) {
  try {
    parse_calibration("master: cam1\nglass: {thickness_mm: {value: 4}\n", "c.yaml");
    FAIL() << "no error";
  } catch (const FormatError& e) {
    EXPECT_GE(e.line(), 2) << e.what();
    EXPECT_NE(std::string(e.what()).find("malformed YAML"), std::string::npos) << e.what();
  }
}

class CalibrationDir : public ::testing::Test {
 protected:
  test::ScratchDir scratch_{"calibration-file-test"};
  const fs::path dir_ = scratch_.path();
};

TEST_F(CalibrationDir, SaveAndLoad) {
  const CalibrationResult r = random_result(99);
  const std::string path = (dir_ / "calibration.yaml").string();
  save_calibration(path, r);
  expect_equal(load_calibration(path), r);
  EXPECT_EQ(read_file(path), calibration_to_yaml(r));
}

TEST_F(CalibrationDir, LoadOfAMissingFileIsAFormatError) {
  const std::string path = (dir_ / "none.yaml").string();
  try {
    load_calibration(path);
    FAIL() << "no error";
  } catch (const FormatError& e) {
    EXPECT_EQ(e.file(), path);
    EXPECT_EQ(e.line(), 0);
    EXPECT_NE(std::string(e.what()).find("No such file"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace rigcal
