#pragma once
// Dotted keys into a problem document, for the batch studies (frontier, tune): `controller.k1`,
// `lmi.lipschitz.rates` (the whole array), `lmi.lipschitz.rates.1` (one element),
// `airframe.inertia.0`. A numeric segment indexes an array. The edited document is validated
// again by problem_from_json before it is used.
#include <string>

#include <nlohmann/json.hpp>

namespace helisynth {

/// The JSON pointer of `key` in `doc` (e.g. "/lmi/lipschitz/rates/1"). InputError naming the
/// deepest pointer that exists when `key` is empty, malformed or not in the document (a
/// field left to its default is not in the document: write it in the file first), or when it
/// names neither a number nor an array of numbers.
nlohmann::json::json_pointer numeric_key(const nlohmann::json& doc, const std::string& key);

/// Sets the number at `key` to `value`; an array of numbers has every element set to `value`.
void set_key(nlohmann::json& doc, const std::string& key, double value);

/// Multiplies the number at `key` by `factor`; an array element by element.
void scale_key(nlohmann::json& doc, const std::string& key, double factor);

}  // namespace helisynth
