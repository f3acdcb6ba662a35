// The schema check of problem files with readable messages (schema_messages.hpp).
#include "formats/schema_messages.hpp"

#include <algorithm>
#include <string>
#include <vector>

#include <valijson/validation_results.hpp>

#include "helisynth/json_io.hpp"
#include "helisynth/schemas_embedded.hpp"
#include "formats/json_schema.hpp"
#include "formats/json_text.hpp"

namespace helisynth::detail {
namespace {

using nlohmann::json;

// Edits (insertion, deletion, substitution, swap of two neighbours) that turn a into b.
std::size_t edit_distance(const std::string& a, const std::string& b) {
  const std::size_t n = a.size(), m = b.size();
  std::vector<std::vector<std::size_t>> d(n + 1, std::vector<std::size_t>(m + 1));
  for (std::size_t i = 0; i <= n; ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= m; ++j) d[0][j] = j;
  for (std::size_t i = 1; i <= n; ++i) {
    for (std::size_t j = 1; j <= m; ++j) {
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1)});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1]) d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  }
  return d[n][m];
}

// The allowed key nearest to a misspelled one: at most 2 edits, and fewer than half its length
// (so that "k" is not offered for "x"); the first of the nearest in schema order.
std::string nearest_key(const std::string& key, const json& props) {
  std::string best;
  std::size_t best_distance = 3;
  for (const auto& [name, unused] : props.items()) {
    const std::size_t d = edit_distance(key, name);
    if (d < best_distance && 2 * d < std::max(key.size(), name.size())) {
      best = name;
      best_distance = d;
    }
  }
  return best;
}

// Schema validation. valijson decides whether the document is valid and where the deepest error
// is; the reason is then written from the schema and the offending value, because valijson's own
// texts ("Value type not permitted by 'type' constraint.") do not say what was expected.

// The plain subschemas ($ref followed, oneOf/anyOf branches listed) that apply at one place.
void expand(const json& root, const json& schema, std::vector<const json*>& out, int depth = 0) {
  constexpr int kMaxRefDepth = 16;  // the schema is not recursive; this only stops a bad edit
  if (depth > kMaxRefDepth || !schema.is_object()) return;
  if (const auto ref = schema.find("$ref"); ref != schema.end() && ref->is_string()) {
    const std::string& target = ref->get_ref<const std::string&>();
    if (target.rfind("#/", 0) == 0) {
      const json::json_pointer pointer(target.substr(1));
      if (root.contains(pointer)) expand(root, root.at(pointer), out, depth + 1);
    }
    return;
  }
  for (const char* combinator : {"oneOf", "anyOf"}) {
    if (const auto branches = schema.find(combinator); branches != schema.end()) {
      for (const json& branch : *branches) expand(root, branch, out, depth + 1);
      return;
    }
  }
  out.push_back(&schema);
}

bool type_is(const std::string& type, const json& value) {
  if (type == "number") return value.is_number();
  if (type == "integer") return value.is_number_integer();
  if (type == "string") return value.is_string();
  if (type == "array") return value.is_array();
  if (type == "object") return value.is_object();
  if (type == "boolean") return value.is_boolean();
  if (type == "null") return value.is_null();
  return false;
}

bool accepts_type(const json& schema, const json& value) {
  const auto type = schema.find("type");
  if (type == schema.end()) return true;
  if (type->is_string()) return type_is(type->get_ref<const std::string&>(), value);
  for (const json& t : *type) {
    if (t.is_string() && type_is(t.get_ref<const std::string&>(), value)) return true;
  }
  return false;
}

std::string type_phrase(const json& schema) {
  const auto type = schema.find("type");
  if (type == schema.end() || !type->is_string()) return "a valid value";
  const std::string& t = type->get_ref<const std::string&>();
  if (t == "array" || t == "object" || t == "integer") return "an " + t;
  if (t == "null") return "null";
  return "a " + t;
}

// A place in the document located from valijson's context, token by token.
struct Location {
  std::string path;
  std::vector<std::string> tokens;    // unescaped object keys or decimal array indices
  std::vector<std::string> prefixes;  // prefixes[k]: the pointer of the first k tokens
  std::vector<const json*> nodes;     // nodes[k]: the value there; nullptr once off the document
  const json* value() const { return nodes.back(); }
};

// valijson's context is "<root>" followed by "[key]" or "[index]" per level; the brackets are
// stripped and the document itself says whether the token is a key or an index, so keys that
// contain brackets or digits are not misread.
Location locate(const json& doc, const std::vector<std::string>& context) {
  Location loc;
  loc.prefixes.push_back("");
  loc.nodes.push_back(&doc);
  for (std::size_t i = 1; i < context.size(); ++i) {
    const std::string& raw = context[i];
    const std::string token = raw.size() >= 2 && raw.front() == '[' && raw.back() == ']'
                                  ? raw.substr(1, raw.size() - 2)
                                  : raw;
    const json* here = loc.value();
    const json* next = nullptr;
    if (here != nullptr && here->is_object()) {
      const auto it = here->find(token);
      if (it != here->end()) next = &*it;
      loc.path = child(loc.path, token);
    } else if (here != nullptr && here->is_array()) {
      const std::size_t index = std::strtoul(token.c_str(), nullptr, 10);
      if (index < here->size()) next = &(*here)[index];
      loc.path = child(loc.path, index);
    } else {
      loc.path = child(loc.path, token);
    }
    loc.tokens.push_back(token);
    loc.prefixes.push_back(loc.path);
    loc.nodes.push_back(next);
  }
  return loc;
}

