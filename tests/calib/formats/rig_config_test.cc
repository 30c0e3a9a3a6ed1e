#include "rigcal/calib/formats/rig_config.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include "rigcal/calib/formats/atomic_file.h"
#include "rigcal/calib/formats/format_error.h"
#include "support/scratch_dir.h"

namespace rigcal {
namespace {

namespace fs = std::filesystem;

// A rig with every field away from its default, and doubles that only survive a bit-exact writer.
RigConfig unusual_rig() {
  RigConfig rig;
  rig.name = "test-rig_2";
  rig.master = "back_1";
  CameraConfig a;
  a.name = "front-0";
  a.device = "40012345";  // looks like a number: must come back as the string
  a.backend = Backend::kAravis;
  a.side = Side::kFront;
  a.width = 2592;
  a.height = 2048;
  a.pixel_format = "BayerRG12p";
  a.exposure_us = 1.0 / 3.0;
  a.gain_db = 0.1;
  a.packet_size = 8192;
  a.packet_delay_ns = 2500;
  CameraConfig b;
  b.name = "back_1";
  b.device = "/data/replay/session-1";
  b.backend = Backend::kFake;
  b.side = Side::kBack;
  b.width = 640;
  b.height = 480;
  b.pixel_format = "Mono16";
  b.exposure_us = 12345.678901234567;
  b.gain_db = 23.999999999999996;
  b.fake.latency_ms = 2.5e-3;
  b.fake.jitter_ms = M_PI;
  b.fake.drop_probability = 0.3;
  b.fake.disconnect_after = 17;
  b.fake.seed = 18446744073709551615ull;
  rig.cameras = {a, b};
  rig.board.cols = 14;
  rig.board.rows = 13;
  rig.board.square_mm = 12.000000000000002;
  rig.board.glass.thickness_mm = 4.1;
  rig.board.glass.refractive_index = 1.517;
  rig.board.glass.estimate_index = false;
  rig.board.glass.estimate_thickness = true;
  rig.trigger.mode = TriggerMode::kAction;
  rig.trigger.line = "Line3";
  rig.trigger.timeout_ms = 250;
  rig.trigger.max_spread_ms = 1e-300;
  rig.trigger.action_device_key = 0xdeadbeef;
  rig.trigger.action_group_key = 7;
  rig.trigger.action_group_mask = 0xffffffff;
  rig.storage.root = "true";  // looks like a boolean
  rig.storage.format = "png";
  rig.storage.png_compression = 9;
  rig.daemon.socket = "/tmp/x y/acq.sock";
  rig.quality.max_rms_px = 0.35;
  rig.quality.min_global_sets = 12;
  rig.quality.min_intrinsic_sets = 0;
  rig.quality.target_sigma_mm = 0.02;
  rig.quality.target_sigma_deg = 0.003;
  rig.quality.target_sigma_index = 1e-4;
  rig.quality.target_sigma_focal_px = 0.25;
  rig.quality.target_sigma_principal_px = 0.4;
  rig.quality.max_motion_px = 0.25;
  rig.auto_capture.enabled = true;
  rig.auto_capture.still_s = 0.75;
  rig.auto_capture.still_px = 0.5;
  rig.auto_capture.min_distance_mm = 0;
  rig.auto_capture.min_distance_deg = 7.5;
  rig.calibration.fix_aspect_ratio = true;
  rig.calibration.fix_k3 = true;
  rig.calibration.fix_tangential = true;
  rig.calibration.refine_intrinsics = true;
  rig.calibration.robust_loss = RobustLossKind::kCauchy;
  rig.calibration.loss_scale_px = 0.7;
  rig.calibration.outlier_sigmas = 0;
  return rig;
}

// Bit-exact double comparison (also tells -0 from 0).
void expect_same(double a, double b, const char* what) {
  EXPECT_EQ(std::signbit(a), std::signbit(b)) << what;
  EXPECT_EQ(a, b) << what;
}

void expect_equal(const RigConfig& x, const RigConfig& y) {
  EXPECT_EQ(x.name, y.name);
  EXPECT_EQ(x.master, y.master);
  ASSERT_EQ(x.cameras.size(), y.cameras.size());
  for (std::size_t i = 0; i < x.cameras.size(); ++i) {
    SCOPED_TRACE("camera " + std::to_string(i));
    const CameraConfig& a = x.cameras[i];
    const CameraConfig& b = y.cameras[i];
    EXPECT_EQ(a.name, b.name);
    EXPECT_EQ(a.device, b.device);
    EXPECT_EQ(a.backend, b.backend);
    EXPECT_EQ(a.side, b.side);
    EXPECT_EQ(a.width, b.width);
    EXPECT_EQ(a.height, b.height);
    EXPECT_EQ(a.pixel_format, b.pixel_format);
    expect_same(a.exposure_us, b.exposure_us, "exposure_us");
    expect_same(a.gain_db, b.gain_db, "gain_db");
    EXPECT_EQ(a.packet_size, b.packet_size);
    EXPECT_EQ(a.packet_delay_ns, b.packet_delay_ns);
    expect_same(a.fake.latency_ms, b.fake.latency_ms, "latency_ms");
    expect_same(a.fake.jitter_ms, b.fake.jitter_ms, "jitter_ms");
    expect_same(a.fake.drop_probability, b.fake.drop_probability, "drop_probability");
    EXPECT_EQ(a.fake.disconnect_after, b.fake.disconnect_after);
    EXPECT_EQ(a.fake.seed, b.fake.seed);
  }
  EXPECT_EQ(x.board.cols, y.board.cols);
  EXPECT_EQ(x.board.rows, y.board.rows);
  expect_same(x.board.square_mm, y.board.square_mm, "square_mm");
  expect_same(x.board.glass.thickness_mm, y.board.glass.thickness_mm, "thickness_mm");
  expect_same(x.board.glass.refractive_index, y.board.glass.refractive_index, "refractive_index");
  EXPECT_EQ(x.board.glass.estimate_index, y.board.glass.estimate_index);
  EXPECT_EQ(x.board.glass.estimate_thickness, y.board.glass.estimate_thickness);
  EXPECT_EQ(x.trigger.mode, y.trigger.mode);
  EXPECT_EQ(x.trigger.line, y.trigger.line);
  EXPECT_EQ(x.trigger.timeout_ms, y.trigger.timeout_ms);
  expect_same(x.trigger.max_spread_ms, y.trigger.max_spread_ms, "max_spread_ms");
  EXPECT_EQ(x.trigger.action_device_key, y.trigger.action_device_key);
  EXPECT_EQ(x.trigger.action_group_key, y.trigger.action_group_key);
  EXPECT_EQ(x.trigger.action_group_mask, y.trigger.action_group_mask);
  EXPECT_EQ(x.storage.root, y.storage.root);
  EXPECT_EQ(x.storage.format, y.storage.format);
  EXPECT_EQ(x.storage.png_compression, y.storage.png_compression);
  EXPECT_EQ(x.daemon.socket, y.daemon.socket);
  expect_same(x.quality.max_rms_px, y.quality.max_rms_px, "max_rms_px");
  expect_same(x.quality.max_motion_px, y.quality.max_motion_px, "max_motion_px");
  EXPECT_EQ(x.quality.min_global_sets, y.quality.min_global_sets);
  EXPECT_EQ(x.quality.min_intrinsic_sets, y.quality.min_intrinsic_sets);
  expect_same(x.quality.target_sigma_mm, y.quality.target_sigma_mm, "target_sigma_mm");
  expect_same(x.quality.target_sigma_deg, y.quality.target_sigma_deg, "target_sigma_deg");
  expect_same(x.quality.target_sigma_index, y.quality.target_sigma_index, "target_sigma_index");
  expect_same(x.quality.target_sigma_focal_px, y.quality.target_sigma_focal_px, "target_sigma_focal_px");
  expect_same(x.quality.target_sigma_principal_px, y.quality.target_sigma_principal_px,
              "target_sigma_principal_px");
  EXPECT_EQ(x.auto_capture.enabled, y.auto_capture.enabled);
  expect_same(x.auto_capture.still_s, y.auto_capture.still_s, "still_s");
  expect_same(x.auto_capture.still_px, y.auto_capture.still_px, "still_px");
  expect_same(x.auto_capture.min_distance_mm, y.auto_capture.min_distance_mm, "min_distance_mm");
  expect_same(x.auto_capture.min_distance_deg, y.auto_capture.min_distance_deg, "min_distance_deg");
  EXPECT_EQ(x.calibration.fix_aspect_ratio, y.calibration.fix_aspect_ratio);
  EXPECT_EQ(x.calibration.fix_k3, y.calibration.fix_k3);
  EXPECT_EQ(x.calibration.fix_tangential, y.calibration.fix_tangential);
  EXPECT_EQ(x.calibration.refine_intrinsics, y.calibration.refine_intrinsics);
  EXPECT_EQ(x.calibration.robust_loss, y.calibration.robust_loss);
  expect_same(x.calibration.loss_scale_px, y.calibration.loss_scale_px, "loss_scale_px");
  expect_same(x.calibration.outlier_sigmas, y.calibration.outlier_sigmas, "outlier_sigmas");
}

// A minimal valid rig file; the error tests below each change one line of it.
const char* const kMinimalRig = R"(rig:
  name: bench
  master: cam1
cameras:
  - name: cam1
    device: "21234567"
    side: front
    image_size: [2592, 2048]
  - name: cam2
    device: "21234568"
    side: back
    image_size: [2592, 2048]
board:
  inner_corners: [14, 13]
  square_mm: 12
  glass:
    thickness_mm: 4
trigger:
  max_spread_ms: 5
)";

// 1-based line of the first line containing needle: the independent truth for error lines.
int line_containing(const std::string& text, const std::string& needle) {
  int line = 1;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t end = text.find('\n', start);
    const std::string l = text.substr(start, end == std::string::npos ? std::string::npos : end - start);
    if (l.find(needle) != std::string::npos) return line;
    if (end == std::string::npos) break;
    start = end + 1;
    ++line;
  }
  ADD_FAILURE() << "no line contains " << needle;
  return -1;
}

