#pragma once
// The error every reader of a rigcal file throws: it names the file, the line and the key, so a
// message such as "rig.yaml:14: board.square_mm must be > 0, got -12" reaches the user intact.

#include <stdexcept>
#include <string>

namespace rigcal {

class FormatError : public std::runtime_error {
 public:
  // line is 1-based; 0 when the problem has no line (a missing file, a missing top-level key).
  FormatError(std::string file, int line, std::string key, const std::string& what);

  const std::string& file() const { return file_; }
  int line() const { return line_; }
  const std::string& key() const { return key_; }

 private:
  std::string file_;
  int line_;
  std::string key_;
};

}  // namespace rigcal
