// Problem files: parse, validate against schemas/problem.schema.json, check what a schema cannot
// express, convert to Problem (MODEL.md sections 1-6).
//
// Every rejection is an InputError whose path is a JSON pointer into the document and whose
// reason is one line that names what was expected and what was found.
#include "helisynth/problem.hpp"

#include <cerrno>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <valijson/validation_results.hpp>
#include <vector>

#include "helisynth/error.hpp"
#include "helisynth/json.hpp"
#include "helisynth/lipschitz.hpp"
#include "json_schema.hpp"
#include "helisynth/schemas_embedded.hpp"
#include "helisynth/sha256.hpp"
#include "format.hpp"

namespace helisynth {
namespace {

using nlohmann::json;

constexpr int kHelicopterChannels = 4;
// Same bound as lmi.channels' "maximum" in the schema. The barrier solver's Newton step is dense
// over the ~5 n^2 decision variables of (31); at n = 32 that Hessian is already 4129^2 doubles.
constexpr std::int64_t kMaxChannels = 32;
// A longer simulation is almost certainly a typo in horizon or step, and would look like a hang.
constexpr double kMaxSimulationSteps = 1e8;
constexpr double kHalfPi = 1.57079632679489661923;

// ---------------------------------------------------------------------------------------------
// JSON pointers (RFC 6901) and one-line descriptions of values.

std::string child(const std::string& path, const std::string& key) {
  std::string out = path + "/";
  for (const char c : key) {
    if (c == '~') {
      out += "~0";
    } else if (c == '/') {
      out += "~1";
    } else {
      out += c;
    }
  }
  return out;
}

std::string child(const std::string& path, std::size_t index) {
  return path + "/" + std::to_string(index);
}

// Quoted and cut to a readable length; invalid UTF-8 is replaced rather than thrown on, since
// this text only ever goes into an error message.
std::string quoted(const std::string& text) {
  constexpr std::size_t kMaxShown = 40;
  const bool cut = text.size() > kMaxShown;
  const json shown = cut ? text.substr(0, kMaxShown) : text;
  return shown.dump(-1, ' ', false, json::error_handler_t::replace) + (cut ? "..." : "");
}

// nlohmann prints non-finite doubles as null, which would hide what was wrong.
std::string number_text(const json& value) {
  const double d = value.get<double>();
  if (std::isnan(d)) return "NaN";
  if (std::isinf(d)) return d > 0 ? "inf" : "-inf";
  return value.dump();
}

// For values held as doubles: the round-trip form, without the ".0" that would suggest the user
// wrote a float where they may have written an integer.
std::string number_text(double d) {
  std::string text = number_text(json(d));
  if (text.size() > 2 && text.compare(text.size() - 2, 2, ".0") == 0) text.resize(text.size() - 2);
  return text;
}

// For derived quantities, where the last digits carry no information.
std::string approx_text(double d) { return detail::num6(d); }

std::string describe(const json& value) {
  switch (value.type()) {
    case json::value_t::null:
      return "null";
    case json::value_t::boolean:
      return value.get<bool>() ? "true" : "false";
    case json::value_t::number_integer:
    case json::value_t::number_unsigned:
    case json::value_t::number_float:
      return "number " + number_text(value);
    case json::value_t::string:
      return "string " + quoted(value.get_ref<const std::string&>());
    case json::value_t::array:
      return "an array of " + std::to_string(value.size()) +
             (value.size() == 1 ? " entry" : " entries");
    case json::value_t::object:
      return "an object";
    case json::value_t::binary:
      return "binary data";
    case json::value_t::discarded:
      break;
  }
  return "a discarded value";
}

struct Violation {
  std::string path;
  std::string reason;
};

// ---------------------------------------------------------------------------------------------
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
        return Violation{path, "missing required key " + quoted(key.get<std::string>())};
      }
    }
  }
  const auto extra = schema.find("additionalProperties");
  if (extra == schema.end() || *extra != false) return std::nullopt;
  const auto props = schema.find("properties");
  for (const auto& [key, member] : value.items()) {
    if (props != schema.end() && props->contains(key)) continue;
    std::string allowed;
    if (props != schema.end()) {
      for (const auto& [name, unused] : props->items()) {
        allowed += (allowed.empty() ? "" : ", ") + name;
      }
    }
    return Violation{child(path, key), "unknown key " + quoted(key) +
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

// ---------------------------------------------------------------------------------------------
// Conversion. The schema has already checked keys, types and simple ranges; the readers below
// re-check the types they rely on (so that no nlohmann type_error can escape whatever the schema
// says) and add what a schema cannot say: finiteness and relations between values.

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

using NumberReader = double (*)(const json&, const std::string&);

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

template <int N>
Eigen::Matrix<double, N, 1> vector_of(const json& value, const std::string& path,
                                      NumberReader read) {
  const json& array = array_of(value, N, path);
  Eigen::Matrix<double, N, 1> out;
  for (int i = 0; i < N; ++i) out(i) = read(array[i], child(path, i));
  return out;
}

std::string string_member(const json& object, const char* key, const std::string& path) {
  const json* value = member(object, key);
  if (value == nullptr) return {};
  const std::string at = child(path, key);
  if (!value->is_string()) throw InputError(at, "expected a string, got " + describe(*value));
  // The certificate embeds the document and hashes its serialisation, which needs valid UTF-8.
  try {
    (void)value->dump();
  } catch (const json::type_error&) {
    throw InputError(at, "is not valid UTF-8");
  }
  return value->get<std::string>();
}

// An enum-valued string, looked up in the enum's name table (helisynth/json.hpp).
template <typename E>
E choice(const json& value, const std::string& path) {
  if (value.is_string()) {
    if (const std::optional<E> e = enum_from_name<E>(value.get_ref<const std::string&>())) return *e;
  }
  throw InputError(path, "expected one of " + enum_name_list<E>() + "; got " + describe(value));
}

Airframe read_airframe(const json& value, const std::string& path) {
  const json& object = object_at(value, path);
  Airframe airframe;
  airframe.mass = positive_number(required_member(object, "mass", path), child(path, "mass"));
  airframe.gravity = optional_number(object, "gravity", path, airframe.gravity, positive_number);
  airframe.inertia = vector_of<3>(required_member(object, "inertia", path), child(path, "inertia"),
                                  positive_number);
  return airframe;
}

EpsilonSpec read_interval(const json& value, const std::string& path) {
  const json& object = object_at(value, path);
  EpsilonSpec spec;
  spec.free = true;
  spec.min = positive_number(required_member(object, "min", path), child(path, "min"));
  spec.max = positive_number(required_member(object, "max", path), child(path, "max"));
  if (spec.min > spec.max) {
    throw InputError(child(path, "min"), "min " + number_text(object.at("min")) + " > max " +
                                             number_text(object.at("max")));
  }
  // A box of one point is that number: as a free variable it would have no interior.
  if (spec.min == spec.max) spec = EpsilonSpec{false, spec.min, 0.0, 0.0};
  return spec;
}

std::array<EpsilonSpec, 6> read_epsilon(const json& value, const std::string& path) {
  std::array<EpsilonSpec, 6> eps{};
  if (value.is_object()) {
    eps.fill(read_interval(value, path));
    return eps;
  }
  if (!value.is_array()) {
    throw InputError(path,
                     "expected six numbers, a list of six number or {min, max} entries, or "
                     "one {min, max} object; got " +
                         describe(value));
  }
  const json& array = array_of(value, 6, path);
  for (std::size_t i = 0; i < 6; ++i) {
    const std::string at = child(path, i);
    if (array[i].is_object()) {
      eps[i] = read_interval(array[i], at);
    } else {
      eps[i].value = positive_number(array[i], at);
    }
  }
  return eps;
}

int read_channels(const json& value, const std::string& path) {
  if (!value.is_number_integer()) {
    throw InputError(path, "expected an integer, got " + describe(value));
  }
  // Positive literals parse as unsigned, negative ones as signed; compare each in its own type.
  const bool in_range =
      value.is_number_unsigned()
          ? value.get<std::uint64_t>() >= 1 &&
                value.get<std::uint64_t>() <= static_cast<std::uint64_t>(kMaxChannels)
          : value.get<std::int64_t>() >= 1 && value.get<std::int64_t>() <= kMaxChannels;
  if (!in_range) {
    throw InputError(
        path, "must be between 1 and " + std::to_string(kMaxChannels) + ", got " + value.dump());
  }
  return static_cast<int>(value.get<std::int64_t>());
}

// The Lipschitz-type data: either M1 and M2 as numbers >= 0, or lmi.lipschitz.rates, a body-rate
// box from which M1 = 0 and M2 follow (MODEL.md 4a). Exactly one of the two forms.
void read_lipschitz_data(const json& object, const std::string& path, const Airframe& airframe,
                         LmiParams& lmi) {
  const json* M1 = member(object, "M1");
  const json* M2 = member(object, "M2");
  const json* lipschitz = member(object, "lipschitz");
  if (lipschitz != nullptr) {
    const std::string at = child(path, "lipschitz");
    if (M1 != nullptr || M2 != nullptr) {
      throw InputError(child(path, M1 != nullptr ? "M1" : "M2"),
                       "give either M1 and M2 or lipschitz (which derives them), not both");
    }
    const json& box = object_at(*lipschitz, at);
    lmi.rate_box = vector_of<3>(required_member(box, "rates", at), child(at, "rates"),
                                positive_number);
    if (lmi.channels != 4) {
      throw InputError(at, "the rate box is the helicopter's (p, q, r): it needs lmi.channels = 4, got " +
                               std::to_string(lmi.channels));
    }
    lmi.M1 = 0.0;
    lmi.M2 = lipschitz_M2(airframe, *lmi.rate_box).M2;
    return;
  }
  if (M1 == nullptr && M2 == nullptr) {
    throw InputError(path, "missing the Lipschitz-type data: give M1 and M2, or lipschitz {rates}");
  }
  if (M1 == nullptr || M2 == nullptr) {
    throw InputError(path, std::string("missing required key ") + quoted(M1 == nullptr ? "M1" : "M2") +
                               " (M1 and M2 go together)");
  }
  lmi.M1 = nonnegative_number(*M1, child(path, "M1"));
  lmi.M2 = nonnegative_number(*M2, child(path, "M2"));
}

LmiParams read_lmi(const json& value, const std::string& path, const Airframe& airframe) {
  const json& object = object_at(value, path);
  LmiParams lmi;
  if (const json* eps = member(object, "epsilon"))
    lmi.epsilon = read_epsilon(*eps, child(path, "epsilon"));
  if (const json* objective = member(object, "objective")) {
    lmi.objective = choice<Objective>(*objective, child(path, "objective"));
  }
  lmi.radius = optional_number(object, "radius", path, lmi.radius, positive_number);
  lmi.margin = optional_number(object, "margin", path, lmi.margin, nonnegative_number);
  if (const json* channels = member(object, "channels")) {
    lmi.channels = read_channels(*channels, child(path, "channels"));
  }
  if (const json* layout = member(object, "layout")) {
    lmi.layout = choice<LmiLayout>(*layout, child(path, "layout"));
  }
  read_lipschitz_data(object, path, airframe, lmi);
  return lmi;
}

ControllerParams read_controller(const json& value, const std::string& path) {
  const json& object = object_at(value, path);
  ControllerParams controller;
  if (const json* law = member(object, "law")) {
    controller.law = choice<Law>(*law, child(path, "law"));
  }
  controller.k1 = positive_number(required_member(object, "k1", path), child(path, "k1"));
  controller.k2 = positive_number(required_member(object, "k2", path), child(path, "k2"));
  controller.kb1 =
      vector_of<4>(required_member(object, "kb1", path), child(path, "kb1"), positive_number);
  controller.kb2 =
      vector_of<4>(required_member(object, "kb2", path), child(path, "kb2"), positive_number);
  return controller;
}

ReferenceChannel read_reference_channel(const json& value, const std::string& path) {
  const json& object = object_at(value, path);
  ReferenceChannel channel;
  channel.offset = optional_number(object, "offset", path, 0.0, finite_number);
  channel.amplitude = optional_number(object, "amplitude", path, 0.0, finite_number);
  channel.frequency = optional_number(object, "frequency", path, 0.0, finite_number);
  channel.phase = optional_number(object, "phase", path, 0.0, finite_number);
  return channel;
}

// MODEL.md section 1: H(Omega) needs |theta| < pi/2, and the thrust must be able to act upward,
// cos(phi) cos(theta) > 0.
void check_plant_domain(const Eigen::Matrix<double, 8, 1>& x, const std::string& path) {
  const double phi = x(1);
  const double theta = x(2);
  if (!(std::abs(theta) < kHalfPi)) {
    throw InputError(child(path, 2), "theta = " + number_text(theta) +
                                         " is outside the plant domain |theta| < pi/2");
  }
  const double tilt = std::cos(phi) * std::cos(theta);
  if (!(tilt > 0)) {
    throw InputError(child(path, 1), "cos(phi) cos(theta) = " + approx_text(tilt) +
                                         " <= 0 with phi = " + number_text(phi) +
                                         ": outside the plant domain (thrust cannot act upward)");
  }
}

Scenario read_scenario(const json& value, const std::string& path) {
  const json& object = object_at(value, path);
  Scenario scenario;
  if (const json* reference = member(object, "reference")) {
    const std::string at = child(path, "reference");
    const json& array = array_of(*reference, 4, at);
    for (std::size_t i = 0; i < 4; ++i) {
      scenario.reference[i] = read_reference_channel(array[i], child(at, i));
    }
  }
  const std::string state_path = child(path, "initial_state");
  scenario.initial_state =
      vector_of<8>(required_member(object, "initial_state", path), state_path, finite_number);
  check_plant_domain(scenario.initial_state, state_path);

  if (const json* init = member(object, "observer_init")) {
    const std::string at = child(path, "observer_init");
    if (init->is_object()) {
      scenario.observer_init = ObserverInit::Explicit;
      scenario.x1hat0 =
          vector_of<4>(required_member(*init, "x1hat", at), child(at, "x1hat"), finite_number);
      scenario.x2hat0 =
          vector_of<4>(required_member(*init, "x2hat", at), child(at, "x2hat"), finite_number);
    } else {
      scenario.observer_init = choice<ObserverInit>(*init, at);
    }
  }

  const json* horizon = member(object, "horizon");
  const json* step = member(object, "step");
  scenario.horizon = optional_number(object, "horizon", path, scenario.horizon, positive_number);
  scenario.step = optional_number(object, "step", path, scenario.step, positive_number);
  // Blame the value the user wrote: the step if given, else the horizon.
  const std::string blamed =
      step != nullptr || horizon == nullptr ? child(path, "step") : child(path, "horizon");
  const std::string defaulted = step == nullptr ? " (default)" : "";
  if (scenario.step > scenario.horizon) {
    throw InputError(blamed, "step " + number_text(scenario.step) + defaulted + " > horizon " +
                                 number_text(scenario.horizon));
  }
  const double steps = scenario.horizon / scenario.step;
  if (steps > kMaxSimulationSteps) {
    throw InputError(blamed, "horizon / step = " + approx_text(steps) + " steps" + defaulted +
                                 ", more than the limit of 1e8");
  }
  return scenario;
}

Eigen::MatrixXd read_square_matrix(const json& value, int n, const std::string& path) {
  const std::string why = " (lmi.channels = " + std::to_string(n) + ")";
  if (!value.is_array()) {
    throw InputError(path, "expected an array of rows, got " + describe(value));
  }
  if (value.size() != static_cast<std::size_t>(n)) {
    throw InputError(path, "expected " + std::to_string(n) + " rows" + why + ", got " +
                               std::to_string(value.size()));
  }
  Eigen::MatrixXd out(n, n);
  for (int i = 0; i < n; ++i) {
    const std::string row_path = child(path, i);
    const json& row = value[i];
    if (!row.is_array()) throw InputError(row_path, "expected a row, got " + describe(row));
    if (row.size() != static_cast<std::size_t>(n)) {
      throw InputError(row_path, "expected " + std::to_string(n) + " entries" + why + ", got " +
                                     std::to_string(row.size()));
    }
    for (int j = 0; j < n; ++j) out(i, j) = finite_number(row[j], child(row_path, j));
  }
  return out;
}

Gains read_gains(const json& value, int n, const std::string& path) {
  const json& object = object_at(value, path);
  Gains gains;
  gains.L1 = read_square_matrix(required_member(object, "L1", path), n, child(path, "L1"));
  gains.L2 = read_square_matrix(required_member(object, "L2", path), n, child(path, "L2"));
  return gains;
}

}  // namespace

// ---------------------------------------------------------------------------------------------

Problem problem_from_json(const nlohmann::json& doc) {
  // The schema check comes first: it bounds the depth of everything read (and copied) below, so
  // arbitrarily nested input cannot exhaust the stack.
  if (const auto violation = schema_violation(doc)) {
    throw InputError(violation->path, violation->reason);
  }
  const std::string root;
  Problem problem;
  problem.name = string_member(doc, "name", root);
  problem.description = string_member(doc, "description", root);
  problem.airframe = read_airframe(required_member(doc, "airframe", root), "/airframe");
  problem.lmi = read_lmi(required_member(doc, "lmi", root), "/lmi", problem.airframe);
  if (const json* controller = member(doc, "controller")) {
    problem.controller = read_controller(*controller, "/controller");
  }
  if (const json* scenario = member(doc, "scenario")) {
    problem.scenario = read_scenario(*scenario, "/scenario");
  }

  const int n = problem.lmi.channels;
  if (n != kHelicopterChannels && (problem.controller || problem.scenario)) {
    throw InputError("/lmi/channels", "must be 4 (the helicopter's channels) when a controller "
                                      "or scenario is present, got " + std::to_string(n));
  }
  if (problem.scenario && !problem.controller) {
    throw InputError("/scenario", "needs a controller section (it simulates the closed loop)");
  }
  if (const json* gains = member(doc, "gains")) problem.gains = read_gains(*gains, n, "/gains");

  problem.document = doc;
  return problem;
}

Problem load_problem_file(const std::string& path, const ReadLimits& limits) {
  return problem_from_json(read_json_file(path, limits));
}

// nlohmann's json stores objects in a std::map, so dump() without indent writes keys in sorted
// (bytewise) order with no whitespace, and doubles in the shortest form that round-trips. Integer
// and floating-point literals stay distinct (8 and 8.0 hash differently): the digest identifies
// the document as written, up to key order and whitespace.
std::string canonical_serialisation(const nlohmann::json& doc) {
  try {
    return doc.dump();
  } catch (const json::type_error&) {
    throw InputError("", "the document contains a string that is not valid UTF-8");
  }
}

std::string problem_digest(const nlohmann::json& doc) {
  return sha256_hex(canonical_serialisation(doc));
}

const char* to_string(Objective objective) { return enum_name(objective); }

const char* to_string(Law law) { return enum_name(law); }

}  // namespace helisynth