std::string replace_once(std::string text, const std::string& from, const std::string& to) {
  const std::size_t pos = text.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  if (pos != std::string::npos) text.replace(pos, from.size(), to);
  return text;
}

FormatError parse_error(const std::string& text) {
  try {
    parse_rig_config(text, "rig.yaml");
  } catch (const FormatError& e) {
    return e;
  }
  ADD_FAILURE() << "no FormatError for:\n" << text;
  return FormatError("", 0, "", "");
}

// Asserts the error names rig.yaml, the expected line and key, and says what was expected.
void expect_error(const std::string& text, int line, const std::string& key, const std::string& says) {
  const FormatError e = parse_error(text);
  EXPECT_EQ(e.file(), "rig.yaml");
  EXPECT_EQ(e.line(), line) << e.what();
  EXPECT_EQ(e.key(), key) << e.what();
  const std::string prefix =
      "rig.yaml" + (line > 0 ? ":" + std::to_string(line) : std::string()) + ": " + key + " ";
  EXPECT_EQ(std::string(e.what()).substr(0, prefix.size()), prefix) << e.what();
  EXPECT_NE(std::string(e.what()).find(says), std::string::npos) << e.what();
}

void expect_value_error(const std::string& from, const std::string& to, const std::string& key,
                        const std::string& says) {
  // The error is on the last line the replacement wrote.
  const std::string text = replace_once(kMinimalRig, from, to);
  expect_error(text, line_containing(text, to.substr(to.rfind('\n') + 1)), key, says);
}

