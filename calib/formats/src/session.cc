#include "rigcal/calib/formats/session.h"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <map>
#include <optional>
#include <system_error>

#include "rig_config_yaml.h"
#include "rigcal/calib/formats/atomic_file.h"
#include "rigcal/calib/formats/format_error.h"
#include "rigcal/version.h"
#include "yaml_io.h"

namespace rigcal {

namespace {

namespace fs = std::filesystem;
using yaml_io::Map;
using yaml_io::Value;

// YYYY-MM-DDTHH:MM:SS, optional fraction, optional Z or +HH:MM / -HH:MM.
bool is_iso8601(const std::string& s) {
  auto digits = [&](std::size_t pos, std::size_t n) {
    if (pos + n > s.size()) return false;
    for (std::size_t i = pos; i < pos + n; ++i) {
      if (!std::isdigit(static_cast<unsigned char>(s[i]))) return false;
    }
    return true;
  };
  auto at = [&](std::size_t pos, char c) { return pos < s.size() && s[pos] == c; };
  if (!(digits(0, 4) && at(4, '-') && digits(5, 2) && at(7, '-') && digits(8, 2) && at(10, 'T') &&
        digits(11, 2) && at(13, ':') && digits(14, 2) && at(16, ':') && digits(17, 2))) {
    return false;
  }
  std::size_t p = 19;
  if (at(p, '.')) {
    ++p;
    const std::size_t start = p;
    while (p < s.size() && std::isdigit(static_cast<unsigned char>(s[p]))) ++p;
    if (p == start) return false;
  }
  if (p == s.size()) return true;
  if (at(p, 'Z')) return p + 1 == s.size();
  if (at(p, '+') || at(p, '-'))
    return digits(p + 1, 2) && at(p + 3, ':') && digits(p + 4, 2) && p + 6 == s.size();
  return false;
}

std::string iso8601_value(const Value& v) {
  const std::string s = v.string();
  if (!is_iso8601(s)) v.fail("must be an ISO 8601 time such as 2026-12-14T03:24:08Z");
  return s;
}

std::string camera_name_value(const Value& v) {
  const std::string s = v.string();
  bool ok = !s.empty();
  for (char c : s) ok = ok && ((c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' || c == '-');
  if (!ok) v.fail("must match [a-z0-9_-]+");
  return s;
}

std::string read_or_throw(const std::string& path, const char* what) {
  try {
    return read_file(path);
  } catch (const std::system_error& e) {
    throw FormatError(path, 0, "", std::string("cannot read the ") + what + ": " + e.code().message());
  }
}

bool is_set_dir_name(const std::string& name) {
  return name.size() == 6 &&
         std::all_of(name.begin(), name.end(), [](char c) { return c >= '0' && c <= '9'; });
}

FrameRecord parse_frame(const Value& v, std::optional<Value>* camera) {
  const Map m = v.map({"camera", "file", "serial", "frame_id", "device_timestamp_ns", "system_timestamp_ns",
                       "exposure_us", "gain", "status", "pixel_format", "bayer_pattern", "motion_px"});
  FrameRecord f;
  camera->emplace(m.required("camera"));
  f.camera = camera_name_value(**camera);
  const Value file = m.required("file");
  f.file = file.nonempty_string();
  const fs::path p(f.file);
  if (p.is_absolute() || std::any_of(p.begin(), p.end(), [](const fs::path& part) { return part == ".."; })) {
    file.fail("must be a path inside the set directory");
  }
  if (auto x = m.optional("serial")) f.serial = x->string();
  if (auto x = m.optional("frame_id")) f.frame_id = x->uint64();
  if (auto x = m.optional("device_timestamp_ns")) f.device_timestamp_ns = x->int64();
  if (auto x = m.optional("system_timestamp_ns")) f.system_timestamp_ns = x->int64();
  if (auto x = m.optional("exposure_us")) f.exposure_us = x->number_at_least(0);
  if (auto x = m.optional("gain")) f.gain = x->number();
  if (auto x = m.optional("status")) f.status = x->nonempty_string();
  if (auto x = m.optional("pixel_format")) f.pixel_format = x->nonempty_string();
  if (auto x = m.optional("motion_px")) f.motion_px = x->number_at_least(0);
  if (auto x = m.optional("bayer_pattern")) {
    f.bayer_pattern = x->string();
    const std::string& b = f.bayer_pattern;
    if (!(b.empty() || b == "RGGB" || b == "BGGR" || b == "GRBG" || b == "GBRG")) {
      x->fail("must be one of RGGB|BGGR|GRBG|GBRG or empty");
    }
  }
  return f;
}

SetRecord set_from_value(const Value& doc, int expected_id) {
  const Map top = doc.map({"id", "kind", "camera", "created", "spread_ms", "frames"});
  SetRecord s;
  const Value id = top.required("id");
  s.id = id.integer_in(0, 999999);
  if (expected_id >= 0 && s.id != expected_id)
    id.fail("must match the set directory name " + set_dir_name(expected_id));
  const Value kind = top.required("kind");
  const std::string k = kind.string();
  if (k == "global") {
    s.kind = SetKind::kGlobal;
  } else if (k == "intrinsic") {
    s.kind = SetKind::kIntrinsic;
  } else {
    kind.fail("must be one of global|intrinsic");
  }
  if (s.kind == SetKind::kIntrinsic) {
    s.camera = camera_name_value(top.required("camera"));
  } else if (auto x = top.optional("camera")) {
    x->fail_plain("is only allowed in intrinsic sets (kind: intrinsic)");
  }
  s.created = iso8601_value(top.required("created"));
  s.spread_ms = top.required("spread_ms").number_at_least(0);
  const Value frames = top.required("frames");
  const std::vector<Value> items = frames.sequence();
  if (items.empty()) frames.fail("must list at least one frame");
  std::map<std::string, int> lines;
  for (const Value& item : items) {
    std::optional<Value> camera;
    s.frames.push_back(parse_frame(item, &camera));
    const FrameRecord& f = s.frames.back();
    const auto [it, inserted] = lines.emplace(f.camera, camera->line());
    if (!inserted)
      camera->fail("must be unique in the set (first used on line " + std::to_string(it->second) + ")");
    if (s.kind == SetKind::kIntrinsic && f.camera != s.camera) {
      camera->fail("must be the set's camera " + s.camera + " in an intrinsic set");
    }
  }
  return s;
}

}  // namespace

const char* to_string(SetKind kind) { return kind == SetKind::kGlobal ? "global" : "intrinsic"; }

std::string set_dir_name(int id) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "%06d", id);
  return buf;
}

std::string session_info_to_yaml(const SessionInfo& info) {
  using namespace yaml_io;
  YAML::Emitter out;
  out << YAML::BeginMap;
  emit_key(out, "created");
  emit_string(out, info.created);
  emit_key(out, "rigcal_version");
  emit_string(out, info.rigcal_version);
  emit_key(out, "host");
  emit_string(out, info.host);
  emit_key(out, "rig");
  emit_rig_config(out, info.rig);
  out << YAML::EndMap;
  return finish(out);
}

SessionInfo parse_session_info(const std::string& yaml_text, const std::string& source_name) {
  const Value doc = yaml_io::parse_document(yaml_text, source_name);
  const Map top = doc.map({"created", "rigcal_version", "host", "rig"});
  SessionInfo info;
  info.created = iso8601_value(top.required("created"));
  info.rigcal_version = top.required("rigcal_version").nonempty_string();
  info.host = top.required("host").string();
  info.rig = rig_config_from_value(top.required("rig"));
  return info;
}

SessionInfo load_session_info(const std::string& session_dir) {
  const std::string path = (fs::path(session_dir) / "session.yaml").string();
  return parse_session_info(read_or_throw(path, "session file"), path);
}

std::string set_record_to_yaml(const SetRecord& set) {
  using namespace yaml_io;
  YAML::Emitter out;
  out << YAML::BeginMap;
  emit_key(out, "id");
  out << set.id;
  emit_key(out, "kind");
  out << to_string(set.kind);
  if (set.kind == SetKind::kIntrinsic) {
    emit_key(out, "camera");
    emit_string(out, set.camera);
  }
  emit_key(out, "created");
  emit_string(out, set.created);
  emit_key(out, "spread_ms");
  emit_double(out, set.spread_ms);
  emit_key(out, "frames");
  out << YAML::BeginSeq;
  for (const FrameRecord& f : set.frames) {
    out << YAML::BeginMap;
    emit_key(out, "camera");
    emit_string(out, f.camera);
    emit_key(out, "file");
    emit_string(out, f.file);
    emit_key(out, "serial");
    emit_string(out, f.serial);
    emit_key(out, "frame_id");
    out << f.frame_id;
    emit_key(out, "device_timestamp_ns");
    out << f.device_timestamp_ns;
    emit_key(out, "system_timestamp_ns");
    out << f.system_timestamp_ns;
    emit_key(out, "exposure_us");
    emit_double(out, f.exposure_us);
    emit_key(out, "gain");
    emit_double(out, f.gain);
    emit_key(out, "status");
    emit_string(out, f.status);
    emit_key(out, "pixel_format");
    emit_string(out, f.pixel_format);
    emit_key(out, "bayer_pattern");
    emit_string(out, f.bayer_pattern);
    if (f.motion_px) {
      emit_key(out, "motion_px");
      emit_double(out, *f.motion_px);
    }
    out << YAML::EndMap;
  }
  out << YAML::EndSeq;
  out << YAML::EndMap;
  return finish(out);
}

SetRecord parse_set_record(const std::string& yaml_text, const std::string& source_name) {
  return set_from_value(yaml_io::parse_document(yaml_text, source_name), -1);
}

SetRecord load_set_record(const std::string& set_dir) {
  const std::string path = (fs::path(set_dir) / "set.yaml").string();
  const std::string text = read_or_throw(path, "set file");
  const std::string name = fs::path(set_dir).lexically_normal().filename().string();
  const std::string dir_name =
      name.empty() ? fs::path(set_dir).lexically_normal().parent_path().filename().string() : name;
  return set_from_value(yaml_io::parse_document(text, path),
                        is_set_dir_name(dir_name) ? std::stoi(dir_name) : -1);
}

std::vector<int> list_set_ids(const std::string& session_dir) {
  std::vector<int> ids;
  const fs::path sets = fs::path(session_dir) / "sets";
  if (!fs::is_directory(sets)) return ids;
  for (const fs::directory_entry& e : fs::directory_iterator(sets)) {
    const std::string name = e.path().filename().string();
    if (is_set_dir_name(name) && e.is_directory() && fs::is_regular_file(e.path() / "set.yaml")) {
      ids.push_back(std::stoi(name));
    }
  }
  std::sort(ids.begin(), ids.end());
  return ids;
}

std::string now_iso8601() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

std::string rigcal_version() { return kVersion; }

}  // namespace rigcal
