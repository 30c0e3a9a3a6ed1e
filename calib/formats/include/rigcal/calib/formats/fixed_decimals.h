#pragma once
// A number written with a fixed count of decimals, as messages and the report show figures
// ("cam3 position 0.031 mm").

#include <sstream>
#include <string>

namespace rigcal {

inline std::string fixed_decimals(double v, int digits) {
  std::ostringstream s;
  s.precision(digits);
  s << std::fixed << v;
  return s.str();
}

}  // namespace rigcal