TEST(RigConfig, RoundTripKeepsEveryField) {
  const RigConfig rig = unusual_rig();
  const std::string yaml = rig_config_to_yaml(rig);
  expect_equal(parse_rig_config(yaml, "written.yaml"), rig);
}

TEST(RigConfig, RoundTripOfRandomDoublesIsBitExact) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> unit(0, 1);
  std::uniform_int_distribution<int> exponent(-300, 300);
  for (int k = 0; k < 500; ++k) {
    RigConfig rig = unusual_rig();
    rig.board.square_mm = unit(rng) * std::pow(10.0, exponent(rng)) + 1e-300;
    rig.cameras[0].exposure_us = std::nextafter(unit(rng) * 1e6, 2e6);
    rig.cameras[1].fake.jitter_ms = std::ldexp(unit(rng), -1000);  // subnormal range
    const RigConfig back = parse_rig_config(rig_config_to_yaml(rig), "r.yaml");
    ASSERT_EQ(back.board.square_mm, rig.board.square_mm);
    ASSERT_EQ(back.cameras[0].exposure_us, rig.cameras[0].exposure_us);
    ASSERT_EQ(back.cameras[1].fake.jitter_ms, rig.cameras[1].fake.jitter_ms);
  }
}

TEST(RigConfig, OptionalKeysTakeTheDocumentedDefaults) {
  const RigConfig rig = parse_rig_config(kMinimalRig, "rig.yaml");
  const CameraConfig defaults;
  ASSERT_EQ(rig.cameras.size(), 2u);
  EXPECT_EQ(rig.cameras[0].device, "21234567");
  EXPECT_EQ(rig.cameras[0].backend, Backend::kAravis);
  EXPECT_EQ(rig.cameras[1].side, Side::kBack);
  EXPECT_EQ(rig.cameras[0].pixel_format, defaults.pixel_format);
  EXPECT_EQ(rig.cameras[0].exposure_us, defaults.exposure_us);
  EXPECT_EQ(rig.board.glass.refractive_index, GlassConfig().refractive_index);
  EXPECT_EQ(rig.board.glass.estimate_index, GlassConfig().estimate_index);
  EXPECT_EQ(rig.trigger.mode, TriggerMode::kSoftware);
  EXPECT_EQ(rig.trigger.timeout_ms, TriggerConfig().timeout_ms);
  EXPECT_EQ(rig.storage.root, StorageConfig().root);  // parse leaves relative paths as written
  EXPECT_EQ(rig.daemon.socket, DaemonConfig().socket);
  EXPECT_EQ(rig.quality.min_global_sets, QualityConfig().min_global_sets);
  EXPECT_EQ(rig.quality.max_motion_px, 0.5);
  EXPECT_EQ(rig.calibration.fix_aspect_ratio, CalibrationConfig().fix_aspect_ratio);
  EXPECT_EQ(rig.calibration.robust_loss, CalibrationConfig().robust_loss);
  EXPECT_EQ(rig.calibration.outlier_sigmas, CalibrationConfig().outlier_sigmas);
  EXPECT_EQ(rig.master_index(), 0);
  EXPECT_EQ(rig.camera_index("cam2"), 1);
  EXPECT_EQ(rig.camera_index("cam9"), -1);
}

