// Feasibility frontier of LMI (31) along a ray (frontier.hpp).
#include "helisynth/frontier.hpp"

#include <cmath>
#include <limits>
#include <string>

#include "formats/format.hpp"
#include "helisynth/error.hpp"
#include "helisynth/problem.hpp"
#include "helisynth/problem_edit.hpp"
#include "helisynth/synthesise.hpp"
#include "studies/feasibility_probe.hpp"

namespace helisynth {
namespace {

using nlohmann::json;

struct Ray {
  const json& doc;
  const std::vector<std::string>& keys;
  const FrontierSettings& settings;
  FrontierResult& result;

  FrontierProbe probe(double scale) const {
    // An attitude box reaching pi/2 comes back Inaccurate: the ray counts it like an undecided solve.
    const FrontierProbe p = detail::feasibility_probe(scaled_problem(doc, keys, scale), scale, settings.solver);
    ++result.solves;
    if (p.status == SolveStatus::Inaccurate) ++result.inaccurate;
    result.probes.push_back(p);
    return p;
  }
};

bool feasible(const FrontierProbe& p) { return p.status == SolveStatus::Feasible; }

std::vector<double> coarse_grid(const FrontierSettings& s) {
  std::vector<double> g(static_cast<std::size_t>(s.grid));
  const double last = s.grid - 1;
  for (int i = 0; i < s.grid; ++i) {
    const double f = i / last;
    g[static_cast<std::size_t>(i)] = s.lo > 0 ? s.lo * std::pow(s.hi / s.lo, f) : s.lo + f * (s.hi - s.lo);
  }
  g.front() = s.lo;  // exact ends, whatever pow rounds to
  g.back() = s.hi;
  return g;
}

}  // namespace

void FrontierSettings::validate() const {
  if (!std::isfinite(lo) || lo < 0) throw InputError("", "--lo must be a finite number >= 0, got " + detail::num6(lo));
  if (!std::isfinite(hi) || hi <= lo) {
    throw InputError("", "--hi must be finite and > --lo = " + detail::num6(lo) + ", got " + detail::num6(hi));
  }
  if (!std::isfinite(tol) || tol <= 0 || tol >= 1) {
    throw InputError("", "--tol must be in (0, 1) (relative width of the final bracket), got " + detail::num6(tol));
  }
  if (grid < 2) throw InputError("", "--grid must be at least 2 (both ends of the bracket), got " + std::to_string(grid));
}

json scaled_problem(const json& doc, const std::vector<std::string>& keys, double scale) {
  json scaled = doc;
  for (const std::string& key : keys) scale_key(scaled, key, scale);
  return scaled;
}

FrontierResult find_frontier(const json& doc, const std::vector<std::string>& keys,
                             const FrontierSettings& settings) {
  settings.validate();
  if (keys.empty()) throw InputError("", "no key to scale");
  for (const std::string& key : keys) numeric_key(doc, key);

  FrontierResult result;
  const Ray ray{doc, keys, settings, result};
  const std::vector<double> grid = coarse_grid(settings);
  std::vector<FrontierProbe> on_grid;
  for (double s : grid) on_grid.push_back(ray.probe(s));

  if (!feasible(on_grid.front())) {
    throw InputError("", "not strictly feasible at --lo = " + detail::num6(settings.lo) + " (" +
                             to_string(on_grid.front().status) + ", t* = " + detail::num6(on_grid.front().t) +
                             "): the bracket does not bracket; lower --lo");
  }
  if (feasible(on_grid.back())) {
    throw InputError("", "still strictly feasible at --hi = " + detail::num6(settings.hi) +
                             " (t* = " + detail::num6(on_grid.back().t) +
                             "): the bracket does not bracket; raise --hi (or the keys do not enter LMI (31): controller and "
                             "scenario keys do not)");
  }
  std::size_t first = grid.size();
  for (std::size_t i = 0; i + 1 < grid.size(); ++i) {
    if (feasible(on_grid[i]) != feasible(on_grid[i + 1])) {
      result.sign_changes.emplace_back(grid[i], grid[i + 1]);
      if (first == grid.size()) first = i;
    }
  }
  result.monotone = result.sign_changes.size() == 1;

  FrontierProbe lo = on_grid[first];
  FrontierProbe hi = on_grid[first + 1];
  while (hi.scale - lo.scale > settings.tol * hi.scale) {
    double scale = 0.5 * (lo.scale + hi.scale);
    if (!std::isfinite(scale)) scale = lo.scale + 0.5 * (hi.scale - lo.scale);
    // lo and hi adjacent doubles (a tolerance below the spacing of doubles, about 1.1e-16
    // relative): no scale lies between them, so the bracket is as tight as it can be.
    if (!(scale > lo.scale && scale < hi.scale)) break;
    const FrontierProbe mid = ray.probe(scale);
    (feasible(mid) ? lo : hi) = mid;
  }
  result.scale_lo = lo.scale;
  result.scale_hi = hi.scale;
  result.t_lo = lo.t;
  result.t_hi = hi.t;
  const json at_lo = scaled_problem(doc, keys, lo.scale);
  result.values = json::object();
  for (const std::string& key : keys) result.values[key] = at_lo[numeric_key(at_lo, key)];
  return result;
}

}  // namespace helisynth
