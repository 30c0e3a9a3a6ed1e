#pragma once
// Reading the members of a control-protocol message (docs/protocol.md) with errors that name
// the member's place: "status.cameras[2].fps: expected a number, got string". Each function
// throws std::invalid_argument; `where` is the place of the object j ("status",
// "guidance.cameras[1]"). Missing members take the fallback; null reads as absent where a member
// may be null.

#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

namespace rigcal::protocol {

[[noreturn]] void fail(const std::string& where, const std::string& what);

std::string member(const std::string& where, const char* key);         // "where.key"
std::string indexed(const std::string& where, std::size_t k);          // "where[k]"
const nlohmann::json* find(const nlohmann::json& j, const char* key);  // nullptr when absent
void require_object(const nlohmann::json& j, const std::string& where);

// A finite number: missing -> fallback, null -> nullopt.
std::optional<double> optional_number(const nlohmann::json& j, const char* key, const std::string& where,
                                      std::optional<double> fallback = std::nullopt);
double number(const nlohmann::json& j, const char* key, const std::string& where, double fallback = 0);
// A 1 sigma, a target or a distance: never negative. `required`: a missing member is an error
// rather than 0 (a 0 sigma would read as a met target).
std::optional<double> optional_sigma(const nlohmann::json& j, const char* key, const std::string& where);
double sigma(const nlohmann::json& j, const char* key, const std::string& where, bool required = false);
// A non-negative integer up to 1e9 (sets, ids, updates): missing -> 0.
int count(const nlohmann::json& j, const char* key, const std::string& where);
// A non-negative integer of any size (frame counters, sequence numbers): missing -> 0.
std::uint64_t counter(const nlohmann::json& j, const char* key, const std::string& where);
// Any integer (timestamps): missing -> 0.
std::int64_t integer(const nlohmann::json& j, const char* key, const std::string& where);
bool boolean(const nlohmann::json& j, const char* key, const std::string& where, bool fallback = false);
// Missing or null -> "".
std::string text(const nlohmann::json& j, const char* key, const std::string& where);
// Missing or null -> nullptr.
const nlohmann::json* array(const nlohmann::json& j, const char* key, const std::string& where);

// fn(element, its place "where.key[k]") for every element of the array j[key]; none when absent or null.
template <typename Fn>
void for_each_element(const nlohmann::json& j, const char* key, const std::string& where, Fn fn) {
  const nlohmann::json* a = array(j, key, where);
  if (!a) return;
  for (std::size_t k = 0; k < a->size(); ++k) fn((*a)[k], indexed(member(where, key), k));
}

}  // namespace rigcal::protocol