TEST(RigConfig, HexAndQuotedStringsAreRead) {
  const std::string text = std::string(kMinimalRig) + "  action_device_key: 0x0000BEEF\n  line: '0'\n";
  const RigConfig rig = parse_rig_config(text, "rig.yaml");
  EXPECT_EQ(rig.trigger.action_device_key, 0xbeefu);
  EXPECT_EQ(rig.trigger.line, "0");
}

TEST(RigConfigErrors, MalformedYamlGivesTheParsersLine) {
  const std::string text = replace_once(kMinimalRig, "  square_mm: 12\n", "  square_mm: [12\n");
  const FormatError e = parse_error(text);
  EXPECT_EQ(e.file(), "rig.yaml");
  // The unclosed flow sequence is detected at or after its opening line.
  EXPECT_GE(e.line(), line_containing(text, "square_mm: [12"));
  EXPECT_NE(std::string(e.what()).find("malformed YAML"), std::string::npos) << e.what();
  EXPECT_EQ(std::string(e.what()).rfind("rig.yaml:" + std::to_string(e.line()) + ": ", 0), 0u) << e.what();

  const FormatError tab = parse_error("rig:\n  name: a\n   master: [\n");
  EXPECT_GE(tab.line(), 2) << tab.what();
}

TEST(RigConfigErrors, DocumentMustBeAMapping) {
  EXPECT_EQ(std::string(parse_error("").what()),
            "rig.yaml:1: the document must be a mapping, got an empty document");
  const std::string long_text =
      "just some text that goes on and on\n  and on across lines until it is very long indeed";
  const std::string what = parse_error(long_text).what();
  EXPECT_NE(what.find("must be a mapping, got just some text"), std::string::npos) << what;
  EXPECT_LT(what.size(), 140u) << what;
  EXPECT_NE(std::string(parse_error("- a\n- b\n").what()).find("must be a mapping"), std::string::npos);
}

