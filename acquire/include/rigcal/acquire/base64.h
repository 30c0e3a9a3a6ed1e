#pragma once
// Base64 (RFC 4648, standard alphabet, padded) of the control protocol's preview pixels
// (docs/protocol.md, "preview"): the daemon encodes, the clients decode.

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace rigcal {

std::string base64_encode(const std::uint8_t* data, std::size_t size);

// Throws std::invalid_argument on a length that is not a multiple of 4, a character outside the
// alphabet or misplaced padding.
std::vector<std::uint8_t> base64_decode(std::string_view text);

// As base64_decode, into out[0, capacity) without allocating (a preview's pixels go straight
// into its image). Returns the decoded length, which may exceed capacity (the excess is not
// written): the caller compares it with what it expected.
std::size_t base64_decode_into(std::string_view text, std::uint8_t* out, std::size_t capacity);

}  // namespace rigcal
