#include "rigcal/acquire/sys_value.h"

#include <fstream>

namespace rigcal {

std::optional<std::string> read_sys_value(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  if (!in || !std::getline(in, line)) return std::nullopt;
  while (!line.empty() &&
         (line.back() == ' ' || line.back() == '\n' || line.back() == '\r' || line.back() == '\t'))
    line.pop_back();
  return line;
}

std::optional<long> read_sys_long(const std::string& path, int base) {
  const auto text = read_sys_value(path);
  if (!text) return std::nullopt;
  try {
    std::size_t used = 0;
    const long v = std::stol(*text, &used, base);
    if (used == 0) return std::nullopt;
    return v;
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

}  // namespace rigcal
