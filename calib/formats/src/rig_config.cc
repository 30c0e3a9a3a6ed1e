#include "rigcal/calib/formats/rig_config.h"

#include <cstdio>
#include <filesystem>
#include <map>
#include <optional>
#include <set>
#include <system_error>
#include <utility>

#include "rig_config_yaml.h"
#include "rigcal/calib/formats/atomic_file.h"
#include "rigcal/calib/formats/format_error.h"
#include "rigcal/calib/formats/string_join.h"

namespace rigcal {

namespace {

using yaml_io::Map;
using yaml_io::Value;

template <typename E>
E parse_enum(const Value& v, std::initializer_list<std::pair<const char*, E>> options) {
  const std::string s = v.string();
  std::vector<std::string> names;
  for (const auto& [name, value] : options) {
    if (s == name) return value;
    names.emplace_back(name);
  }
  v.fail("must be one of " + join(names, "|"));
}

bool is_valid_name(const std::string& s) {
  if (s.empty()) return false;
  for (char c : s) {
    if (!((c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' || c == '-')) return false;
  }
  return true;
}

std::string name_value(const Value& v) {
  const std::string s = v.string();
  if (!is_valid_name(s)) v.fail("must match [a-z0-9_-]+");
  return s;
}

// GenICam PixelFormat names the acquisition and detection code handle.
const std::set<std::string>& known_pixel_formats() {
  static const std::set<std::string> formats = [] {
    std::set<std::string> f = {"Mono8", "Mono10", "Mono12", "Mono16", "Mono10p", "Mono12p", "RGB8", "BGR8"};
    for (const char* bayer : {"BayerRG", "BayerBG", "BayerGR", "BayerGB"}) {
      for (const char* depth : {"8", "10", "12", "16", "10p", "12p"}) f.insert(std::string(bayer) + depth);
    }
    return f;
  }();
  return formats;
}

std::string pixel_format_value(const Value& v) {
  const std::string s = v.string();
  if (!known_pixel_formats().count(s)) {
    v.fail(
        "must be a GenICam pixel format (Mono8|Mono10|Mono12|Mono16|Mono10p|Mono12p|RGB8|BGR8|"
        "Bayer{RG,BG,GR,GB}{8,10,12,16,10p,12p})");
  }
  return s;
}

FakeCameraOptions parse_fake(const Value& v) {
  const Map m = v.map({"latency_ms", "jitter_ms", "drop_probability", "disconnect_after", "seed"});
  FakeCameraOptions f;
  if (auto x = m.optional("latency_ms")) f.latency_ms = x->number_at_least(0);
  if (auto x = m.optional("jitter_ms")) f.jitter_ms = x->number_at_least(0);
  if (auto x = m.optional("drop_probability")) {
    f.drop_probability = x->number();
    if (!(f.drop_probability >= 0 && f.drop_probability <= 1)) x->fail("must be in [0, 1]");
  }
  if (auto x = m.optional("disconnect_after")) f.disconnect_after = x->integer_at_least(-1);
  if (auto x = m.optional("seed")) f.seed = x->uint64();
  return f;
}

CameraConfig parse_camera_config(const Value& v, std::optional<Value>* name) {
  const Map m = v.map({"name", "device", "backend", "side", "image_size", "pixel_format", "exposure_us",
                       "gain_db", "packet_size", "packet_delay_ns", "fake"});
  CameraConfig c;
  name->emplace(m.required("name"));
  c.name = name_value(**name);
  c.device = m.required("device").nonempty_string();
  if (auto x = m.optional("backend")) {
    c.backend = parse_enum<Backend>(*x, {{"aravis", Backend::kAravis}, {"fake", Backend::kFake}});
  }
  c.side = parse_enum<Side>(m.required("side"), {{"front", Side::kFront}, {"back", Side::kBack}});
  const std::vector<Value> size = m.required("image_size").sequence_of_size(2, "[width, height]");
  c.width = size[0].integer_in(1, 65535);
  c.height = size[1].integer_in(1, 65535);
  if (auto x = m.optional("pixel_format")) c.pixel_format = pixel_format_value(*x);
  if (auto x = m.optional("exposure_us")) c.exposure_us = x->number_above(0);
  if (auto x = m.optional("gain_db")) c.gain_db = x->number_at_least(0);
  if (auto x = m.optional("packet_size")) c.packet_size = x->integer_in(0, 65535);
  if (auto x = m.optional("packet_delay_ns")) c.packet_delay_ns = x->integer_at_least(0);
  if (auto x = m.optional("fake")) {
    if (c.backend != Backend::kFake) x->fail_plain("is only allowed with backend: fake");
    c.fake = parse_fake(*x);
  }
  return c;
}

BoardConfig parse_board(const Value& v) {
  const Map m = v.map({"inner_corners", "square_mm", "glass"});
  BoardConfig b;
  const std::vector<Value> corners = m.required("inner_corners").sequence_of_size(2, "[cols, rows]");
  b.cols = corners[0].integer_in(2, 1000);
  b.rows = corners[1].integer_in(2, 1000);
  b.square_mm = m.required("square_mm").number_above(0);
  if (auto g = m.optional("glass")) {
    const Map gm = g->map({"thickness_mm", "refractive_index", "estimate_index", "estimate_thickness"});
    b.glass.thickness_mm = gm.required("thickness_mm").number_at_least(0);
    if (auto x = gm.optional("refractive_index")) {
      b.glass.refractive_index = x->number();
      if (!(b.glass.refractive_index >= 1 && b.glass.refractive_index <= 4)) x->fail("must be in [1, 4]");
    }
    if (auto x = gm.optional("estimate_index")) b.glass.estimate_index = x->boolean();
    if (auto x = gm.optional("estimate_thickness")) {
      b.glass.estimate_thickness = x->boolean();
      // A zero starting thickness is the opaque board, where the thickness is unobservable.
      if (b.glass.estimate_thickness && b.glass.thickness_mm == 0) {
        x->fail("must be false when board.glass.thickness_mm is 0 (an opaque board)");
      }
    }
  }
  return b;
}

TriggerConfig parse_trigger(const Value& v) {
  const Map m = v.map({"mode", "line", "timeout_ms", "max_spread_ms", "action_device_key", "action_group_key",
                       "action_group_mask"});
  TriggerConfig t;
  if (auto x = m.optional("mode")) {
    t.mode = parse_enum<TriggerMode>(*x, {{"software", TriggerMode::kSoftware},
                                          {"action", TriggerMode::kAction},
                                          {"hardware", TriggerMode::kHardware}});
  }
  if (auto x = m.optional("line")) t.line = x->nonempty_string();
  if (auto x = m.optional("timeout_ms")) t.timeout_ms = x->integer_at_least(1);
  if (auto x = m.optional("max_spread_ms")) t.max_spread_ms = x->number_above(0);
  if (auto x = m.optional("action_device_key")) t.action_device_key = x->uint32();
  if (auto x = m.optional("action_group_key")) t.action_group_key = x->uint32();
  if (auto x = m.optional("action_group_mask")) t.action_group_mask = x->uint32();
  return t;
}

StorageConfig parse_storage(const Value& v) {
  const Map m = v.map({"root", "format", "png_compression"});
  StorageConfig s;
  if (auto x = m.optional("root")) s.root = x->nonempty_string();
  if (auto x = m.optional("format")) s.format = parse_enum<std::string>(*x, {{"png", "png"}});
  if (auto x = m.optional("png_compression")) s.png_compression = x->integer_in(0, 9);
  return s;
}

QualityConfig parse_quality(const Value& v) {
  const Map m =
      v.map({"max_rms_px", "min_global_sets", "min_intrinsic_sets", "target_sigma_mm", "target_sigma_deg",
             "target_sigma_index", "target_sigma_focal_px", "target_sigma_principal_px", "max_motion_px"});
  QualityConfig q;
  if (auto x = m.optional("max_rms_px")) q.max_rms_px = x->number_above(0);
  if (auto x = m.optional("min_global_sets")) q.min_global_sets = x->integer_at_least(1);
  if (auto x = m.optional("min_intrinsic_sets")) q.min_intrinsic_sets = x->integer_at_least(0);
  if (auto x = m.optional("target_sigma_mm")) q.target_sigma_mm = x->number_above(0);
  if (auto x = m.optional("target_sigma_deg")) q.target_sigma_deg = x->number_above(0);
  if (auto x = m.optional("target_sigma_index")) q.target_sigma_index = x->number_above(0);
  if (auto x = m.optional("target_sigma_focal_px")) q.target_sigma_focal_px = x->number_above(0);
  if (auto x = m.optional("target_sigma_principal_px")) q.target_sigma_principal_px = x->number_above(0);
  if (auto x = m.optional("max_motion_px")) q.max_motion_px = x->number_at_least(0);
  return q;
}

AutoCaptureConfig parse_auto_capture(const Value& v) {
  const Map m = v.map({"enabled", "still_s", "still_px", "min_distance_mm", "min_distance_deg"});
  AutoCaptureConfig a;
  if (auto x = m.optional("enabled")) a.enabled = x->boolean();
  if (auto x = m.optional("still_s")) a.still_s = x->number_above(0);
  if (auto x = m.optional("still_px")) a.still_px = x->number_above(0);
  if (auto x = m.optional("min_distance_mm")) a.min_distance_mm = x->number_at_least(0);
  if (auto x = m.optional("min_distance_deg")) a.min_distance_deg = x->number_at_least(0);
  return a;
}

CalibrationConfig parse_calibration(const Value& v) {
  const Map m = v.map({"method", "fix_aspect_ratio", "fix_k3", "fix_tangential", "refine_intrinsics",
                       "robust_loss", "loss_scale_px", "outlier_sigmas"});
  CalibrationConfig c;
  if (auto x = m.optional("method")) {
    c.method = parse_enum<CalibrationMethod>(
        *x, {{"joint", CalibrationMethod::kJoint}, {"two-stage", CalibrationMethod::kTwoStage}});
  }
  if (auto x = m.optional("fix_aspect_ratio")) c.fix_aspect_ratio = x->boolean();
  if (auto x = m.optional("fix_k3")) c.fix_k3 = x->boolean();
  if (auto x = m.optional("fix_tangential")) c.fix_tangential = x->boolean();
  if (auto x = m.optional("refine_intrinsics")) c.refine_intrinsics = x->boolean();
  if (auto x = m.optional("robust_loss")) {
    c.robust_loss = parse_enum<RobustLossKind>(*x, {{"none", RobustLossKind::kNone},
                                                    {"huber", RobustLossKind::kHuber},
                                                    {"cauchy", RobustLossKind::kCauchy}});
  }
  if (auto x = m.optional("loss_scale_px")) c.loss_scale_px = x->number_above(0);
  if (auto x = m.optional("outlier_sigmas")) c.outlier_sigmas = x->number_at_least(0);
  return c;
}

std::string hex32(std::uint32_t v) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "0x%08x", static_cast<unsigned>(v));
  return buf;
}

std::string resolve(const std::filesystem::path& dir, const std::string& p) {
  if (p.empty() || std::filesystem::path(p).is_absolute()) return p;
  return (dir / p).lexically_normal().string();
}

}  // namespace

const char* to_string(Side side) { return side == Side::kFront ? "front" : "back"; }
const char* to_string(CalibrationMethod method) {
  return method == CalibrationMethod::kJoint ? "joint" : "two-stage";
}

const char* to_string(RobustLossKind loss) {
  switch (loss) {
    case RobustLossKind::kNone:
      return "none";
    case RobustLossKind::kHuber:
      return "huber";
    case RobustLossKind::kCauchy:
      return "cauchy";
  }
  return "none";
}
const char* to_string(Backend backend) { return backend == Backend::kAravis ? "aravis" : "fake"; }
const char* to_string(TriggerMode mode) {
  switch (mode) {
    case TriggerMode::kSoftware:
      return "software";
    case TriggerMode::kAction:
      return "action";
    case TriggerMode::kHardware:
      return "hardware";
  }
  return "software";
}

int RigConfig::camera_index(const std::string& camera_name) const {
  for (std::size_t i = 0; i < cameras.size(); ++i) {
    if (cameras[i].name == camera_name) return static_cast<int>(i);
  }
  return -1;
}

RigConfig rig_config_from_value(const Value& doc) {
  const Map top = doc.map(
      {"rig", "cameras", "board", "trigger", "storage", "daemon", "quality", "auto_capture", "calibration"});
  RigConfig rig;
  const Map r = top.required("rig").map({"name", "master"});
  rig.name = name_value(r.required("name"));
  const Value master = r.required("master");
  rig.master = master.string();

  const Value cameras = top.required("cameras");
  const std::vector<Value> items = cameras.sequence();
  if (items.empty()) cameras.fail("must list at least one camera");
  std::map<std::string, int> name_lines;
  for (const Value& item : items) {
    std::optional<Value> name;
    rig.cameras.push_back(parse_camera_config(item, &name));
    const auto [it, inserted] = name_lines.emplace(rig.cameras.back().name, name->line());
    if (!inserted)
      name->fail("must be unique in the rig (first used on line " + std::to_string(it->second) + ")");
  }
  if (rig.master_index() < 0) {
    std::vector<std::string> names;
    for (const CameraConfig& c : rig.cameras) names.push_back(c.name);
    master.fail("must be one of the cameras (" + join(names) + ")");
  }

  rig.board = parse_board(top.required("board"));
  if (auto x = top.optional("trigger")) rig.trigger = parse_trigger(*x);
  if (auto x = top.optional("storage")) rig.storage = parse_storage(*x);
  if (auto x = top.optional("daemon")) {
    const Map m = x->map({"socket"});
    if (auto s = m.optional("socket")) rig.daemon.socket = s->nonempty_string();
  }
  if (auto x = top.optional("quality")) rig.quality = parse_quality(*x);
  if (auto x = top.optional("auto_capture")) rig.auto_capture = parse_auto_capture(*x);
  if (auto x = top.optional("calibration")) rig.calibration = parse_calibration(*x);
  return rig;
}

namespace {

// The writers, one per section as the readers above: each writes its section's mapping, so that
// the file read back is the RigConfig written.
using yaml_io::emit_double;
using yaml_io::emit_key;
using yaml_io::emit_string;

void emit_rig_section(YAML::Emitter& out, const RigConfig& rig) {
  out << YAML::BeginMap;
  emit_key(out, "name");
  emit_string(out, rig.name);
  emit_key(out, "master");
  emit_string(out, rig.master);
  out << YAML::EndMap;
}

void emit_fake(YAML::Emitter& out, const FakeCameraOptions& fake) {
  out << YAML::BeginMap;
  emit_key(out, "latency_ms");
  emit_double(out, fake.latency_ms);
  emit_key(out, "jitter_ms");
  emit_double(out, fake.jitter_ms);
  emit_key(out, "drop_probability");
  emit_double(out, fake.drop_probability);
  emit_key(out, "disconnect_after");
  out << fake.disconnect_after;
  emit_key(out, "seed");
  out << fake.seed;
  out << YAML::EndMap;
}

void emit_camera(YAML::Emitter& out, const CameraConfig& c) {
  out << YAML::BeginMap;
  emit_key(out, "name");
  emit_string(out, c.name);
  emit_key(out, "device");
  emit_string(out, c.device);
  emit_key(out, "backend");
  out << to_string(c.backend);
  emit_key(out, "side");
  out << to_string(c.side);
  emit_key(out, "image_size");
  out << YAML::Flow << YAML::BeginSeq << c.width << c.height << YAML::EndSeq;
  emit_key(out, "pixel_format");
  emit_string(out, c.pixel_format);
  emit_key(out, "exposure_us");
  emit_double(out, c.exposure_us);
  emit_key(out, "gain_db");
  emit_double(out, c.gain_db);
  emit_key(out, "packet_size");
  out << c.packet_size;
  emit_key(out, "packet_delay_ns");
  out << c.packet_delay_ns;
  if (c.backend == Backend::kFake) {
    emit_key(out, "fake");
    emit_fake(out, c.fake);
  }
  out << YAML::EndMap;
}

void emit_board(YAML::Emitter& out, const BoardConfig& board) {
  out << YAML::BeginMap;
  emit_key(out, "inner_corners");
  out << YAML::Flow << YAML::BeginSeq << board.cols << board.rows << YAML::EndSeq;
  emit_key(out, "square_mm");
  emit_double(out, board.square_mm);
  emit_key(out, "glass");
  out << YAML::BeginMap;
  emit_key(out, "thickness_mm");
  emit_double(out, board.glass.thickness_mm);
  emit_key(out, "refractive_index");
  emit_double(out, board.glass.refractive_index);
  emit_key(out, "estimate_index");
  out << board.glass.estimate_index;
  emit_key(out, "estimate_thickness");
  out << board.glass.estimate_thickness;
  out << YAML::EndMap << YAML::EndMap;
}

void emit_trigger(YAML::Emitter& out, const TriggerConfig& t) {
  out << YAML::BeginMap;
  emit_key(out, "mode");
  out << to_string(t.mode);
  emit_key(out, "line");
  emit_string(out, t.line);
  emit_key(out, "timeout_ms");
  out << t.timeout_ms;
  emit_key(out, "max_spread_ms");
  emit_double(out, t.max_spread_ms);
  emit_key(out, "action_device_key");
  out << hex32(t.action_device_key);
  emit_key(out, "action_group_key");
  out << hex32(t.action_group_key);
  emit_key(out, "action_group_mask");
  out << hex32(t.action_group_mask);
  out << YAML::EndMap;
}

void emit_storage(YAML::Emitter& out, const StorageConfig& storage) {
  out << YAML::BeginMap;
  emit_key(out, "root");
  emit_string(out, storage.root);
  emit_key(out, "format");
  emit_string(out, storage.format);
  emit_key(out, "png_compression");
  out << storage.png_compression;
  out << YAML::EndMap;
}

void emit_daemon(YAML::Emitter& out, const DaemonConfig& daemon) {
  out << YAML::BeginMap;
  emit_key(out, "socket");
  emit_string(out, daemon.socket);
  out << YAML::EndMap;
}

void emit_quality(YAML::Emitter& out, const QualityConfig& quality) {
  out << YAML::BeginMap;
  emit_key(out, "max_rms_px");
  emit_double(out, quality.max_rms_px);
  emit_key(out, "min_global_sets");
  out << quality.min_global_sets;
  emit_key(out, "min_intrinsic_sets");
  out << quality.min_intrinsic_sets;
  emit_key(out, "max_motion_px");
  emit_double(out, quality.max_motion_px);
  // Targets are written only when set, so a rig file without them reads back without them.
  const std::pair<const char*, double> targets[] = {
      {"target_sigma_mm", quality.target_sigma_mm},
      {"target_sigma_deg", quality.target_sigma_deg},
      {"target_sigma_index", quality.target_sigma_index},
      {"target_sigma_focal_px", quality.target_sigma_focal_px},
      {"target_sigma_principal_px", quality.target_sigma_principal_px}};
  for (const auto& [key, value] : targets) {
    if (value <= 0) continue;
    emit_key(out, key);
    emit_double(out, value);
  }
  out << YAML::EndMap;
}

void emit_auto_capture(YAML::Emitter& out, const AutoCaptureConfig& a) {
  out << YAML::BeginMap;
  emit_key(out, "enabled");
  out << a.enabled;
  emit_key(out, "still_s");
  emit_double(out, a.still_s);
  emit_key(out, "still_px");
  emit_double(out, a.still_px);
  emit_key(out, "min_distance_mm");
  emit_double(out, a.min_distance_mm);
  emit_key(out, "min_distance_deg");
  emit_double(out, a.min_distance_deg);
  out << YAML::EndMap;
}

void emit_calibration(YAML::Emitter& out, const CalibrationConfig& c) {
  out << YAML::BeginMap;
  emit_key(out, "method");
  emit_string(out, to_string(c.method));
  emit_key(out, "fix_aspect_ratio");
  out << c.fix_aspect_ratio;
  emit_key(out, "fix_k3");
  out << c.fix_k3;
  emit_key(out, "fix_tangential");
  out << c.fix_tangential;
  emit_key(out, "refine_intrinsics");
  out << c.refine_intrinsics;
  emit_key(out, "robust_loss");
  emit_string(out, to_string(c.robust_loss));
  emit_key(out, "loss_scale_px");
  emit_double(out, c.loss_scale_px);
  emit_key(out, "outlier_sigmas");
  emit_double(out, c.outlier_sigmas);
  out << YAML::EndMap;
}

}  // namespace

void emit_rig_config(YAML::Emitter& out, const RigConfig& rig) {
  out << YAML::BeginMap;
  emit_key(out, "rig");
  emit_rig_section(out, rig);
  emit_key(out, "cameras");
  out << YAML::BeginSeq;
  for (const CameraConfig& c : rig.cameras) emit_camera(out, c);
  out << YAML::EndSeq;
  emit_key(out, "board");
  emit_board(out, rig.board);
  emit_key(out, "trigger");
  emit_trigger(out, rig.trigger);
  emit_key(out, "storage");
  emit_storage(out, rig.storage);
  emit_key(out, "daemon");
  emit_daemon(out, rig.daemon);
  emit_key(out, "quality");
  emit_quality(out, rig.quality);
  emit_key(out, "auto_capture");
  emit_auto_capture(out, rig.auto_capture);
  emit_key(out, "calibration");
  emit_calibration(out, rig.calibration);
  out << YAML::EndMap;
}

RigConfig parse_rig_config(const std::string& yaml_text, const std::string& source_name) {
  return rig_config_from_value(yaml_io::parse_document(yaml_text, source_name));
}

RigConfig load_rig_config(const std::string& path) {
  std::string text;
  try {
    text = read_file(path);
  } catch (const std::system_error& e) {
    throw FormatError(path, 0, "", "cannot read the rig file: " + e.code().message());
  }
  RigConfig rig = parse_rig_config(text, path);
  // Relative paths in a rig file mean "next to the rig file", wherever the tool runs from.
  const std::filesystem::path dir = std::filesystem::absolute(path).parent_path();
  for (CameraConfig& c : rig.cameras) {
    if (c.backend == Backend::kFake) c.device = resolve(dir, c.device);
  }
  rig.storage.root = resolve(dir, rig.storage.root);
  rig.daemon.socket = resolve(dir, rig.daemon.socket);
  return rig;
}

std::string rig_config_to_yaml(const RigConfig& rig) {
  YAML::Emitter out;
  emit_rig_config(out, rig);
  return yaml_io::finish(out);
}

void save_rig_config(const std::string& path, const RigConfig& rig) {
  write_file_atomically(path, rig_config_to_yaml(rig));
}

}  // namespace rigcal
