#pragma once
// The grid of a parameter sweep: the --vary grammar and the points it spans.
#include <cstddef>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace helisynth {

/// Default cap on the points of a sweep grid, a frontier's coarse grid and a merged sweep's header
/// (--max-points raises it): a grid of a million points takes about an hour at 300 points/s, and
/// a typo (a count of 1e12) would otherwise allocate until the machine gives out.
inline constexpr std::size_t kDefaultMaxPoints = 1000000;

/// One --vary: a dotted KEY into the problem document and the values it takes.
struct Axis {
  std::string key;
  std::vector<nlohmann::json> values;
};

/// SPEC: `start:stop:count` (inclusive linspace), `log:start:stop:count` (geometric, both > 0)
/// or `v1,v2,...` (numbers, or strings for enum fields such as controller.law). InputError
/// naming the spec on anything else, and on a count (or list) over `max_points`.
std::vector<nlohmann::json> parse_spec(const std::string& spec, std::size_t max_points = kDefaultMaxPoints);

/// `KEY=SPEC`.
Axis parse_vary(const std::string& text, std::size_t max_points = kDefaultMaxPoints);

/// The points: the Cartesian product of the axes, the first axis slowest (nested loops in the
/// order given), or, with zip, the i-th value of every axis (all the same length).
class Grid {
 public:
  Grid() = default;
  /// InputError on no axes, a repeated key, zip with axes of different lengths, or more than
  /// `max_points` points.
  Grid(std::vector<Axis> axes, bool zip, std::size_t max_points = kDefaultMaxPoints);
  std::size_t size() const { return size_; }
  const std::vector<Axis>& axes() const { return axes_; }
  bool zip() const { return zip_; }
  /// The value of every axis at point `index` (< size()).
  std::vector<nlohmann::json> point(std::size_t index) const;

 private:
  std::vector<Axis> axes_;
  bool zip_ = false;
  std::size_t size_ = 0;
};

/// The InputError for a count of points over the cap, naming what was counted.
std::string over_max_points(const std::string& what, std::size_t count, std::size_t max_points);

}  // namespace helisynth