TEST(RigConfigErrors, NegativeSquareNamesLineAndKey) {
  expect_value_error("square_mm: 12", "square_mm: -12", "board.square_mm", "must be > 0, got -12");
  const std::string text = replace_once(kMinimalRig, "square_mm: 12", "square_mm: -12");
  EXPECT_EQ(std::string(parse_error(text).what()),
            "rig.yaml:" + std::to_string(line_containing(text, "square_mm")) +
                ": board.square_mm must be > 0, got -12");
  expect_value_error("square_mm: 12", "square_mm: 0", "board.square_mm", "must be > 0, got 0");
}

TEST(RigConfigErrors, WrongTypes) {
  expect_value_error("square_mm: 12", "square_mm: twelve", "board.square_mm", "must be a number, got twelve");
  expect_value_error("square_mm: 12", "square_mm: \"12\"", "board.square_mm", "must be a number, got \"12\"");
  expect_value_error("square_mm: 12", "square_mm: [12]", "board.square_mm", "must be a number, got [12]");
  expect_value_error("square_mm: 12", "square_mm:", "board.square_mm", "must be a number, got null");
  expect_value_error("inner_corners: [14, 13]", "inner_corners: [14.5, 13]", "board.inner_corners[0]",
                     "must be an integer, got 14.5");
  expect_value_error("inner_corners: [14, 13]", "inner_corners: 14", "board.inner_corners",
                     "must be [cols, rows], got 14");
  expect_value_error("image_size: [2592, 2048]", "image_size: {w: 1}", "cameras[0].image_size",
                     "must be [width, height]");
  expect_value_error("thickness_mm: 4", "thickness_mm: 4\n    estimate_index: maybe",
                     "board.glass.estimate_index", "must be true or false, got maybe");
  expect_value_error("  name: bench", "  name: {a: 1}", "rig.name", "must be a string");
  {
    const std::string board =
        "board:\n  inner_corners: [14, 13]\n  square_mm: 12\n  glass:\n    thickness_mm: 4\n";
    const std::string text = replace_once(kMinimalRig, board, "board: 3\n");
    expect_error(text, line_containing(text, "board: 3"), "board", "must be a mapping, got 3");
  }
  {
    const std::string text =
        "cameras: {a: 1}\n" + std::string(kMinimalRig).substr(std::string(kMinimalRig).find("board:"));
    expect_error("rig: {name: r, master: a}\n" + text, 2, "cameras", "must be a sequence, got {a: 1}");
  }
  expect_value_error("max_spread_ms: 5", "max_spread_ms: .nan", "trigger.max_spread_ms", "must be a number");
  expect_value_error("max_spread_ms: 5", "timeout_ms: 99999999999", "trigger.timeout_ms",
                     "must be an integer");
}

TEST(RigConfigErrors, UnknownKeysAtEveryLevel) {
  expect_value_error("trigger:", "triger:", "triger", "is not a known key");
  expect_value_error("  master: cam1", "  master: cam1\n  owner: me", "rig.owner", "is not a known key");
  expect_value_error("    side: back", "    side: back\n    exposure: 5", "cameras[1].exposure",
                     "is not a known key");
  expect_value_error("    thickness_mm: 4", "    thickness_mm: 4\n    index: 1.5", "board.glass.index",
                     "is not a known key");
  expect_value_error("  max_spread_ms: 5", "  max_spread_ms: 5\n  spread: 5", "trigger.spread",
                     "is not a known key");
}

TEST(RigConfigErrors, RepeatedKey) {
  expect_value_error("  max_spread_ms: 5", "  max_spread_ms: 5\n  max_spread_ms: 6", "trigger.max_spread_ms",
                     "is given twice");
  const std::string text =
      replace_once(kMinimalRig, "  max_spread_ms: 5", "  max_spread_ms: 5\n  max_spread_ms: 6");
  EXPECT_EQ(parse_error(text).line(), line_containing(text, "max_spread_ms: 6"));
}

