// Dotted keys into a problem document (problem_edit.hpp).
#include "helisynth/problem_edit.hpp"

#include <cstddef>
#include <string>

#include "helisynth/error.hpp"

namespace helisynth {
namespace {

using nlohmann::json;

bool is_index(const std::string& segment) {
  if (segment.empty() || segment.size() > 9) return false;
  for (char c : segment) {
    if (c < '0' || c > '9') return false;
  }
  return segment.size() == 1 || segment[0] != '0';
}

bool numeric_array(const json& v) {
  if (!v.is_array() || v.empty()) return false;
  for (const json& e : v) {
    if (!e.is_number()) return false;
  }
  return true;
}

}  // namespace

json::json_pointer numeric_key(const json& doc, const std::string& key) {
  if (key.empty()) throw InputError("", "empty key (expected a dotted path such as controller.k1)");
  json::json_pointer pointer;
  const json* node = &doc;
  std::size_t begin = 0;
  while (true) {
    const std::size_t dot = key.find('.', begin);
    const std::string segment = key.substr(begin, dot == std::string::npos ? std::string::npos : dot - begin);
    if (segment.empty()) throw InputError(pointer.to_string(), "key '" + key + "' has an empty segment");
    if (node->is_object()) {
      if (!node->contains(segment)) {
        throw InputError(pointer.to_string(), "key '" + key + "': no field '" + segment +
                                                  "' here (a field left to its default must be written in the problem first)");
      }
      node = &(*node)[segment];
      pointer /= segment;
    } else if (node->is_array()) {
      if (!is_index(segment)) {
        throw InputError(pointer.to_string(), "key '" + key + "': '" + segment + "' is not an array index");
      }
      const std::size_t i = std::stoul(segment);
      if (i >= node->size()) {
        throw InputError(pointer.to_string(), "key '" + key + "': index " + segment + " is past the end (size " +
                                                  std::to_string(node->size()) + ")");
      }
      node = &(*node)[i];
      pointer /= i;
    } else {
      throw InputError(pointer.to_string(), "key '" + key + "': '" + segment + "' goes below a number");
    }
    if (dot == std::string::npos) break;
    begin = dot + 1;
  }
  if (!node->is_number() && !numeric_array(*node)) {
    throw InputError(pointer.to_string(), "key '" + key + "' is neither a number nor an array of numbers");
  }
  return pointer;
}

void set_key(json& doc, const std::string& key, double value) {
  json& v = doc[numeric_key(doc, key)];
  if (v.is_array()) {
    for (json& e : v) e = value;
  } else {
    v = value;
  }
}

void scale_key(json& doc, const std::string& key, double factor) {
  json& v = doc[numeric_key(doc, key)];
  if (v.is_array()) {
    for (json& e : v) e = e.get<double>() * factor;
  } else {
    v = v.get<double>() * factor;
  }
}

}  // namespace helisynth
