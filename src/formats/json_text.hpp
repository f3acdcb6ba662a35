#pragma once
// Internal: JSON pointers (RFC 6901) and one-line descriptions of values, for the messages of
// the problem loader and of its schema check.
#include <cstddef>
#include <string>

#include <nlohmann/json.hpp>

namespace helisynth::detail {

/// `path` extended by one key or index, escaped as RFC 6901 says.
std::string child(const std::string& path, const std::string& key);
std::string child(const std::string& path, std::size_t index);
/// Quoted and cut to a readable length; invalid UTF-8 is replaced.
std::string quoted(const std::string& text);
/// Numbers as the user wrote them (non-finite ones spelled out).
std::string number_text(const nlohmann::json& value);
std::string number_text(double d);
/// For derived quantities, where the last digits carry no information.
std::string approx_text(double d);
/// "a string \"abc\"", "an array of 3 entries", ...
std::string describe(const nlohmann::json& value);

}  // namespace helisynth::detail
