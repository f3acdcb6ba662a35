#pragma once
// The feasibility frontier of LMI (31) along a ray in parameter space: the largest factor s
// such that (31) stays strictly feasible (t* < 0, MODEL.md "Feasibility semantics") when
// every named parameter of the problem is multiplied by s.
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "helisynth/solve.hpp"

namespace helisynth {

/// Every setting with its default, in one place.
struct FrontierSettings {
  double lo = 0.0625;  // bracket [lo, hi] of the factor s; (31) must be feasible at lo ...
  double hi = 16.0;    // ... and not at hi
  double tol = 1e-3;   // bisection stops when hi - lo <= tol * hi (relative width)
  // Points of the coarse grid on [lo, hi], both ends included, checked before the bisection:
  // geometric when lo > 0 (ratio 2 with the default bracket), linear when lo = 0.
  int grid = 9;
  SolverSettings solver;

  /// InputError naming the bad setting and its value.
  void validate() const;
};

/// One solve on the ray.
struct FrontierProbe {
  double scale = 0.0;
  SolveStatus status = SolveStatus::Inaccurate;
  double t = 0.0;  // feasp's t at the returned point (t* when solved)
  double M2 = 0.0; // the LMI's M2 at this point (derived from lmi.lipschitz when the problem has it)
};

struct FrontierResult {
  // (31) was solved strictly feasible at scale_lo and not at scale_hi (infeasible, or
  // inaccurate: |t*| inside the duality gap, counted on the infeasible side so that scale_lo
  // is always a proven-feasible factor); scale_hi - scale_lo <= tol * scale_hi.
  double scale_lo = 0.0;
  double scale_hi = 0.0;
  double t_lo = 0.0;
  double t_hi = 0.0;
  nlohmann::json values;  // {KEY: its value(s) at scale_lo}
  int solves = 0;
  int inaccurate = 0;     // solves whose status was inaccurate
  // Feasibility along the coarse grid changes sign exactly once when the frontier is a
  // single crossing; otherwise every grid interval where it changes, and the bisection
  // refines the first one (the end of the feasible interval that starts at lo).
  bool monotone = true;
  std::vector<std::pair<double, double>> sign_changes;
  std::vector<FrontierProbe> probes;  // every solve, in order
};

/// Bisection on the sign of t* after the coarse-grid check. `doc` is a problem document
/// (validated again after every scaling); `keys` dotted keys (problem_edit.hpp) of numbers
/// or arrays of numbers. InputError for a bad key or setting, a scaled problem that fails
/// validation, or a bracket that does not bracket (feasible at hi, or not feasible at lo).
FrontierResult find_frontier(const nlohmann::json& doc, const std::vector<std::string>& keys,
                             const FrontierSettings& settings = {});

/// The document with every key multiplied by `scale`.
nlohmann::json scaled_problem(const nlohmann::json& doc, const std::vector<std::string>& keys, double scale);

}  // namespace helisynth
