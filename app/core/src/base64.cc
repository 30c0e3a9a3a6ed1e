#include "rigcal/app/base64.h"

#include <array>

namespace rigcal::app {
namespace {

constexpr std::int8_t kSkip = -2;

constexpr std::array<std::int8_t, 256> make_table() {
  std::array<std::int8_t, 256> table{};
  for (auto& v : table) v = -1;
  const char* alphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  for (int i = 0; i < 64; ++i) table[static_cast<unsigned char>(alphabet[i])] = static_cast<std::int8_t>(i);
  for (char c : {' ', '\n', '\r', '\t'}) table[static_cast<unsigned char>(c)] = kSkip;
  return table;
}

constexpr auto kTable = make_table();

}  // namespace

std::optional<std::size_t> base64_decode(std::string_view text, std::uint8_t* out, std::size_t capacity) {
  std::size_t n = 0;
  std::uint32_t acc = 0;
  int bits = 0;
  int padding = 0;
  std::size_t symbols = 0;
  for (char c : text) {
    if (c == '=') {
      ++padding;
      ++symbols;
      continue;
    }
    const std::int8_t v = kTable[static_cast<unsigned char>(c)];
    if (v == kSkip) continue;
    if (v < 0 || padding > 0) return std::nullopt;  // not base64, or data after padding
    acc = (acc << 6) | static_cast<std::uint32_t>(v);
    bits += 6;
    ++symbols;
    if (bits >= 8) {
      bits -= 8;
      if (n < capacity) out[n] = static_cast<std::uint8_t>((acc >> bits) & 0xFF);
      ++n;
    }
  }
  if (padding > 2 || (padding > 0 && symbols % 4 != 0)) return std::nullopt;
  if (padding == 0 && symbols % 4 == 1) return std::nullopt;
  return n;
}

std::optional<std::vector<std::uint8_t>> base64_decode(std::string_view text) {
  std::vector<std::uint8_t> out(text.size() / 4 * 3 + 3);
  const auto n = base64_decode(text, out.data(), out.size());
  if (!n) return std::nullopt;
  out.resize(*n);
  return out;
}

}  // namespace rigcal::app
