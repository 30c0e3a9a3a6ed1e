#pragma once
// The daemon's clock units and the times it writes in messages (private to acquire/src/daemon_*.cc).

#include <cstdint>
#include <ctime>
#include <sstream>
#include <string>

namespace rigcal {

inline constexpr std::int64_t kNsPerS = 1'000'000'000;
inline constexpr std::int64_t kFpsWindowNs = 2 * kNsPerS;

inline std::string seconds_text(double s) {
  std::ostringstream os;
  os.precision(1);
  os << std::fixed << s << " s";
  return os.str();
}

inline std::string iso_time(std::int64_t ns) {
  const std::time_t t = static_cast<std::time_t>(ns / kNsPerS);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof(buf), "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

}  // namespace rigcal
