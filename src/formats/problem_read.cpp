// The typed readers of problem-file values (formats/problem_read.hpp).
#include "formats/problem_read.hpp"

#include <cmath>
#include <string>

#include "helisynth/error.hpp"

namespace helisynth::detail {

using nlohmann::json;

const json* member(const json& object, const char* key) {
  const auto it = object.find(key);
  return it == object.end() ? nullptr : &*it;
}

const json& required_member(const json& object, const char* key, const std::string& path) {
  if (!object.is_object()) throw InputError(path, "expected an object, got " + describe(object));
  const json* found = member(object, key);
  if (found == nullptr) throw InputError(path, "missing required key " + quoted(key));
  return *found;
}

const json& object_at(const json& value, const std::string& path) {
  if (!value.is_object()) throw InputError(path, "expected an object, got " + describe(value));
  return value;
}

double finite_number(const json& value, const std::string& path) {
  if (!value.is_number()) throw InputError(path, "expected a number, got " + describe(value));
  const double d = value.get<double>();
  if (!std::isfinite(d)) throw InputError(path, "must be finite, got " + number_text(value));
  return d;
}

double positive_number(const json& value, const std::string& path) {
  const double d = finite_number(value, path);
  if (!(d > 0)) throw InputError(path, "must be > 0, got " + number_text(value));
  return d;
}

double nonnegative_number(const json& value, const std::string& path) {
  const double d = finite_number(value, path);
  if (!(d >= 0)) throw InputError(path, "must be >= 0, got " + number_text(value));
  return d;
}

double optional_number(const json& object, const char* key, const std::string& path,
                       double fallback, NumberReader read) {
  const json* value = member(object, key);
  return value == nullptr ? fallback : read(*value, child(path, key));
}

const json& array_of(const json& value, std::size_t size, const std::string& path) {
  if (!value.is_array()) {
    throw InputError(path,
                     "expected an array of " + std::to_string(size) + ", got " + describe(value));
  }
  if (value.size() != size) {
    throw InputError(
        path, "expected " + std::to_string(size) + " entries, got " + std::to_string(value.size()));
  }
  return value;
}

}  // namespace helisynth::detail
