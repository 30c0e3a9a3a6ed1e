#include "rigcal/calib/formats/format_error.h"

namespace rigcal {

namespace {
std::string compose(const std::string& file, int line, const std::string& what) {
  std::string prefix = file;
  if (line > 0) prefix += ":" + std::to_string(line);
  return prefix + ": " + what;
}
}  // namespace

FormatError::FormatError(std::string file, int line, std::string key, const std::string& what)
    : std::runtime_error(compose(file, line, what)),
      file_(std::move(file)),
      line_(line),
      key_(std::move(key)) {}

}  // namespace rigcal
