#pragma once
// Internal: the problem file's schema check with messages written from the schema itself.
// valijson decides whether the document is valid and where the deepest error is; the reason is
// written from the subschemas that apply there and the offending value.
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

namespace helisynth::detail {

struct Violation {
  std::string path;    // JSON pointer of the offending value
  std::string reason;  // one line: what was expected, what was found
};

/// The first schema violation of `doc` against schemas/problem.schema.json, or nullopt.
std::optional<Violation> schema_violation(const nlohmann::json& doc);

}  // namespace helisynth::detail
