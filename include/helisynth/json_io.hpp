#pragma once
// Reading JSON files safely: regular files only, a size cap, no NUL bytes, no duplicate keys,
// bounded nesting. Every refusal is an InputError (exit 2) before anything recursive runs.
#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

namespace helisynth {

/// Default cap on an input file's size. The largest legitimate input, a certificate of an
/// n = 32 problem with its dual matrices, is about 3 MB.
inline constexpr std::uintmax_t kDefaultMaxInputBytes = std::uintmax_t{64} << 20;

/// Cap on nesting depth (a scalar is depth 0, [] and {} depth 1). Problem files nest at most
/// 4 levels and certificates 7; recursive code (schema validation, serialisation, copies)
/// runs only on documents within this cap.
inline constexpr int kMaxNestingDepth = 64;

struct ReadLimits {
  std::uintmax_t max_bytes = kDefaultMaxInputBytes;
};

/// Reads and parses a JSON file. InputError ("" path, reason naming the file) when it is not a
/// regular file, is larger than limits.max_bytes, or cannot be read; otherwise the errors of
/// parse_json_text.
nlohmann::json read_json_file(const std::string& path, const ReadLimits& limits = {});

/// Parses JSON text. InputError for malformed JSON (path "" and the byte offset), a NUL byte,
/// a number that overflows a double, a duplicate object key or nesting deeper than
/// kMaxNestingDepth (those three name the JSON pointer).
nlohmann::json parse_json_text(const std::string& text);

/// InputError naming the pointer of the first value nested deeper than `max_depth`. Iterative,
/// so it is safe on any document.
void require_nesting_depth(const nlohmann::json& doc, int max_depth);

}  // namespace helisynth
