#include "rigcal/acquire/pixel_format.h"

#include <cctype>

namespace rigcal {

PixelFormatInfo pixel_format_info(const std::string& name) {
  PixelFormatInfo info;
  std::string rest;
  if (name.rfind("Mono", 0) == 0) {
    rest = name.substr(4);
  } else if (name.rfind("Bayer", 0) == 0 && name.size() > 7) {
    const std::string p = name.substr(5, 2);
    if (p == "RG")
      info.bayer_pattern = "RGGB";
    else if (p == "BG")
      info.bayer_pattern = "BGGR";
    else if (p == "GR")
      info.bayer_pattern = "GRBG";
    else if (p == "GB")
      info.bayer_pattern = "GBRG";
    else
      return PixelFormatInfo{};
    rest = name.substr(7);
  } else {
    return PixelFormatInfo{};
  }
  std::size_t digits = 0;
  while (digits < rest.size() && std::isdigit(static_cast<unsigned char>(rest[digits]))) ++digits;
  if (digits == 0) return PixelFormatInfo{};
  const int bits = std::stoi(rest.substr(0, digits));
  if (bits != 8 && bits != 10 && bits != 12 && bits != 14 && bits != 16) return PixelFormatInfo{};
  const std::string suffix = rest.substr(digits);
  if (!suffix.empty() && suffix != "p" && suffix != "Packed") return PixelFormatInfo{};
  info.bits = bits;
  info.packed = !suffix.empty();
  return info;
}

}  // namespace rigcal
