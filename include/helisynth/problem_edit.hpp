#pragma once
// Dotted keys into a problem document, for the batch studies (sweep, frontier, tune):
// `controller.k1`, `lmi.lipschitz.rates` (the whole array), `lmi.lipschitz.rates.1` (one
// element), `airframe.inertia.0`, `lmi.epsilon.2.max`. A segment below an array is a canonical
// index (0, 1, ..., no leading zero); below an object, a field name. The edited document is
// validated again by problem_from_json before it is used.
#include <string>

#include <nlohmann/json.hpp>

namespace helisynth {

/// What a key may name.
enum class KeyValue {
  // A number, or a non-empty array of numbers (set and scale act on every element). The field
  // must be in the document (scaling needs its value).
  Number,
  // Also strings and booleans (enum fields such as controller.law) and arrays of them, and a
  // scalar field the problem schema allows but the document leaves at its default (lmi.radius,
  // scenario.reference.1.phase), which set_key creates.
  Scalar,
};

/// The JSON pointer of `key` in `doc` (e.g. "/lmi/lipschitz/rates/1"). InputError at the
/// deepest pointer that exists, its reason naming the key, when `key` is empty or has an
/// empty segment, leads nowhere in the document (or, for Scalar, nowhere the schema allows a
/// scalar), goes past the end of an array or below a value, or names an object or an array
/// of anything but what `what` allows.
nlohmann::json::json_pointer resolve_key(const nlohmann::json& doc, const std::string& key, KeyValue what);

/// resolve_key(doc, key, KeyValue::Number).
nlohmann::json::json_pointer numeric_key(const nlohmann::json& doc, const std::string& key);

/// Sets the value at `pointer` (from resolve_key on a document of the same shape) to `value`:
/// every element of an array, or a field the document did not have yet.
void set_at(nlohmann::json& doc, const nlohmann::json::json_pointer& pointer, const nlohmann::json& value);

/// set_at(doc, resolve_key(doc, key, what), value).
void set_key(nlohmann::json& doc, const std::string& key, const nlohmann::json& value,
             KeyValue what = KeyValue::Number);

/// Multiplies the number at `key` by `factor`; an array element by element.
void scale_key(nlohmann::json& doc, const std::string& key, double factor);

}  // namespace helisynth
