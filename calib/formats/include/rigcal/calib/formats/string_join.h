#pragma once
// Lists in messages ("cameras cam1, cam3 never see the board"): the one way rigcal joins names.

#include <string>
#include <type_traits>

namespace rigcal {

// The elements of `items` (anything iterable whose elements convert to std::string, or are
// numbers), separated by `separator`.
template <typename Range>
std::string join(const Range& items, const std::string& separator = ", ") {
  std::string out;
  bool first = true;
  for (const auto& item : items) {
    if (!first) out += separator;
    first = false;
    if constexpr (std::is_arithmetic_v<std::decay_t<decltype(item)>>)
      out += std::to_string(item);
    else
      out += item;
  }
  return out;
}

}  // namespace rigcal
