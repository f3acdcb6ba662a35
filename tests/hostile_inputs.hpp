#pragma once
// Generator of hostile inputs for tests/test_hardening.cpp and the fuzz corpus: the files are
// made at test time (a 100000-deep nesting is 200 KB of brackets; none is committed).
#include <cstddef>
#include <string>

#include <nlohmann/json.hpp>

namespace helisynth::hostile {

/// `depth` nested arrays: "[[[...]]]".
inline std::string nested_arrays(std::size_t depth) {
  return std::string(depth, '[') + std::string(depth, ']');
}

/// `depth` nested objects {"a":{"a":...1}}.
inline std::string nested_objects(std::size_t depth) {
  std::string s;
  s.reserve(depth * 6 + 1);
  for (std::size_t i = 0; i < depth; ++i) s += "{\"a\":";
  s += "1";
  s += std::string(depth, '}');
  return s;
}

/// `doc` serialised with the value at `pointer` replaced by the raw text `raw` (which need not
/// be JSON that nlohmann would build without recursion).
inline std::string with_raw_value(nlohmann::json doc, const std::string& pointer,
                                  const std::string& raw) {
  doc[nlohmann::json::json_pointer(pointer)] = "@HOSTILE@";
  std::string text = doc.dump();
  text.replace(text.find("\"@HOSTILE@\""), 11, raw);
  return text;
}

/// An array of `n` empty objects: "[{},{},...]".
inline std::string array_of_empty_objects(std::size_t n) {
  std::string s = "[";
  s.reserve(3 * n + 2);
  for (std::size_t i = 0; i < n; ++i) s += i ? ",{}" : "{}";
  return s + "]";
}

/// The object at `pointer` of `doc` with `key` written twice: first `first`, then the
/// document's own value (which nlohmann would keep).
inline std::string with_duplicate_key(const nlohmann::json& doc, const std::string& pointer,
                                      const std::string& key, const std::string& first) {
  const std::string marker = "\"@DUP@\":0";
  nlohmann::json copy = doc;
  copy[nlohmann::json::json_pointer(pointer)]["@DUP@"] = 0;
  std::string text = copy.dump();
  text.replace(text.find(marker), marker.size(), "\"" + key + "\":" + first);
  return text;
}

}  // namespace helisynth::hostile
