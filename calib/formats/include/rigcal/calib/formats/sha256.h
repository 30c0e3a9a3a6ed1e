#pragma once
// SHA-256 (OpenSSL's EVP), for the content hashes the formats record: calibration.yaml's
// session_yaml_sha256, the corner cache's keys.

#include <string>
#include <string_view>

namespace rigcal {

// Lower-case hex digest of data.
std::string sha256_hex(std::string_view data);

}  // namespace rigcal
