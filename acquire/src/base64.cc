#include "rigcal/acquire/base64.h"

#include <array>
#include <stdexcept>

namespace rigcal {
namespace {

constexpr char kBase64Alphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

// Symbol values, -1 outside the alphabet: a table, since a preview decodes ~0.5 MB per frame.
constexpr std::array<std::int8_t, 256> make_symbol_table() {
  std::array<std::int8_t, 256> table{};
  for (auto& v : table) v = -1;
  for (int i = 0; i < 64; ++i)
    table[static_cast<unsigned char>(kBase64Alphabet[i])] = static_cast<std::int8_t>(i);
  return table;
}
constexpr std::array<std::int8_t, 256> kSymbolValue = make_symbol_table();

int symbol_value(char c) { return kSymbolValue[static_cast<unsigned char>(c)]; }

// Padding of the last quantum; throws when the text cannot be base64.
int padding(std::string_view text) {
  if (text.size() % 4 != 0) throw std::invalid_argument("base64 length is not a multiple of 4");
  if (text.empty()) return 0;
  const std::size_t n = text.size();
  const int pad = (text[n - 1] == '=') + (text[n - 2] == '=');
  if (pad == 1 && text[n - 2] == '=') throw std::invalid_argument("bad base64 padding");
  return pad;
}

}  // namespace

std::string base64_encode(const std::uint8_t* data, std::size_t size) {
  std::string out;
  out.reserve((size + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < size; i += 3) {
    const std::uint32_t v = (std::uint32_t{data[i]} << 16) | (std::uint32_t{data[i + 1]} << 8) | data[i + 2];
    out += kBase64Alphabet[(v >> 18) & 63];
    out += kBase64Alphabet[(v >> 12) & 63];
    out += kBase64Alphabet[(v >> 6) & 63];
    out += kBase64Alphabet[v & 63];
  }
  if (i + 1 == size) {
    const std::uint32_t v = std::uint32_t{data[i]} << 16;
    out += kBase64Alphabet[(v >> 18) & 63];
    out += kBase64Alphabet[(v >> 12) & 63];
    out += "==";
  } else if (i + 2 == size) {
    const std::uint32_t v = (std::uint32_t{data[i]} << 16) | (std::uint32_t{data[i + 1]} << 8);
    out += kBase64Alphabet[(v >> 18) & 63];
    out += kBase64Alphabet[(v >> 12) & 63];
    out += kBase64Alphabet[(v >> 6) & 63];
    out += '=';
  }
  return out;
}

std::size_t base64_decode_into(std::string_view text, std::uint8_t* out, std::size_t capacity) {
  const int pad = padding(text);
  std::size_t n = 0;
  auto put = [&](std::uint32_t byte) {
    if (n < capacity) out[n] = static_cast<std::uint8_t>(byte);
    ++n;
  };
  for (std::size_t i = 0; i < text.size(); i += 4) {
    const int quantum_pad = i + 4 == text.size() ? pad : 0;
    std::uint32_t v = 0;
    for (int k = 0; k < 4; ++k) {
      const int d = k >= 4 - quantum_pad ? 0 : symbol_value(text[i + static_cast<std::size_t>(k)]);
      if (d < 0) throw std::invalid_argument("bad base64 character");
      v = (v << 6) | static_cast<std::uint32_t>(d);
    }
    put((v >> 16) & 0xFF);
    if (quantum_pad < 2) put((v >> 8) & 0xFF);
    if (quantum_pad < 1) put(v & 0xFF);
  }
  return n;
}

std::vector<std::uint8_t> base64_decode(std::string_view text) {
  const std::size_t size = text.size() / 4 * 3 - static_cast<std::size_t>(padding(text));
  std::vector<std::uint8_t> out(size);
  base64_decode_into(text, out.data(), out.size());
  return out;
}

}  // namespace rigcal
