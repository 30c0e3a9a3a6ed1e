#include "rigcal/acquire/control_protocol.h"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>

#include "rigcal/acquire/status_text.h"
#include "rigcal/calib/formats/string_join.h"

namespace rigcal {

using nlohmann::json;

namespace {

// The rig's cameras in a message: "cam1, cam2" or "(none)".
std::string names_or_none(const std::vector<std::string>& names) {
  return names.empty() ? "(none)" : join(names);
}

constexpr int kMaxNesting = 32;

struct CommandSpec {
  Command cmd;
  const char* name;
  std::vector<const char*> members;  // allowed besides id and cmd
};

const std::vector<CommandSpec>& command_specs() {
  static const std::vector<CommandSpec> specs = {
      {Command::kStatus, "status", {}},
      {Command::kCameras, "cameras", {}},
      {Command::kSetFeature, "set_feature", {"camera", "feature", "value"}},
      {Command::kCaptureGlobal, "capture_global", {"check_board", "force", "wait_still_s"}},
      {Command::kCaptureIntrinsic, "capture_intrinsic", {"camera", "check_board", "force", "wait_still_s"}},
      {Command::kListSets, "list_sets", {"offset", "limit"}},
      {Command::kDeleteSet, "delete_set", {"set"}},
      {Command::kReload, "reload", {}},
      {Command::kPreview, "preview", {"cameras", "max_fps", "max_width", "stop"}},
      {Command::kWatch, "watch", {"stop"}},
      {Command::kDoctor, "doctor", {}},
      {Command::kAutoCapture, "auto_capture", {"enabled", "kind", "camera"}},
  };
  return specs;
}

std::string known_commands() {
  std::vector<std::string> names;
  for (const auto& spec : command_specs()) names.emplace_back(spec.name);
  return join(names);
}

// Deep nesting is refused before parsing: a 64 KiB line of '[' must cost nothing.
bool nesting_within(std::string_view line, int limit) {
  int depth = 0;
  bool in_string = false;
  bool escaped = false;
  for (char c : line) {
    if (in_string) {
      if (escaped) {
        escaped = false;
      } else if (c == '\\') {
        escaped = true;
      } else if (c == '"') {
        in_string = false;
      }
      continue;
    }
    if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      if (++depth > limit) return false;
    } else if (c == ']' || c == '}') {
      --depth;
    }
  }
  return true;
}

// A short, printable rendering of a client's value for an error message.
std::string quote_value(const json& value) {
  std::string text = value.dump(-1, ' ', false, json::error_handler_t::replace);
  if (text.size() > 60) text = text.substr(0, 57) + "...";
  return text;
}

std::string type_name(const json& value) { return value.type_name(); }

class RequestError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

std::string require_camera(const json& object, const char* key, const std::vector<std::string>& names) {
  auto it = object.find(key);
  if (it == object.end()) {
    throw RequestError(std::string("missing \"") + key + "\": name a camera (" + names_or_none(names) + ")");
  }
  if (!it->is_string()) {
    throw RequestError(std::string(key) + " must be a camera name string, got " + type_name(*it) + " " +
                       quote_value(*it));
  }
  const std::string name = it->get<std::string>();
  if (std::find(names.begin(), names.end(), name) == names.end()) {
    throw RequestError("unknown camera " + quote_value(*it) + "; cameras are " + names_or_none(names));
  }
  return name;
}

bool optional_bool(const json& object, const char* key, bool fallback) {
  auto it = object.find(key);
  if (it == object.end()) return fallback;
  if (!it->is_boolean()) {
    throw RequestError(std::string(key) + " must be true or false, got " + quote_value(*it));
  }
  return it->get<bool>();
}

double require_number(const json& value, const std::string& what) {
  if (!value.is_number()) {
    throw RequestError(what + " must be a number, got " + type_name(value) + " " + quote_value(value));
  }
  const double v = value.get<double>();
  if (!std::isfinite(v)) throw RequestError(what + " must be a finite number");
  return v;
}

// An integer-valued JSON number within [lo, hi]; anything else (strings, paths, fractions) refused.
bool integral_in_range(const json& value, long long lo, long long hi, long long& out) {
  if (value.is_number_integer()) {
    if (value.is_number_unsigned()) {
      const auto u = value.get<unsigned long long>();
      if (u > static_cast<unsigned long long>(hi)) return false;
      out = static_cast<long long>(u);
    } else {
      out = value.get<long long>();
    }
  } else if (value.is_number_float()) {
    const double d = value.get<double>();
    if (!std::isfinite(d) || d != std::floor(d) || d < static_cast<double>(lo) ||
        d > static_cast<double>(hi)) {
      return false;
    }
    out = static_cast<long long>(d);
  } else {
    return false;
  }
  return out >= lo && out <= hi;
}

void read_capture(const json& object, Request& req) {
  req.check_board = optional_bool(object, "check_board", true);
  req.force = optional_bool(object, "force", false);
  if (auto it = object.find("wait_still_s"); it != object.end()) {
    req.wait_still_s = require_number(*it, "wait_still_s");
    if (req.wait_still_s < 0 || req.wait_still_s > kMaxWaitStillS) {
      throw RequestError("wait_still_s must be in [0, " + std::to_string(static_cast<int>(kMaxWaitStillS)) +
                         "] seconds, got " + quote_value(*it));
    }
  }
}

// Every member but id and cmd must be one the command takes.
void refuse_unknown_members(const json& object, const CommandSpec& spec) {
  for (auto it = object.begin(); it != object.end(); ++it) {
    if (it.key() == "id" || it.key() == "cmd") continue;
    const bool allowed =
        std::any_of(spec.members.begin(), spec.members.end(), [&](const char* m) { return it.key() == m; });
    if (!allowed) {
      const std::string list = join(spec.members);
      throw RequestError("unknown argument " + quote_value(json(it.key())) + " for " + spec.name +
                         (list.empty() ? " (it takes none)" : " (it takes " + list + ")"));
    }
  }
}

void read_list_sets(const json& object, Request& req) {
  long long v = 0;
  if (auto o = object.find("offset"); o != object.end()) {
    if (!integral_in_range(*o, 0, 999999, v)) {
      throw RequestError("offset must be an integer in [0, 999999], got " + quote_value(*o));
    }
    req.offset = static_cast<int>(v);
  }
  if (auto l = object.find("limit"); l != object.end()) {
    if (!integral_in_range(*l, 1, kMaxListSetsLimit, v)) {
      throw RequestError("limit must be an integer in [1, " + std::to_string(kMaxListSetsLimit) + "], got " +
                         quote_value(*l));
    }
    req.limit = static_cast<int>(v);
  }
}

void read_set_feature(const json& object, const std::vector<std::string>& names, Request& req) {
  req.camera = require_camera(object, "camera", names);
  auto f = object.find("feature");
  if (f == object.end()) throw RequestError("missing \"feature\": exposure_us or gain_db");
  if (!f->is_string() || (*f != "exposure_us" && *f != "gain_db")) {
    throw RequestError("feature must be exposure_us or gain_db, got " + quote_value(*f));
  }
  req.feature = *f == "exposure_us" ? Feature::kExposureUs : Feature::kGainDb;
  auto v = object.find("value");
  if (v == object.end()) throw RequestError("missing \"value\": the new " + f->get<std::string>());
  req.value = require_number(*v, "value");
  const double lo = req.feature == Feature::kExposureUs ? kMinExposureUs : kMinGainDb;
  const double hi = req.feature == Feature::kExposureUs ? kMaxExposureUs : kMaxGainDb;
  if (req.value < lo || req.value > hi) {
    std::ostringstream os;
    os.precision(12);
    os << to_string(req.feature) << " " << req.value << " is out of range [" << lo << ", " << hi << "]";
    throw RequestError(os.str());
  }
}

void read_delete_set(const json& object, Request& req) {
  auto s = object.find("set");
  if (s == object.end()) throw RequestError("missing \"set\": the id of the set to delete");
  long long id = 0;
  if (!integral_in_range(*s, 1, 999999, id)) {
    throw RequestError("set must be a positive integer set id, got " + quote_value(*s));
  }
  req.set_id = static_cast<int>(id);
}

// Known names, each once, in the order given.
std::vector<std::string> read_preview_cameras(const json& list, const std::vector<std::string>& names) {
  if (!list.is_array())
    throw RequestError("cameras must be a list of camera names, got " + quote_value(list));
  std::vector<std::string> cameras;
  std::set<std::string> seen;
  for (const auto& name : list) {
    if (!name.is_string()) throw RequestError("cameras must hold names, got " + quote_value(name));
    const std::string n = name.get<std::string>();
    if (std::find(names.begin(), names.end(), n) == names.end()) {
      throw RequestError("unknown camera " + quote_value(name) + "; cameras are " + names_or_none(names));
    }
    if (seen.insert(n).second) cameras.push_back(n);
  }
  return cameras;
}

void read_preview(const json& object, const std::vector<std::string>& names, Request& req) {
  req.stop = optional_bool(object, "stop", false);
  if (auto c = object.find("cameras"); c != object.end()) req.cameras = read_preview_cameras(*c, names);
  if (auto f = object.find("max_fps"); f != object.end()) {
    req.max_fps = require_number(*f, "max_fps");
    if (!(req.max_fps > 0) || req.max_fps > kMaxPreviewFps) {
      std::ostringstream os;
      os << "max_fps must be in (0, " << kMaxPreviewFps << "], got " << quote_value(*f);
      throw RequestError(os.str());
    }
  }
  if (auto w = object.find("max_width"); w != object.end()) {
    long long width = 0;
    if (!integral_in_range(*w, kMinPreviewWidth, kMaxPreviewWidth, width)) {
      throw RequestError("max_width must be an integer in [" + std::to_string(kMinPreviewWidth) + ", " +
                         std::to_string(kMaxPreviewWidth) + "], got " + quote_value(*w));
    }
    req.max_width = static_cast<int>(width);
  }
}

void read_auto_capture(const json& object, const std::vector<std::string>& names, Request& req) {
  auto e = object.find("enabled");
  if (e == object.end() || !e->is_boolean()) {
    throw RequestError("auto_capture needs \"enabled\": true or false" +
                       (e == object.end() ? std::string() : ", got " + quote_value(*e)));
  }
  req.enabled = e->get<bool>();
  std::string kind = "global";
  if (auto k = object.find("kind"); k != object.end()) {
    if (!k->is_string() || (*k != "global" && *k != "intrinsic")) {
      throw RequestError("kind must be global or intrinsic, got " + quote_value(*k));
    }
    kind = k->get<std::string>();
  }
  req.intrinsic = kind == "intrinsic";
  const bool has_camera = object.contains("camera") && !object["camera"].is_null();
  if (req.intrinsic) {
    if (!has_camera)
      throw RequestError("auto_capture of intrinsic sets needs \"camera\"; cameras are " +
                         names_or_none(names));
    req.camera = require_camera(object, "camera", names);
  } else if (has_camera) {
    throw RequestError("auto_capture of global sets takes no camera (kind intrinsic takes one)");
  }
}

Request build_request(const json& object, const CommandSpec& spec, const std::vector<std::string>& names) {
  refuse_unknown_members(object, spec);
  Request req;
  req.cmd = spec.cmd;
  switch (spec.cmd) {
    case Command::kStatus:
    case Command::kCameras:
    case Command::kReload:
    case Command::kDoctor:
      break;
    case Command::kListSets:
      read_list_sets(object, req);
      break;
    case Command::kSetFeature:
      read_set_feature(object, names, req);
      break;
    case Command::kCaptureGlobal:
      read_capture(object, req);
      break;
    case Command::kCaptureIntrinsic:
      req.camera = require_camera(object, "camera", names);
      read_capture(object, req);
      break;
    case Command::kDeleteSet:
      read_delete_set(object, req);
      break;
    case Command::kPreview:
      read_preview(object, names, req);
      break;
    case Command::kWatch:
      req.stop = optional_bool(object, "stop", false);
      break;
    case Command::kAutoCapture:
      read_auto_capture(object, names, req);
      break;
  }
  return req;
}

}  // namespace

