// Dotted keys into a problem document (problem_edit.hpp).
#include "helisynth/problem_edit.hpp"

#include <algorithm>
#include <cstddef>
#include <string>
#include <vector>

#include "helisynth/error.hpp"
#include "helisynth/schemas_embedded.hpp"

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

bool is_scalar(const json& v) { return v.is_number() || v.is_string() || v.is_boolean(); }

bool allowed_leaf(const json& v, KeyValue what) { return what == KeyValue::Number ? v.is_number() : is_scalar(v); }

std::string field_list(const json& object) {
  std::string names;
  for (auto it = object.begin(); it != object.end(); ++it) names += (names.empty() ? "" : ", ") + it.key();
  return names.empty() ? "(none)" : names;
}

std::string where(const json::json_pointer& p) { return p.empty() ? "the document" : p.to_string(); }

// The plain subschemas at one place of the problem schema ($ref followed; of a oneOf/anyOf,
// the branches whose type admits `value`, the document's value there).
void expand_schema(const json& root, const json& schema, const json* value, std::vector<const json*>& out,
                   int depth = 0) {
  if (depth > 16 || !schema.is_object()) return;
  if (const auto ref = schema.find("$ref"); ref != schema.end() && ref->is_string()) {
    const std::string& target = ref->get_ref<const std::string&>();
    if (target.rfind("#/", 0) != 0) return;
    const json::json_pointer pointer(target.substr(1));
    if (root.contains(pointer)) expand_schema(root, root.at(pointer), value, out, depth + 1);
    return;
  }
  for (const char* combinator : {"oneOf", "anyOf"}) {
    if (const auto branches = schema.find(combinator); branches != schema.end()) {
      for (const json& branch : *branches) expand_schema(root, branch, value, out, depth + 1);
      return;
    }
  }
  if (value != nullptr) {
    const auto type = schema.find("type");
    if (type != schema.end() && type->is_string()) {
      const std::string& t = type->get_ref<const std::string&>();
      if ((t == "object") != value->is_object() || (t == "array") != value->is_array()) return;
    }
  }
  out.push_back(&schema);
}

// Whether the problem schema lets the object at `segments[0..depth)` have the scalar field
// `segments[depth]`: the walk follows the document's values, so a oneOf is resolved by the
// form the document uses.
bool schema_allows_scalar_field(const json& doc, const std::vector<std::string>& segments, std::size_t depth) {
  const json root = json::parse(schemas::kProblem);
  std::vector<const json*> here;
  const json* value = &doc;
  expand_schema(root, root, value, here);
  for (std::size_t i = 0; i <= depth; ++i) {
    const std::string& segment = segments[i];
    const json* next_value = nullptr;
    if (i < depth) next_value = value->is_object() ? &value->at(segment) : &value->at(std::stoul(segment));
    std::vector<const json*> next;
    for (const json* s : here) {
      if (const auto props = s->find("properties"); props != s->end() && props->contains(segment)) {
        expand_schema(root, props->at(segment), next_value, next);
      } else if (const auto items = s->find("items"); items != s->end() && value->is_array()) {
        expand_schema(root, *items, next_value, next);
      }
    }
    here = std::move(next);
    if (i < depth) value = next_value;
  }
  return std::any_of(here.begin(), here.end(), [](const json* s) {
    const auto type = s->find("type");
    if (type == s->end() || !type->is_string()) return false;
    const std::string& t = type->get_ref<const std::string&>();
    return t == "number" || t == "integer" || t == "string" || t == "boolean";
  });
}

std::vector<std::string> segments_of(const std::string& key) {
  if (key.empty()) throw InputError("", "empty key (expected a dotted path such as controller.k1)");
  std::vector<std::string> segments;
  std::size_t begin = 0;
  for (;;) {
    const std::size_t dot = key.find('.', begin);
    segments.push_back(key.substr(begin, dot == std::string::npos ? std::string::npos : dot - begin));
    if (segments.back().empty()) throw InputError("", "key '" + key + "' has an empty segment");
    if (dot == std::string::npos) return segments;
    begin = dot + 1;
  }
}

}  // namespace

json::json_pointer resolve_key(const json& doc, const std::string& key, KeyValue what) {
  const std::vector<std::string> segments = segments_of(key);
  json::json_pointer pointer;
  const json* node = &doc;
  for (std::size_t i = 0; i < segments.size(); ++i) {
    const std::string& segment = segments[i];
    const bool last = i + 1 == segments.size();
    if (node->is_object()) {
      const auto it = node->find(segment);
      if (it != node->end()) {
        node = &*it;
        pointer /= segment;
        continue;
      }
      const bool allowed = last && schema_allows_scalar_field(doc, segments, i);
      if (allowed && what == KeyValue::Scalar) return pointer / segment;
      throw InputError(pointer.to_string(),
                       "key '" + key + "': " + where(pointer) + " has no field '" + segment + "' (fields: " +
                           field_list(*node) + ")" +
                           (allowed ? "; a field left to its default must be written in the problem first" : ""));
    }
    if (node->is_array()) {
      if (!is_index(segment)) {
        throw InputError(pointer.to_string(), "key '" + key + "': '" + segment + "' is not an index of the array " +
                                                  where(pointer) + " (0, 1, ...)");
      }
      const std::size_t index = std::stoul(segment);
      if (index >= node->size()) {
        throw InputError(pointer.to_string(), "key '" + key + "': index " + segment + " is past the end of " +
                                                  where(pointer) + " (" + std::to_string(node->size()) +
                                                  " elements)");
      }
      node = &(*node)[index];
      pointer /= index;
      continue;
    }
    throw InputError(pointer.to_string(),
                     "key '" + key + "': " + where(pointer) + " is a single value, it has no '" + segment + "'");
  }
  const char* wanted = what == KeyValue::Number ? "a number or an array of numbers" : "a value or an array of values";
  if (node->is_object()) {
    throw InputError(pointer.to_string(), "key '" + key + "' names an object, not " + std::string(wanted) +
                                              "; name one of its fields (" + field_list(*node) + ")");
  }
  if (node->is_array()) {
    if (node->empty() || !std::all_of(node->begin(), node->end(), [&](const json& e) { return allowed_leaf(e, what); })) {
      throw InputError(pointer.to_string(), "key '" + key + "' names an array that is not " + std::string(wanted) +
                                                "; name one element (" + key + ".0, ...)");
    }
  } else if (!allowed_leaf(*node, what)) {
    throw InputError(pointer.to_string(), "key '" + key + "' is not " + std::string(wanted));
  }
  return pointer;
}

json::json_pointer numeric_key(const json& doc, const std::string& key) {
  return resolve_key(doc, key, KeyValue::Number);
}

void set_at(json& doc, const json::json_pointer& pointer, const json& value) {
  json& v = doc[pointer];
  if (v.is_array()) {
    for (json& e : v) e = value;
  } else {
    v = value;
  }
}

void set_key(json& doc, const std::string& key, const json& value, KeyValue what) {
  set_at(doc, resolve_key(doc, key, what), value);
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
