#include "yaml_io.h"

#include <charconv>
#include <climits>
#include <cmath>
#include <map>
#include <set>
#include <stdexcept>
#include <string_view>

#include "rigcal/calib/formats/format_error.h"
#include "rigcal/calib/formats/string_join.h"

namespace rigcal::yaml_io {

namespace {

int line_of(const YAML::Node& node, int fallback) {
  const YAML::Mark mark = node.Mark();
  return mark.is_null() ? fallback : mark.line + 1;
}

bool is_quoted(const YAML::Node& node) { return node.Tag() == "!"; }

// YAML 1.2 core schema numbers: decimal, 0x hex, 0o octal, with an optional sign.
bool parse_magnitude(std::string_view v, bool* negative, std::uint64_t* magnitude) {
  *negative = false;
  if (!v.empty() && (v[0] == '+' || v[0] == '-')) {
    *negative = v[0] == '-';
    v.remove_prefix(1);
  }
  int base = 10;
  if (v.size() > 2 && v[0] == '0' && (v[1] == 'x' || v[1] == 'X')) {
    base = 16;
    v.remove_prefix(2);
  } else if (v.size() > 2 && v[0] == '0' && v[1] == 'o') {
    base = 8;
    v.remove_prefix(2);
  }
  if (v.empty() || v[0] == '+' || v[0] == '-') return false;
  const auto r = std::from_chars(v.data(), v.data() + v.size(), *magnitude, base);
  return r.ec == std::errc{} && r.ptr == v.data() + v.size();
}

bool parse_int64(const std::string& s, std::int64_t* out) {
  bool negative = false;
  std::uint64_t m = 0;
  if (!parse_magnitude(s, &negative, &m)) return false;
  constexpr std::uint64_t kMax = static_cast<std::uint64_t>(INT64_MAX);
  if (negative) {
    if (m > kMax + 1) return false;
    *out = m == kMax + 1 ? INT64_MIN : -static_cast<std::int64_t>(m);
  } else {
    if (m > kMax) return false;
    *out = static_cast<std::int64_t>(m);
  }
  return true;
}

bool parse_finite_double(const std::string& s, double* out) {
  std::string_view v(s);
  if (!v.empty() && v[0] == '+') v.remove_prefix(1);  // from_chars takes '-' but not '+'
  if (v.empty() || v[0] == '+' || (v[0] == '-' && s[0] == '+')) return false;
  const auto r = std::from_chars(v.data(), v.data() + v.size(), *out, std::chars_format::general);
  return r.ec == std::errc{} && r.ptr == v.data() + v.size() && std::isfinite(*out);
}

bool parse_nonfinite(const std::string& s, double* out) {
  static const std::set<std::string> nan = {".nan", ".NaN", ".NAN"};
  static const std::set<std::string> inf = {".inf", ".Inf", ".INF", "+.inf", "+.Inf", "+.INF"};
  static const std::set<std::string> neg_inf = {"-.inf", "-.Inf", "-.INF"};
  if (nan.count(s)) {
    *out = std::nan("");
  } else if (inf.count(s)) {
    *out = HUGE_VAL;
  } else if (neg_inf.count(s)) {
    *out = -HUGE_VAL;
  } else {
    return false;
  }
  return true;
}

bool is_bool_or_null_word(const std::string& s) {
  // YAML 1.1 readers (PyYAML) also take yes/no/on/off/y/n as booleans.
  static const std::set<std::string> words = {"true", "false", "yes", "no",   "on",
                                              "off",  "y",     "n",   "null", "~"};
  std::string lower;
  for (char c : s) lower += static_cast<char>(c >= 'A' && c <= 'Z' ? c - 'A' + 'a' : c);
  return words.count(lower) > 0;
}

std::string child_key(const std::string& parent, const std::string& key) {
  return parent.empty() ? key : parent + "." + key;
}

std::string display_key(const std::string& key) { return key.empty() ? "the document" : key; }

}  // namespace

Value::Value(std::string file, YAML::Node node, std::string key, int line, int key_line)
    : file_(std::move(file)),
      node_(std::move(node)),
      key_(std::move(key)),
      line_(line),
      key_line_(key_line) {}

void Value::fail(const std::string& expectation) const {
  throw FormatError(file_, line_, key_, display_key(key_) + " " + expectation + ", got " + describe());
}

void Value::fail_plain(const std::string& message) const {
  throw FormatError(file_, line_, key_, display_key(key_) + " " + message);
}

std::string Value::describe() const {
  if (!node_.IsDefined() || node_.IsNull()) return key_.empty() ? "an empty document" : "null";
  std::string s;
  if (node_.IsScalar()) {
    s = node_.Scalar();
    if (is_quoted(node_) || s.empty()) s = "\"" + s + "\"";
  } else {
    YAML::Emitter out;
    out.SetSeqFormat(YAML::Flow);
    out.SetMapFormat(YAML::Flow);
    out << node_;
    s = out.c_str();
  }
  // One short line: the message must stay readable whatever the file holds.
  constexpr std::size_t kMaxShown = 60;
  if (s.size() > kMaxShown) s = s.substr(0, kMaxShown) + "...";
  std::string shown;
  for (char c : s) shown += c == '\n' ? std::string("\\n") : std::string(1, c);
  return shown;
}

double Value::number() const {
  double v = 0;
  if (!node_.IsScalar() || is_quoted(node_) || !parse_finite_double(node_.Scalar(), &v))
    fail("must be a number");
  return v;
}

double Value::number_or_nonfinite() const {
  double v = 0;
  if (!node_.IsScalar() || is_quoted(node_) ||
      !(parse_finite_double(node_.Scalar(), &v) || parse_nonfinite(node_.Scalar(), &v))) {
    fail("must be a number");
  }
  return v;
}

double Value::number_at_least(double lo) const {
  const double v = number();
  if (!(v >= lo)) fail("must be >= " + format_double(lo));
  return v;
}

double Value::number_above(double lo) const {
  const double v = number();
  if (!(v > lo)) fail("must be > " + format_double(lo));
  return v;
}

std::int64_t Value::int64() const {
  std::int64_t v = 0;
  if (!node_.IsScalar() || is_quoted(node_) || !parse_int64(node_.Scalar(), &v)) {
    fail("must be an integer");
  }
  return v;
}

int Value::integer() const {
  const std::int64_t v = int64();
  if (v < INT_MIN || v > INT_MAX)
    fail("must be an integer in [" + std::to_string(INT_MIN) + ", " + std::to_string(INT_MAX) + "]");
  return static_cast<int>(v);
}

int Value::integer_in(int lo, int hi) const {
  const int v = integer();
  if (v < lo || v > hi) fail("must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return v;
}

int Value::integer_at_least(int lo) const {
  const int v = integer();
  if (v < lo) fail("must be >= " + std::to_string(lo));
  return v;
}

std::uint64_t Value::uint64() const {
  bool negative = false;
  std::uint64_t m = 0;
  if (!node_.IsScalar() || is_quoted(node_) || !parse_magnitude(node_.Scalar(), &negative, &m) ||
      (negative && m != 0)) {
    fail("must be an integer >= 0");
  }
  return m;
}

std::uint32_t Value::uint32() const {
  const std::uint64_t v = uint64();
  if (v > UINT32_MAX) fail("must be an integer in [0, 0xffffffff]");
  return static_cast<std::uint32_t>(v);
}

bool Value::boolean() const {
  static const std::set<std::string> yes = {"true", "True", "TRUE"};
  static const std::set<std::string> no = {"false", "False", "FALSE"};
  if (node_.IsScalar() && !is_quoted(node_)) {
    if (yes.count(node_.Scalar())) return true;
    if (no.count(node_.Scalar())) return false;
  }
  fail("must be true or false");
}

std::string Value::string() const {
  if (!node_.IsScalar()) fail("must be a string");
  return node_.Scalar();
}

std::string Value::nonempty_string() const {
  const std::string s = string();
  if (s.empty()) fail("must not be empty");
  return s;
}

std::vector<Value> Value::sequence() const {
  if (!node_.IsSequence()) fail("must be a sequence");
  std::vector<Value> items;
  std::size_t i = 0;
  for (const YAML::Node& item : node_) {
    const int line = line_of(item, line_);
    items.emplace_back(file_, item, item_key(key_, i++), line, line);
  }
  return items;
}

std::vector<Value> Value::sequence_of_size(std::size_t n, const std::string& shape) const {
  if (!node_.IsSequence() || node_.size() != n) fail("must be " + shape);
  return sequence();
}

std::vector<double> Value::numbers(std::size_t n, const std::string& shape) const {
  std::vector<double> v;
  for (const Value& item : sequence_of_size(n, shape)) v.push_back(item.number());
  return v;
}

Map Value::map(std::initializer_list<const char*> allowed) const { return Map(*this, allowed); }

Map::Map(const Value& self, std::initializer_list<const char*> allowed) : self_(self) {
  if (!self_.node_.IsMap()) self_.fail("must be a mapping");
  std::set<std::string> known(allowed.begin(), allowed.end());
  std::map<std::string, int> seen;
  for (auto it = self_.node_.begin(); it != self_.node_.end(); ++it) {
    const int line = line_of(it->first, self_.line_);
    if (!it->first.IsScalar()) {
      Value(self_.file_, it->first, self_.key_, line, line).fail("keys must be strings");
    }
    const std::string& k = it->first.Scalar();
    const std::string key = child_key(self_.key_, k);
    if (!known.count(k)) {
      throw FormatError(
          self_.file_, line, key,
          key + " is not a known key (" + display_key(self_.key_) + " takes " + join(allowed) + ")");
    }
    const auto [previous, inserted] = seen.emplace(k, line);
    if (!inserted) {
      throw FormatError(self_.file_, line, key,
                        key + " is given twice (first on line " + std::to_string(previous->second) + ")");
    }
  }
}

Value Map::child(const char* key) const {
  for (auto it = self_.node_.begin(); it != self_.node_.end(); ++it) {
    if (it->first.Scalar() == key) {
      const int key_line = line_of(it->first, self_.line_);
      // An empty value's mark is the next token, often on a later line: name the key's line.
      const int line = it->second.IsNull() ? key_line : line_of(it->second, key_line);
      return Value(self_.file_, it->second, child_key(self_.key_, key), line, key_line);
    }
  }
  throw std::logic_error("yaml_io::Map::child: no key " + std::string(key));
}

bool Map::has(const char* key) const {
  for (auto it = self_.node_.begin(); it != self_.node_.end(); ++it) {
    if (it->first.Scalar() == key) return true;
  }
  return false;
}

Value Map::required(const char* key) const {
  if (!has(key)) {
    const std::string k = child_key(self_.key_, key);
    throw FormatError(self_.file_, self_.key_line_, k, k + " is required, got nothing");
  }
  return child(key);
}

std::optional<Value> Map::optional(const char* key) const {
  if (!has(key)) return std::nullopt;
  return child(key);
}

Value parse_document(const std::string& text, const std::string& file) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw FormatError(file, e.mark.is_null() ? 0 : e.mark.line + 1, "", "malformed YAML: " + e.msg);
  }
  return Value(file, root, "", line_of(root, 1), 0);
}