// The subschemas that apply at `tokens`, following at each level only the branches whose type
// admits the document's value there (the schema's oneOfs are discriminated by type).
std::vector<const json*> candidates_at(const json& root, const json& doc,
                                       const std::vector<std::string>& tokens) {
  std::vector<const json*> current;
  expand(root, root, current);
  const json* value = &doc;
  for (const std::string& token : tokens) {
    std::vector<const json*> next;
    const json* next_value = nullptr;
    if (value->is_object()) {
      const auto it = value->find(token);
      if (it == value->end()) return {};
      next_value = &*it;
      for (const json* c : current) {
        if (!accepts_type(*c, *value)) continue;
        const auto props = c->find("properties");
        if (props != c->end() && props->contains(token)) {
          expand(root, props->at(token), next);
        } else if (const auto extra = c->find("additionalProperties");
                   extra != c->end() && extra->is_object()) {
          expand(root, *extra, next);
        }
      }
    } else if (value->is_array()) {
      const std::size_t index = std::strtoul(token.c_str(), nullptr, 10);
      if (index >= value->size()) return {};
      next_value = &(*value)[index];
      for (const json* c : current) {
        if (!accepts_type(*c, *value)) continue;
        const auto items = c->find("items");
        if (items == c->end()) continue;
        if (items->is_object()) {
          expand(root, *items, next);
        } else if (items->is_array() && index < items->size()) {
          expand(root, (*items)[index], next);
        }
      }
    } else {
      return {};
    }
    current = std::move(next);
    value = next_value;
  }
  return current;
}

// For a place with several accepted forms (a oneOf), the list of them, from the branch titles.
std::string accepted_forms(const std::vector<const json*>& candidates) {
  std::string forms;
  for (std::size_t i = 0; i < candidates.size(); ++i) {
    const auto title = candidates[i]->find("title");
    if (i > 0) forms += ", or ";
    forms += title != candidates[i]->end() && title->is_string()
                 ? title->get_ref<const std::string&>()
                 : type_phrase(*candidates[i]);
  }
  return forms;
}

std::optional<Violation> bound_violation(const json& schema, const json& value,
                                         const std::string& path) {
  const double v = value.get<double>();
  struct Bound {
    const char* keyword;
    const char* relation;
    bool (*holds)(double, double);
  };
  static constexpr Bound kBounds[] = {
      {"exclusiveMinimum", ">", [](double x, double b) { return x > b; }},
      {"minimum", ">=", [](double x, double b) { return x >= b; }},
      {"exclusiveMaximum", "<", [](double x, double b) { return x < b; }},
      {"maximum", "<=", [](double x, double b) { return x <= b; }},
  };
  for (const Bound& bound : kBounds) {
    const auto it = schema.find(bound.keyword);
    if (it == schema.end() || !it->is_number()) continue;
    if (!bound.holds(v, it->get<double>())) {
      return Violation{path, std::string("must be ") + bound.relation + " " + it->dump() +
                                 ", got " + number_text(value)};
    }
  }
  return std::nullopt;
}

std::optional<Violation> length_violation(const json& schema, const json& value,
                                          const std::string& path) {
  const auto min_items = schema.find("minItems");
  const auto max_items = schema.find("maxItems");
  const bool has_min = min_items != schema.end() && min_items->is_number_unsigned();
  const bool has_max = max_items != schema.end() && max_items->is_number_unsigned();
  const std::size_t size = value.size();
  const std::size_t lo = has_min ? min_items->get<std::size_t>() : 0;
  const std::size_t hi = has_max ? max_items->get<std::size_t>() : size;
  if (size >= lo && size <= hi) return std::nullopt;
  const std::size_t bound = size < lo ? lo : hi;
  const char* qualifier = lo == hi ? "" : size < lo ? "at least " : "at most ";
  return Violation{path, "expected " + std::string(qualifier) + std::to_string(bound) +
                             (bound == 1 ? " entry" : " entries") + ", got " +
                             std::to_string(size)};
}

