#pragma once
// Internal: validation against a JSON Schema compiled into the binary, shared by the problem
// loader and the certificate reader.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <valijson/validation_results.hpp>

namespace helisynth::detail {

/// Validates `doc` against the draft-07 schema `schema_text` with strong types. Returns true
/// when valid; otherwise `results` holds valijson's errors, each with its context path.
bool validate_against_schema(const char* schema_text, const nlohmann::json& doc, valijson::ValidationResults& results);

/// The JSON pointer of a valijson context ("<root>", then "[key]" or "[index]" per level).
nlohmann::json::json_pointer pointer_of(const std::vector<std::string>& context);

/// Validates and, if `doc` does not match, throws InputError at the deepest error's pointer with
/// valijson's description as a clause, the offending value, and "(schema_file)".
void require_schema(const char* schema_text, const nlohmann::json& doc, const std::string& schema_file);

}  // namespace helisynth::detail
