#include "rigcal/acquire/protocol_fields.h"

#include <cmath>
#include <limits>
#include <stdexcept>

namespace rigcal::protocol {

using nlohmann::json;

void fail(const std::string& where, const std::string& what) {
  throw std::invalid_argument(where + ": " + what);
}

std::string member(const std::string& where, const char* key) { return where + "." + key; }

std::string indexed(const std::string& where, std::size_t k) { return where + "[" + std::to_string(k) + "]"; }

const json* find(const json& j, const char* key) {
  const auto it = j.find(key);
  return it == j.end() ? nullptr : &*it;
}

void require_object(const json& j, const std::string& where) {
  if (!j.is_object()) fail(where, std::string("expected an object, got ") + j.type_name());
}

std::optional<double> optional_number(const json& j, const char* key, const std::string& where,
                                      std::optional<double> fallback) {
  const json* v = find(j, key);
  if (!v) return fallback;
  if (v->is_null()) return std::nullopt;
  if (!v->is_number()) fail(member(where, key), std::string("expected a number, got ") + v->type_name());
  const double x = v->get<double>();
  if (!std::isfinite(x)) fail(member(where, key), "not a finite number");
  return x;
}

double number(const json& j, const char* key, const std::string& where, double fallback) {
  const std::optional<double> x = optional_number(j, key, where, fallback);
  if (!x) fail(member(where, key), "expected a number, got null");
  return *x;
}

std::optional<double> optional_sigma(const json& j, const char* key, const std::string& where) {
  const std::optional<double> x = optional_number(j, key, where);
  if (x && *x < 0) fail(member(where, key), "negative (" + std::to_string(*x) + ")");
  return x;
}

double sigma(const json& j, const char* key, const std::string& where, bool required) {
  if (required && !find(j, key)) fail(member(where, key), "missing");
  const double x = number(j, key, where);
  if (x < 0) fail(member(where, key), "negative (" + std::to_string(x) + ")");
  return x;
}

int count(const json& j, const char* key, const std::string& where) {
  const json* v = find(j, key);
  if (!v) return 0;
  if (!v->is_number_integer() || v->get<long long>() < 0 || v->get<long long>() > 1000000000) {
    fail(member(where, key), "expected a count, got " + v->dump());
  }
  return v->get<int>();
}

std::uint64_t counter(const json& j, const char* key, const std::string& where) {
  const json* v = find(j, key);
  if (!v) return 0;
  if (v->is_number_unsigned()) return v->get<std::uint64_t>();
  if (!v->is_number_integer() || v->get<std::int64_t>() < 0) {
    fail(member(where, key), "expected a count, got " + v->dump());
  }
  return static_cast<std::uint64_t>(v->get<std::int64_t>());
}

std::int64_t integer(const json& j, const char* key, const std::string& where) {
  const json* v = find(j, key);
  if (!v) return 0;
  if (!v->is_number_integer() ||
      (v->is_number_unsigned() &&
       v->get<std::uint64_t>() > std::uint64_t(std::numeric_limits<std::int64_t>::max()))) {
    fail(member(where, key), "expected an integer, got " + v->dump());
  }
  return v->get<std::int64_t>();
}

bool boolean(const json& j, const char* key, const std::string& where, bool fallback) {
  const json* v = find(j, key);
  if (!v || v->is_null()) return fallback;
  if (!v->is_boolean())
    fail(member(where, key), std::string("expected true or false, got ") + v->type_name());
  return v->get<bool>();
}

std::string text(const json& j, const char* key, const std::string& where) {
  const json* v = find(j, key);
  if (!v || v->is_null()) return {};
  if (!v->is_string()) fail(member(where, key), std::string("expected a string, got ") + v->type_name());
  return v->get<std::string>();
}

const json* array(const json& j, const char* key, const std::string& where) {
  const json* v = find(j, key);
  if (!v || v->is_null()) return nullptr;
  if (!v->is_array()) fail(member(where, key), std::string("expected an array, got ") + v->type_name());
  return v;
}

}  // namespace rigcal::protocol