std::optional<Violation> object_violation(const json& schema, const json& value,
                                          const std::string& path) {
  if (const auto required = schema.find("required"); required != schema.end()) {
    for (const json& key : *required) {
      if (key.is_string() && !value.contains(key.get_ref<const std::string&>())) {
        // A misspelling of the missing key ("intertia") is named as what it is.
        const std::string missing = key.get<std::string>();
        const auto props = schema.find("properties");
        for (const auto& [given, unused] : value.items()) {
          if (props != schema.end() && !props->contains(given) && nearest_key(given, *props) == missing) {
            return Violation{child(path, given), "unknown key " + detail::quoted(given) + ": did you mean " +
                                                     detail::quoted(missing) + "? (it is required)"};
          }
        }
        return Violation{path, "missing required key " + quoted(missing)};
      }
    }
  }
  const auto extra = schema.find("additionalProperties");
  if (extra == schema.end() || *extra != false) return std::nullopt;
  const auto props = schema.find("properties");
  for (const auto& [key, member] : value.items()) {
    if (props != schema.end() && props->contains(key)) continue;
    std::string allowed, suggestion;
    if (props != schema.end()) {
      for (const auto& [name, unused] : props->items()) {
        allowed += (allowed.empty() ? "" : ", ") + name;
      }
      suggestion = nearest_key(key, *props);
    }
    return Violation{child(path, key), "unknown key " + quoted(key) +
                                           (suggestion.empty() ? "" : ": did you mean " + detail::quoted(suggestion) + "?") +
                                           (allowed.empty() ? "" : " (allowed: " + allowed + ")")};
  }
  return std::nullopt;
}

std::optional<Violation> length_violation_at(const std::vector<const json*>& candidates,
                                             const json& value, const std::string& path) {
  for (const json* c : candidates) {
    if (!accepts_type(*c, value)) continue;
    if (auto found = length_violation(*c, value, path)) return found;
  }
  return std::nullopt;
}

// Says what is wrong with `value` at `path`, from the subschemas that apply there; nullopt if
// none of the constraints this function knows is violated.
std::optional<Violation> explain(const std::vector<const json*>& candidates, const json& value,
                                 const std::string& path) {
  if (candidates.empty()) return std::nullopt;
  const bool several_forms = candidates.size() > 1;
  std::vector<const json*> matching;
  for (const json* c : candidates) {
    if (accepts_type(*c, value)) matching.push_back(c);
  }
  const std::string wrong_form =
      several_forms ? "expected " + accepted_forms(candidates) + "; got " + describe(value)
                    : "expected " + type_phrase(*candidates.front()) + ", got " + describe(value);
  if (matching.empty()) return Violation{path, wrong_form};
  for (const json* c : matching) {
    if (const auto allowed = c->find("enum"); allowed != c->end()) {
      bool listed = false;
      std::string options;
      for (const json& option : *allowed) {
        listed = listed || option == value;
        options += (options.empty() ? "" : ", ") + option.dump();
      }
      if (!listed) {
        if (several_forms) return Violation{path, wrong_form};
        return Violation{path, "expected one of " + options + "; got " + describe(value)};
      }
    }
    std::optional<Violation> found;
    if (value.is_number()) {
      found = bound_violation(*c, value, path);
    } else if (value.is_array()) {
      found = length_violation(*c, value, path);
    } else if (value.is_object()) {
      found = object_violation(*c, value, path);
    }
    if (found) return found;
  }
  return std::nullopt;
}

// valijson's texts end with a full stop and start with a capital; ours are clauses after "path: ".
std::string as_clause(std::string text) {
  while (!text.empty() && (text.back() == '.' || text.back() == ' ')) text.pop_back();
  if (!text.empty() && text.front() >= 'A' && text.front() <= 'Z') {
    text.front() = static_cast<char>(text.front() - 'A' + 'a');
  }
  return text.empty() ? "does not match the schema" : text;
}

}  // namespace

std::optional<Violation> schema_violation(const json& doc) {
  // valijson and the walker below recurse over the document.
  require_nesting_depth(doc, kMaxNestingDepth);
  valijson::ValidationResults results;
  if (detail::validate_against_schema(schemas::kProblem, doc, results)) return std::nullopt;

  // The deepest error is the most specific: the ones above it only say "an item failed".
  std::optional<Location> deepest;
  std::string description;
  for (const valijson::ValidationResults::Error& error : results) {
    Location loc = locate(doc, error.context);
    if (!deepest || loc.tokens.size() > deepest->tokens.size()) {
      deepest = std::move(loc);
      description = error.description;
    }
  }
  if (!deepest) return Violation{"", "does not match the problem schema"};
  if (deepest->value() == nullptr) return Violation{deepest->path, as_clause(description)};
  // The messages are written from the schema itself (what an alternative expects).
  const json schema_doc = json::parse(schemas::kProblem);

  // The wrong length of an enclosing array comes first: valijson also checks the entries past
  // maxItems, and an error inside one of those is deeper but not the real defect.
  for (std::size_t depth = 0; depth < deepest->tokens.size(); ++depth) {
    const json& ancestor = *deepest->nodes[depth];
    if (!ancestor.is_array()) continue;
    const std::vector<std::string> tokens(
        deepest->tokens.begin(), deepest->tokens.begin() + static_cast<std::ptrdiff_t>(depth));
    if (auto found = length_violation_at(candidates_at(schema_doc, doc, tokens), ancestor,
                                         deepest->prefixes[depth])) {
      return found;
    }
  }
  if (auto found = explain(candidates_at(schema_doc, doc, deepest->tokens), *deepest->value(),
                           deepest->path)) {
    return found;
  }
  return Violation{deepest->path, as_clause(description)};
}

}  // namespace helisynth::detail
