#pragma once
// Internal: numbers in messages, logs and verification reports, in one place.
#include <cstdio>
#include <string>
#include <utility>

namespace helisynth::detail {

/// One double through a printf conversion such as "%.3e" or "%.6g".
inline std::string format_number(const char* conversion, double v) {
  char buf[48];
  std::snprintf(buf, sizeof buf, conversion, v);
  return buf;
}

inline std::string sci3(double v) { return format_number("%.3e", v); }  // 1.234e-05
inline std::string sci6(double v) { return format_number("%.6e", v); }  // 1.234568e-05
inline std::string num6(double v) { return format_number("%.6g", v); }  // 1.23457e-05

/// Two values compared in a message (a value and the bound it crossed), at the same number of
/// significant digits: 6, or the fewest (at most 17, which tells any two doubles apart) at which
/// they print differently. Equal values print at 6.
inline std::pair<std::string, std::string> distinct(double a, double b) {
  char x[48], y[48];
  for (int digits = 6;; ++digits) {
    std::snprintf(x, sizeof x, "%.*g", digits, a);
    std::snprintf(y, sizeof y, "%.*g", digits, b);
    if (a == b || digits >= 17 || std::string(x) != y) return {x, y};
  }
}

}  // namespace helisynth::detail