const char* to_string(Command cmd) {
  for (const auto& spec : command_specs()) {
    if (spec.cmd == cmd) return spec.name;
  }
  return "?";
}

const char* to_string(Feature feature) { return feature == Feature::kExposureUs ? "exposure_us" : "gain_db"; }

ParsedRequest parse_request(std::string_view line, const std::vector<std::string>& camera_names) {
  ParsedRequest out;
  if (line.size() > kMaxRequestLine) {
    out.error_reply =
        error_reply(nullptr, "request line longer than " + std::to_string(kMaxRequestLine) + " bytes");
    return out;
  }
  if (!nesting_within(line, kMaxNesting)) {
    out.error_reply =
        error_reply(nullptr, "request nested deeper than " + std::to_string(kMaxNesting) + " levels");
    return out;
  }
  json object = json::parse(line.begin(), line.end(), nullptr, /*allow_exceptions=*/false);
  if (object.is_discarded()) {
    out.error_reply = error_reply(nullptr,
                                  "request is not valid JSON; send one JSON object per line, e.g. "
                                  "{\"id\":1,\"cmd\":\"status\"}");
    return out;
  }
  if (!object.is_object()) {
    out.error_reply = error_reply(nullptr, "request must be a JSON object, got " + type_name(object));
    return out;
  }
  json id = nullptr;
  if (auto it = object.find("id"); it != object.end()) id = *it;
  try {
    auto c = object.find("cmd");
    if (c == object.end()) throw RequestError("missing \"cmd\"; commands are " + known_commands());
    if (!c->is_string())
      throw RequestError("cmd must be a string, got " + type_name(*c) + " " + quote_value(*c));
    const std::string name = c->get<std::string>();
    const auto& specs = command_specs();
    auto spec =
        std::find_if(specs.begin(), specs.end(), [&](const CommandSpec& s) { return name == s.name; });
    if (spec == specs.end()) {
      throw RequestError("unknown command " + quote_value(*c) + "; commands are " + known_commands());
    }
    Request req = build_request(object, *spec, camera_names);
    req.id = std::move(id);
    out.request = std::move(req);
  } catch (const RequestError& e) {
    out.error_reply = error_reply(id, e.what());
  } catch (const json::exception& e) {
    out.error_reply = error_reply(id, std::string("malformed request: ") + e.what());
  }
  return out;
}

