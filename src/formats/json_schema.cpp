#include "formats/json_schema.hpp"

#include <valijson/adapters/nlohmann_json_adapter.hpp>
#include <valijson/schema.hpp>
#include <valijson/schema_parser.hpp>
#include <valijson/validator.hpp>

#include "helisynth/error.hpp"

namespace helisynth::detail {

bool validate_against_schema(const char* schema_text, const nlohmann::json& doc, valijson::ValidationResults& results) {
  // Parsed per call rather than cached in a static: validation is not a hot path, and it keeps
  // the library free of global state.
  const nlohmann::json schema_doc = nlohmann::json::parse(schema_text);
  valijson::Schema schema;
  valijson::SchemaParser parser(valijson::SchemaParser::kDraft7);
  const valijson::adapters::NlohmannJsonAdapter schema_adapter(schema_doc);
  parser.populateSchema(schema_adapter, schema);
  valijson::Validator validator(valijson::Validator::kStrongTypes);
  const valijson::adapters::NlohmannJsonAdapter target(doc);
  return validator.validate(schema, target, &results);
}

nlohmann::json::json_pointer pointer_of(const std::vector<std::string>& context) {
  nlohmann::json::json_pointer pointer;
  for (std::size_t i = 1; i < context.size(); ++i) {
    const std::string& token = context[i];
    const bool bracketed = token.size() >= 2 && token.front() == '[' && token.back() == ']';
    pointer.push_back(bracketed ? token.substr(1, token.size() - 2) : token);
  }
  return pointer;
}

void require_schema(const char* schema_text, const nlohmann::json& doc, const std::string& schema_file) {
  valijson::ValidationResults results;
  if (validate_against_schema(schema_text, doc, results)) return;

  // The first of the deepest errors: the levels above it only say that a member failed.
  const valijson::ValidationResults::Error* deepest = nullptr;
  for (const valijson::ValidationResults::Error& error : results) {
    if (deepest == nullptr || error.context.size() > deepest->context.size()) deepest = &error;
  }
  nlohmann::json::json_pointer pointer;
  std::string reason = "does not match the schema";
  if (deepest != nullptr) {
    pointer = pointer_of(deepest->context);
    reason = deepest->description;
  }
  // valijson's texts are sentences ("Value type not permitted by 'type' constraint."); ours are
  // clauses after "path: ", with the offending value where it helps.
  while (!reason.empty() && (reason.back() == '.' || reason.back() == ' ')) reason.pop_back();
  if (!reason.empty() && reason.front() >= 'A' && reason.front() <= 'Z') {
    reason.front() = static_cast<char>(reason.front() - 'A' + 'a');
  }
  if (doc.contains(pointer)) {
    const nlohmann::json& value = doc.at(pointer);
    if (value.is_primitive()) {
      std::string shown = value.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
      if (shown.size() > 40) shown = shown.substr(0, 36) + " ...";
      reason += ", got " + std::string(value.type_name()) + " " + shown;
    } else if (reason.find("type") != std::string::npos) {
      reason += ", got " + std::string(value.type_name());
    }
  }
  throw InputError(pointer.to_string(), reason + " (" + schema_file + ")");
}

}  // namespace helisynth::detail