std::string item_key(const std::string& list_key, std::size_t index) {
  return list_key + "[" + std::to_string(index) + "]";
}

std::string format_double(double v) {
  if (std::isnan(v)) return ".nan";
  if (std::isinf(v)) return v > 0 ? ".inf" : "-.inf";
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);  // shortest text that reads back exactly
  return std::string(buf, r.ptr);
}

void emit_double(YAML::Emitter& out, double v) { out << format_double(v); }

void emit_doubles_flow(YAML::Emitter& out, const double* v, std::size_t n) {
  out << YAML::Flow << YAML::BeginSeq;
  for (std::size_t i = 0; i < n; ++i) emit_double(out, v[i]);
  out << YAML::EndSeq;
}

void emit_string(YAML::Emitter& out, const std::string& s) {
  double d = 0;
  std::int64_t i = 0;
  if (s.empty() || is_bool_or_null_word(s) || parse_finite_double(s, &d) || parse_nonfinite(s, &d) ||
      parse_int64(s, &i)) {
    out << YAML::DoubleQuoted << s;
  } else {
    out << s;
  }
}

void emit_key(YAML::Emitter& out, const char* key) { out << YAML::Key << key << YAML::Value; }

std::string finish(const YAML::Emitter& out) {
  if (!out.good()) throw std::logic_error("YAML emitter: " + out.GetLastError());
  return std::string(out.c_str()) + "\n";
}

}  // namespace rigcal::yaml_io