TEST(RigConfigErrors, MissingRequiredKeys) {
  {  // nested: at the line of the mapping's key
    const std::string text = replace_once(kMinimalRig, "  square_mm: 12\n", "");
    expect_error(text, line_containing(text, "board:"), "board.square_mm", "is required");
  }
  {
    const std::string text = replace_once(kMinimalRig, "    side: back\n", "");
    expect_error(text, line_containing(text, "- name: cam2"), "cameras[1].side", "is required");
  }
  {
    const std::string text =
        replace_once(kMinimalRig, "    thickness_mm: 4\n", "    refractive_index: 1.5\n");
    expect_error(text, line_containing(text, "glass:"), "board.glass.thickness_mm", "is required");
  }
  {  // top level: no line (FormatError line 0, message "rig.yaml: board is required, ...")
    const std::string text = replace_once(
        kMinimalRig, "board:\n  inner_corners: [14, 13]\n  square_mm: 12\n  glass:\n    thickness_mm: 4\n",
        "");
    const FormatError e = parse_error(text);
    EXPECT_EQ(e.line(), 0);
    EXPECT_EQ(e.key(), "board");
    EXPECT_EQ(std::string(e.what()), "rig.yaml: board is required, got nothing");
  }
}

TEST(RigConfigErrors, OutOfRangeValues) {
  expect_value_error("thickness_mm: 4", "thickness_mm: 4\n    refractive_index: 0.9",
                     "board.glass.refractive_index", "must be in [1, 4], got 0.9");
  expect_value_error("thickness_mm: 4", "thickness_mm: -1", "board.glass.thickness_mm",
                     "must be >= 0, got -1");
  expect_value_error("inner_corners: [14, 13]", "inner_corners: [14, 1]", "board.inner_corners[1]",
                     "must be in [2, 1000], got 1");
  expect_value_error("image_size: [2592, 2048]", "image_size: [0, 2048]", "cameras[0].image_size[0]",
                     "got 0");
  expect_value_error("image_size: [2592, 2048]", "image_size: [2592, 2048, 3]", "cameras[0].image_size",
                     "must be [width, height], got [2592, 2048, 3]");
  expect_value_error("max_spread_ms: 5", "max_spread_ms: 0", "trigger.max_spread_ms", "must be > 0, got 0");
  expect_value_error("max_spread_ms: 5", "max_spread_ms: 5\nquality:\n  max_motion_px: -0.5",
                     "quality.max_motion_px", "must be >= 0, got -0.5");
  expect_value_error("max_spread_ms: 5", "max_spread_ms: -2", "trigger.max_spread_ms", "must be > 0, got -2");
  expect_value_error("max_spread_ms: 5", "timeout_ms: 0", "trigger.timeout_ms", "must be >= 1, got 0");
  expect_value_error("max_spread_ms: 5", "action_group_key: -1", "trigger.action_group_key", "got -1");
  expect_value_error("max_spread_ms: 5", "action_group_key: 0x100000000", "trigger.action_group_key",
                     "got 0x100000000");
  expect_value_error("    side: back", "    side: back\n    exposure_us: 0", "cameras[1].exposure_us",
                     "must be > 0, got 0");
  expect_value_error("    side: back", "    side: back\n    gain_db: -3", "cameras[1].gain_db",
                     "must be >= 0");
  expect_value_error("max_spread_ms: 5", "max_spread_ms: 5\nstorage:\n  png_compression: 10",
                     "storage.png_compression", "must be in [0, 9], got 10");
  expect_value_error("max_spread_ms: 5", "max_spread_ms: 5\nquality:\n  min_global_sets: 0",
                     "quality.min_global_sets", "must be >= 1, got 0");
  expect_value_error("max_spread_ms: 5", "max_spread_ms: 5\nquality:\n  max_rms_px: -1", "quality.max_rms_px",
                     "must be > 0");
  expect_value_error("max_spread_ms: 5", "max_spread_ms: 5\nquality:\n  target_sigma_mm: 0",
                     "quality.target_sigma_mm", "must be > 0, got 0");
  expect_value_error("max_spread_ms: 5", "max_spread_ms: 5\nquality:\n  target_sigma_index: -1e-4",
                     "quality.target_sigma_index", "must be > 0");
  expect_value_error("max_spread_ms: 5", "max_spread_ms: 5\nauto_capture:\n  still_s: 0",
                     "auto_capture.still_s", "must be > 0, got 0");
  expect_value_error("max_spread_ms: 5", "max_spread_ms: 5\nauto_capture:\n  min_distance_deg: -1",
                     "auto_capture.min_distance_deg", "must be >= 0");
  expect_value_error("max_spread_ms: 5", "max_spread_ms: 5\nauto_capture:\n  enabled: maybe",
                     "auto_capture.enabled", "must be true or false");
  expect_value_error("    thickness_mm: 4", "    thickness_mm: 0\n    estimate_thickness: true",
                     "board.glass.estimate_thickness", "must be false");
}