json ok_reply(const json& id, json results) {
  json reply = json::object();
  reply["id"] = id;
  reply["ok"] = true;
  if (results.is_object()) {
    for (auto it = results.begin(); it != results.end(); ++it) {
      if (it.key() != "id" && it.key() != "ok") reply[it.key()] = std::move(it.value());
    }
  }
  return reply;
}

json error_reply(const json& id, const std::string& error) {
  return json{{"id", id}, {"ok", false}, {"error", error}};
}

std::string to_line(const json& message) {
  std::string line = message.dump(-1, ' ', false, json::error_handler_t::replace);
  line += '\n';
  return line;
}

json request_from_args(const std::vector<std::string>& args) {
  const std::string usage =
      "commands: status | cameras | list_sets [OFFSET [LIMIT]] | reload | doctor | capture_global "
      "[--no-board-check] [--force] [--wait-still SECONDS] | "
      "capture_intrinsic CAMERA [--no-board-check] [--force] [--wait-still SECONDS] | set_feature CAMERA "
      "exposure_us|gain_db VALUE | "
      "delete_set ID | auto-capture on|off [--intrinsic CAMERA]";
  if (args.empty()) throw std::invalid_argument("no command given; " + usage);
  const std::string& cmd = args[0];
  std::vector<std::string> rest(args.begin() + 1, args.end());
  bool check_board = true;
  bool force = false;
  rest.erase(std::remove_if(rest.begin(), rest.end(),
                            [&](const std::string& a) {
                              if (a == "--no-board-check") {
                                check_board = false;
                              } else if (a == "--force") {
                                force = true;
                              } else {
                                return false;
                              }
                              return true;
                            }),
             rest.end());
  std::optional<double> wait_still_s;
  for (auto it = rest.begin(); it != rest.end();) {
    if (*it != "--wait-still") {
      ++it;
      continue;
    }
    if (std::next(it) == rest.end()) throw std::invalid_argument("--wait-still needs SECONDS");
    const std::string& v = *std::next(it);
    std::size_t used = 0;
    double seconds = -1;
    try {
      seconds = std::stod(v, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != v.size() || !(seconds > 0))
      throw std::invalid_argument("--wait-still: SECONDS must be a positive number, got " + v);
    wait_still_s = seconds;
    it = rest.erase(it, std::next(it, 2));
  }
  const auto capture_options = [&](json& req) {
    if (!check_board) req["check_board"] = false;
    if (force) req["force"] = true;
    if (wait_still_s) req["wait_still_s"] = *wait_still_s;
  };
  auto expect = [&](std::size_t n, const std::string& form) {
    if (rest.size() != n) throw std::invalid_argument("usage: " + form);
  };
  json req = {{"id", 1}, {"cmd", cmd}};
  if (cmd == "status" || cmd == "cameras" || cmd == "reload" || cmd == "doctor") {
    expect(0, cmd);
  } else if (cmd == "list_sets") {
    if (rest.size() > 2) throw std::invalid_argument("usage: list_sets [OFFSET [LIMIT]]");
    for (std::size_t k = 0; k < rest.size(); ++k) {
      std::size_t used = 0;
      long long v = -1;
      try {
        v = std::stoll(rest[k], &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used != rest[k].size())
        throw std::invalid_argument("list_sets: OFFSET and LIMIT must be integers, got " + rest[k]);
      req[k == 0 ? "offset" : "limit"] = v;
    }
  } else if (cmd == "capture_global") {
    expect(0, "capture_global [--no-board-check] [--force] [--wait-still SECONDS]");
    capture_options(req);
  } else if (cmd == "capture_intrinsic") {
    expect(1, "capture_intrinsic CAMERA [--no-board-check] [--force] [--wait-still SECONDS]");
    req["camera"] = rest[0];
    capture_options(req);
  } else if (cmd == "set_feature") {
    expect(3, "set_feature CAMERA exposure_us|gain_db VALUE");
    req["camera"] = rest[0];
    req["feature"] = rest[1];
    std::size_t used = 0;
    double value = 0;
    try {
      value = std::stod(rest[2], &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != rest[2].size())
      throw std::invalid_argument("set_feature: VALUE must be a number, got " + rest[2]);
    req["value"] = value;
  } else if (cmd == "delete_set") {
    expect(1, "delete_set ID");
    std::size_t used = 0;
    long long id = 0;
    try {
      id = std::stoll(rest[0], &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != rest[0].size())
      throw std::invalid_argument("delete_set: ID must be a set number, got " + rest[0]);
    req["set"] = id;
  } else if (cmd == "auto-capture" || cmd == "auto_capture") {
    const std::string form = "auto-capture on|off [--intrinsic CAMERA]";
    std::string camera;
    if (rest.size() == 3 && rest[1] == "--intrinsic") {
      camera = rest[2];
      rest.resize(1);
    }
    expect(1, form);
    if (rest[0] != "on" && rest[0] != "off")
      throw std::invalid_argument("usage: " + form + " (got " + rest[0] + ")");
    req["cmd"] = "auto_capture";
    req["enabled"] = rest[0] == "on";
    req["kind"] = camera.empty() ? "global" : "intrinsic";
    if (!camera.empty()) req["camera"] = camera;
  } else {
    throw std::invalid_argument("unknown command \"" + cmd + "\"; " + usage);
  }
  return req;
}

namespace {

std::string scalar_text(const json& v) {
  if (v.is_string()) return v.get<std::string>();
  return v.dump(-1, ' ', false, json::error_handler_t::replace);
}

void flatten(const json& v, const std::string& prefix, std::ostringstream& os) {
  if (v.is_object()) {
    for (auto it = v.begin(); it != v.end(); ++it) {
      flatten(it.value(), prefix.empty() ? it.key() : prefix + "." + it.key(), os);
    }
  } else if (v.is_array() && !v.empty() && (v.front().is_object() || v.front().is_array())) {
    for (std::size_t i = 0; i < v.size(); ++i) {
      const json& item = v[i];
      std::string label = prefix + "[" + std::to_string(i) + "]";
      if (item.is_object() && item.contains("name") && item["name"].is_string()) {
        label = prefix + "[" + item["name"].get<std::string>() + "]";
      } else if (item.is_object() && item.contains("id") && item["id"].is_number()) {
        label = prefix + "[" + scalar_text(item["id"]) + "]";
      }
      flatten(item, label, os);
    }
  } else {
    os << prefix << ": " << scalar_text(v) << "\n";
  }
}

}  // namespace

std::string reply_to_text(const json& reply) {
  if (!reply.is_object()) return scalar_text(reply) + "\n";
  if (reply.value("ok", false) == false)
    return "error: " + scalar_text(reply.value("error", json("unknown"))) + "\n";
  json body = reply;
  body.erase("id");
  body.erase("ok");
  const bool guided = body.contains("guidance") || body.contains("auto_capture");
  const json g = body.value("guidance", json());
  const json a = body.value("auto_capture", json());
  body.erase("guidance");
  body.erase("auto_capture");
  if (body.empty() && !guided) return "ok\n";
  std::ostringstream os;
  flatten(body, "", os);
  if (guided) os << guidance_to_text(g, a);
  return os.str();
}

}  // namespace rigcal
