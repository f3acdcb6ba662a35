// JSON pointers and one-line descriptions of values (json_text.hpp).
#include "formats/json_text.hpp"

#include <cmath>
#include <string>

#include "formats/format.hpp"

namespace helisynth::detail {

using nlohmann::json;

// RFC 6901 escaping is nlohmann's (json_pointer::operator/), not a copy of it.
std::string child(const std::string& path, const std::string& key) {
  return path + (json::json_pointer() / key).to_string();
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

}  // namespace helisynth::detail