TEST(RigConfigErrors, BadEnumValues) {
  expect_value_error("side: back", "side: behind", "cameras[1].side",
                     "must be one of front|back, got behind");
  expect_value_error("    side: back", "    side: back\n    backend: gige", "cameras[1].backend",
                     "must be one of aravis|fake, got gige");
  expect_value_error("max_spread_ms: 5", "mode: manual", "trigger.mode",
                     "must be one of software|action|hardware, got manual");
  expect_value_error("max_spread_ms: 5", "max_spread_ms: 5\nstorage:\n  format: tiff", "storage.format",
                     "must be one of png, got tiff");
  expect_value_error("    side: back", "    side: back\n    pixel_format: Mono9", "cameras[1].pixel_format",
                     "got Mono9");
  expect_value_error("max_spread_ms: 5", "max_spread_ms: 5\ncalibration:\n  robust_loss: tukey",
                     "calibration.robust_loss", "must be one of none|huber|cauchy, got tukey");
}

TEST(RigConfigErrors, NamesAndCrossChecks) {
  expect_value_error("- name: cam2", "- name: Cam 2", "cameras[1].name", "must match [a-z0-9_-]+, got Cam 2");
  expect_value_error("- name: cam2", "- name: \"\"", "cameras[1].name", "must match [a-z0-9_-]+, got \"\"");
  expect_value_error("  name: bench", "  name: bench.rig", "rig.name", "must match [a-z0-9_-]+");
  {
    const std::string text = replace_once(kMinimalRig, "- name: cam2", "- name: cam1");
    expect_error(text, line_containing(text, "device: \"21234568\"") - 1, "cameras[1].name",
                 "must be unique in the rig (first used on line " +
                     std::to_string(line_containing(text, "- name: cam1")) + ")");
  }
  expect_value_error("master: cam1", "master: cam7", "rig.master",
                     "must be one of the cameras (cam1, cam2), got cam7");
  expect_value_error("    device: \"21234568\"", "    device: \"\"", "cameras[1].device",
                     "must not be empty");
  {
    const std::string text = "rig: {name: r, master: a}\ncameras: []\n" +
                             std::string(kMinimalRig).substr(std::string(kMinimalRig).find("board:"));
    expect_error(text, 2, "cameras", "must list at least one camera");
  }
  expect_value_error("    side: back", "    side: back\n    fake: {seed: 3}", "cameras[1].fake",
                     "is only allowed with backend: fake");
  expect_value_error("    side: back", "    side: back\n    backend: fake\n    fake: {drop_probability: 1.5}",
                     "cameras[1].fake.drop_probability", "must be in [0, 1], got 1.5");
}

class RigConfigFiles : public ::testing::Test {
 protected:
  test::ScratchDir scratch_{"rig-config-test"};
  const fs::path dir_ = scratch_.path();
};

TEST_F(RigConfigFiles, LoadResolvesRelativePathsAgainstTheRigFile) {
  RigConfig rig = unusual_rig();
  rig.cameras[1].device = "replay/s1";
  rig.storage.root = "../sessions";
  rig.daemon.socket = "run/acq.sock";
  rig.cameras[0].device = "40012345";  // an aravis serial is never a path
  const std::string path = (dir_ / "sub" / "rig.yaml").string();
  fs::create_directories(dir_ / "sub");
  save_rig_config(path, rig);

  const RigConfig loaded = load_rig_config(path);
  EXPECT_EQ(loaded.cameras[1].device, (dir_ / "sub" / "replay" / "s1").string());
  EXPECT_EQ(loaded.storage.root, (dir_ / "sessions").string());
  EXPECT_EQ(loaded.daemon.socket, (dir_ / "sub" / "run" / "acq.sock").string());
  EXPECT_EQ(loaded.cameras[0].device, "40012345");

  const RigConfig parsed = parse_rig_config(read_file(path), path);
  EXPECT_EQ(parsed.cameras[1].device, "replay/s1");
  EXPECT_EQ(parsed.storage.root, "../sessions");
}

