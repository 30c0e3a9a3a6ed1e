#pragma once
// Base64 (RFC 4648) decoding of the preview events' image payloads.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string_view>
#include <vector>

namespace rigcal::app {

// nullopt on a character outside the alphabet or a bad length; whitespace is skipped.
std::optional<std::vector<std::uint8_t>> base64_decode(std::string_view text);

// Decodes into out[0, capacity) and returns the decoded length, which may exceed capacity (the
// excess is not written): the caller compares it with what it expected.
std::optional<std::size_t> base64_decode(std::string_view text, std::uint8_t* out, std::size_t capacity);

}  // namespace rigcal::app
