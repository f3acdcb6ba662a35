// The grid of a sweep: the --vary grammar (linspace, log spacing, lists) and the points of the
// Cartesian or zipped grid.
#include "helisynth/sweep_grid.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <optional>

#include "helisynth/error.hpp"

namespace helisynth {
namespace {

using nlohmann::json;

std::vector<std::string> split(const std::string& text, char separator) {
  std::vector<std::string> parts;
  std::string::size_type start = 0;
  for (;;) {
    const auto end = text.find(separator, start);
    parts.push_back(text.substr(start, end == std::string::npos ? std::string::npos : end - start));
    if (end == std::string::npos) return parts;
    start = end + 1;
  }
}

std::optional<double> parse_number(const std::string& text) {
  if (text.empty() || std::isspace(static_cast<unsigned char>(text.front()))) return std::nullopt;
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (end != text.c_str() + text.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

bool is_integer_literal(const std::string& text) {
  const std::size_t start = (!text.empty() && (text[0] == '-' || text[0] == '+')) ? 1 : 0;
  return text.size() > start && text.size() - start <= 15 &&
         std::all_of(text.begin() + static_cast<std::ptrdiff_t>(start), text.end(),
                     [](char c) { return c >= '0' && c <= '9'; });
}

// A list item or a range end as JSON: integer literals stay integers (lmi.channels is an
// integer field), other numbers are doubles, anything else a string (controller.law).
json literal(const std::string& text) {
  if (is_integer_literal(text)) return json(std::stoll(text));
  if (const auto v = parse_number(text)) return json(*v);
  return json(text);
}

double number_or_throw(const std::string& text, const std::string& spec, const char* what) {
  const auto v = parse_number(text);
  if (!v) throw InputError("", "--vary spec '" + spec + "': " + what + " '" + text + "' is not a finite number");
  return *v;
}

std::size_t count_or_throw(const std::string& text, const std::string& spec, std::size_t max_points) {
  if (!is_integer_literal(text) || text[0] == '-' || text[0] == '+' || std::stoll(text) < 1) {
    throw InputError("", "--vary spec '" + spec + "': count '" + text + "' is not an integer >= 1");
  }
  const auto count = static_cast<unsigned long long>(std::stoll(text));
  if (count > max_points) {
    throw InputError("", "--vary spec '" + spec + "': " + over_max_points("a count", count, max_points));
  }
  return static_cast<std::size_t>(count);
}

double round15(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.15g", v);
  return std::strtod(text, nullptr);
}

}  // namespace

std::string over_max_points(const std::string& what, std::size_t count, std::size_t max_points) {
  const std::string size = count == 0 ? "more than " + std::to_string(max_points) : std::to_string(count);
  return what + " of " + size + " points is over the limit of " + std::to_string(max_points) +
         " (--max-points; raise it explicitly for a larger study)";
}

std::vector<json> parse_spec(const std::string& spec, std::size_t max_points) {
  if (spec.empty()) throw InputError("", "--vary: empty SPEC (start:stop:count, log:start:stop:count or v1,v2,...)");
  const std::vector<std::string> colon = split(spec, ':');
  if (colon.size() == 3 || (colon.size() == 4 && colon[0] == "log")) {
    const bool log = colon.size() == 4;
    const std::size_t o = log ? 1 : 0;
    const double a = number_or_throw(colon[o], spec, "start");
    const double b = number_or_throw(colon[o + 1], spec, "stop");
    const std::size_t count = count_or_throw(colon[o + 2], spec, max_points);
    if (count == 1 && a != b) {
      throw InputError("", "--vary spec '" + spec + "': a count of 1 needs start == stop");
    }
    if (log && (a <= 0.0 || b <= 0.0)) {
      throw InputError("", "--vary spec '" + spec + "': log spacing needs start > 0 and stop > 0");
    }
    const bool integers = !log && is_integer_literal(colon[0]) && is_integer_literal(colon[1]);
    std::vector<json> values;
    values.reserve(count);
    for (std::size_t i = 0; i < count; ++i) {
      // Interpolation from both ends (not start + i step) hits both endpoints exactly.
      const double w = count == 1 ? 0.0 : static_cast<double>(i) / static_cast<double>(count - 1);
      double v;
      if (i == 0) {
        v = a;
      } else if (i + 1 == count) {
        v = b;
      } else if (log) {
        v = std::exp((1.0 - w) * std::log(a) + w * std::log(b));
      } else {
        v = (a * static_cast<double>(count - 1 - i) + b * static_cast<double>(i)) / static_cast<double>(count - 1);
      }
      // Rounded to 15 significant digits, so that 0.05:0.3:6 gives the decimals a user would
      // type (0.2, not 0.19999999999999998); the change is below 1e-15 relative.
      v = round15(v);
      if (integers && v == std::floor(v)) {
        values.emplace_back(static_cast<long long>(v));
      } else {
        values.emplace_back(v);
      }
    }
    return values;
  }
  if (colon.size() != 1) {
    throw InputError("", "--vary spec '" + spec + "': expected start:stop:count, log:start:stop:count or v1,v2,...");
  }
  const std::vector<std::string> items = split(spec, ',');
  if (items.size() > max_points) {
    throw InputError("", "--vary spec: " + over_max_points("a list of values", items.size(), max_points));
  }
  std::vector<json> values;
  for (const std::string& item : items) {
    if (item.empty()) throw InputError("", "--vary spec '" + spec + "': empty list item");
    values.push_back(literal(item));
  }
  return values;
}

Axis parse_vary(const std::string& text, std::size_t max_points) {
  const auto eq = text.find('=');
  if (eq == std::string::npos) throw InputError("", "--vary '" + text + "': expected KEY=SPEC");
  Axis axis{text.substr(0, eq), parse_spec(text.substr(eq + 1), max_points)};
  const std::string& key = axis.key;
  if (key.empty()) throw InputError("", "--vary '" + text + "': empty KEY");
  if (key.front() == '.' || key.back() == '.' || key.find("..") != std::string::npos) {
    throw InputError("", "--vary key '" + key + "': empty segment");
  }
  return axis;
}

Grid::Grid(std::vector<Axis> axes, bool zip, std::size_t max_points) : axes_(std::move(axes)), zip_(zip) {
  if (axes_.empty()) throw InputError("", "sweep: no --vary given");
  for (std::size_t a = 0; a < axes_.size(); ++a) {
    for (std::size_t b = 0; b < a; ++b) {
      if (axes_[a].key == axes_[b].key) throw InputError("", "--vary key '" + axes_[a].key + "' given twice");
    }
  }
  if (zip_) {
    size_ = axes_[0].values.size();
    for (const Axis& axis : axes_) {
      if (axis.values.size() != size_) {
        throw InputError("", "--zip: '" + axes_[0].key + "' has " + std::to_string(size_) + " values but '" +
                                 axis.key + "' has " + std::to_string(axis.values.size()));
      }
    }
  } else {
    // Counted without overflow: a product beyond size_t is over any cap.
    bool huge = false;
    size_ = 1;
    for (const Axis& axis : axes_) {
      std::size_t next = 0;
      if (__builtin_mul_overflow(size_, axis.values.size(), &next)) huge = true;
      size_ = huge ? size_ : next;
    }
    if (huge) throw InputError("", "sweep: " + over_max_points("the grid", 0, max_points));
  }
  if (size_ > max_points) throw InputError("", "sweep: " + over_max_points("the grid", size_, max_points));
}

std::vector<json> Grid::point(std::size_t index) const {
  std::vector<json> values(axes_.size());
  if (zip_) {
    for (std::size_t a = 0; a < axes_.size(); ++a) values[a] = axes_[a].values[index];
    return values;
  }
  // Mixed radix, the last axis fastest.
  for (std::size_t a = axes_.size(); a-- > 0;) {
    const std::size_t n = axes_[a].values.size();
    values[a] = axes_[a].values[index % n];
    index /= n;
  }
  return values;
}

}  // namespace helisynth