TEST_F(RigConfigFiles, LoadOfAMissingFileIsAFormatErrorNamingIt) {
  const std::string path = (dir_ / "nope.yaml").string();
  try {
    load_rig_config(path);
    FAIL() << "no error";
  } catch (const FormatError& e) {
    EXPECT_EQ(e.file(), path);
    EXPECT_EQ(e.line(), 0);
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("No such file"), std::string::npos) << e.what();
  }
}

TEST_F(RigConfigFiles, LoadErrorsNameThePathAsGiven) {
  const std::string path = (dir_ / "bad.yaml").string();
  std::ofstream(path) << replace_once(kMinimalRig, "square_mm: 12", "square_mm: -12");
  try {
    load_rig_config(path);
    FAIL() << "no error";
  } catch (const FormatError& e) {
    const int line = line_containing(kMinimalRig, "square_mm");
    EXPECT_EQ(std::string(e.what()).rfind(path + ":" + std::to_string(line) + ": board.square_mm", 0), 0u)
        << e.what();
  }
}

TEST(ConfigExamples, TheExampleInDocsFormatsIsAValidRigFile) {
  const std::string doc = read_file(std::string(RIGCAL_SOURCE_DIR) + "/docs/formats.md");
  const std::size_t section = doc.find("\n## rig.yaml");
  ASSERT_NE(section, std::string::npos);
  const std::size_t start = doc.find("```yaml\n", section);
  ASSERT_NE(start, std::string::npos);
  const std::size_t end = doc.find("```", start + 8);
  ASSERT_NE(end, std::string::npos);
  const RigConfig rig = parse_rig_config(doc.substr(start + 8, end - start - 8), "docs/formats.md");
  ASSERT_EQ(rig.cameras.size(), 2u);
  EXPECT_EQ(rig.cameras[1].backend, Backend::kFake);
  EXPECT_EQ(rig.cameras[1].fake.latency_ms, 5);
  EXPECT_EQ(rig.trigger.action_device_key, 0x12345678u);
}

TEST(ConfigExamples, PaperRigIsTheFourCameraGlassRig) {
  const RigConfig rig = load_rig_config(std::string(RIGCAL_SOURCE_DIR) + "/config/paper-rig.yaml");
  ASSERT_EQ(rig.cameras.size(), 4u);
  EXPECT_EQ(rig.master, "cam1");
  const char* names[] = {"cam1", "cam2", "cam3", "cam4"};
  const Side sides[] = {Side::kFront, Side::kFront, Side::kBack, Side::kBack};
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(rig.cameras[i].name, names[i]);
    EXPECT_EQ(rig.cameras[i].side, sides[i]);
    EXPECT_EQ(rig.cameras[i].backend, Backend::kAravis);
    EXPECT_EQ(rig.cameras[i].width, 2592);
    EXPECT_EQ(rig.cameras[i].height, 2048);
    EXPECT_FALSE(rig.cameras[i].device.empty());
  }
  EXPECT_EQ(rig.board.cols, 14);
  EXPECT_EQ(rig.board.rows, 13);
  EXPECT_EQ(rig.board.square_mm, 12);
  EXPECT_EQ(rig.board.glass.thickness_mm, 4);
  EXPECT_EQ(rig.board.glass.refractive_index, 1.5);
  EXPECT_TRUE(rig.board.glass.estimate_index);
  EXPECT_EQ(rig.trigger.mode, TriggerMode::kSoftware);
}

TEST(ConfigExamples, OpaqueStereoHasTwoCamerasAndNoGlass) {
  const RigConfig rig = load_rig_config(std::string(RIGCAL_SOURCE_DIR) + "/config/opaque-stereo.yaml");
  ASSERT_EQ(rig.cameras.size(), 2u);
  EXPECT_EQ(rig.board.glass.thickness_mm, 0);
  EXPECT_FALSE(rig.board.glass.estimate_index);
  EXPECT_FALSE(rig.board.glass.estimate_thickness);
  for (const CameraConfig& c : rig.cameras) EXPECT_EQ(c.side, Side::kFront);
  EXPECT_GE(rig.master_index(), 0);
}

}  // namespace
}  // namespace rigcal
