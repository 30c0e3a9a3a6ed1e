#pragma once
// Strict YAML reading shared by the rigcal file formats (private to the formats component; the
// writing half is public, yaml_writer.h). Every reading error is one FormatError
//   "<file>:<line>: <dotted.key> <what was expected>, got <value>"
// with the 1-based line of yaml-cpp's Mark.

#include <yaml-cpp/yaml.h>

#include <cstdint>
#include <initializer_list>
#include <optional>
#include <string>
#include <vector>

#include "rigcal/calib/formats/yaml_writer.h"

namespace rigcal::yaml_io {

class Map;

// A node of a parsed document with what an error message needs: the file, the dotted key and
// the lines of the node itself and of the key that introduced it.
class Value {
 public:
  Value(std::string file, YAML::Node node, std::string key, int line, int key_line);

  int line() const { return line_; }

  // Throws "<file>:<line>: <key> <expectation>, got <this value>".
  [[noreturn]] void fail(const std::string& expectation) const;
  // Throws "<file>:<line>: <key> <message>" (for messages that name no value).
  [[noreturn]] void fail_plain(const std::string& message) const;
  std::string describe() const;  // the value as written, short: -12, "cam 1", [1, 2, 3], null

  double number() const;                    // finite
  double number_or_nonfinite() const;       // also .nan, .inf, -.inf
  double number_at_least(double lo) const;  // >= lo
  double number_above(double lo) const;     // > lo
  std::int64_t int64() const;
  int integer() const;  // fits an int
  int integer_in(int lo, int hi) const;
  int integer_at_least(int lo) const;
  std::uint64_t uint64() const;
  std::uint32_t uint32() const;
  bool boolean() const;
  std::string string() const;
  std::string nonempty_string() const;
  std::vector<Value> sequence() const;
  std::vector<Value> sequence_of_size(std::size_t n, const std::string& shape) const;
  // A mapping whose keys must all be in allowed (unknown or repeated keys throw).
  Map map(std::initializer_list<const char*> allowed) const;

  // A fixed-size list of finite numbers, e.g. [x, y, z].
  std::vector<double> numbers(std::size_t n, const std::string& shape) const;

 private:
  friend class Map;
  std::string file_;
  YAML::Node node_;
  std::string key_;
  int line_;      // of the node; falls back to key_line when yaml-cpp has no mark
  int key_line_;  // of the key that introduced the node (0 for the document itself)
};

class Map {
 public:
  Map(const Value& self, std::initializer_list<const char*> allowed);

  bool has(const char* key) const;
  Value required(const char* key) const;  // "<key> is required, got nothing" at the parent's line
  std::optional<Value> optional(const char* key) const;

 private:
  Value child(const char* key) const;
  Value self_;
};

// Parses text; malformed YAML throws a FormatError at the parser's line. The result is the
// document (key "", line of its first node, key line 0 so that missing top-level keys have no line).
Value parse_document(const std::string& text, const std::string& file);

// Key of a list item: "cameras" , 2 -> "cameras[2]".
std::string item_key(const std::string& list_key, std::size_t index);

}  // namespace rigcal::yaml_io
