#pragma once
// Derivative-free tuning of controller or observer parameters against a closed-loop cost.
//
// A point x gives a problem (every key set to its x_i, problem_edit.hpp), whose LMI (31) is
// solved and whose closed loop is replayed with the synthesised gains. The point is accepted
// only when the problem is valid, (31) is strictly feasible and the replay held every
// constraint and stayed in the certified domain (no SimulationSummary failure of any kind).
//
// Rejection is a penalty, not an NLopt constraint: BOBYQA and Sbplx take only bound
// constraints in NLopt, and a replay that stopped at a failure gives no constraint value to
// hand to COBYLA. The penalty is finite and graded, so the model-based BOBYQA and the
// simplex methods still see a slope back towards accepted points:
//     B (1 + elapsed)           replay failed at time t_fail: elapsed = 1 - t_fail / horizon
//     B (2 + t*/(1 + |t*|))     (31) not strictly feasible (t* >= 0, or inaccurate)
//     3 B                       the point's problem is invalid
// where B bounds every accepted cost (tune_cost_bound). Correctness does not rest on the
// penalty: the result is the best *accepted* point seen, never a rejected one.
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "helisynth/certificate.hpp"
#include "helisynth/closed_loop.hpp"
#include "helisynth/json.hpp"
#include "helisynth/solve.hpp"

namespace helisynth {

/// The closed-loop costs, all from the replay with the certified gains:
///   Ise       integral of sum_i (e1_i / kb1_i)^2 dt over [0, horizon], trapezoid rule on the
///             samples t = 0, step, ..., horizon (normalised by kb1 so that metres and radians
///             weigh alike; below 4 horizon on an accepted run, where |e1_i| < kb1_i)
///   Peak      max_t max_i |e1_i| / kb1_i (every integrator step, the summary's ratio; < 1)
///   Effort    max_t max_i |u_i|, u = (u1, tau_x, tau_y, tau_z) (the summary's max |u|)
///   Settling  the first sample time from which every |e1_i| <= band kb1_i to the horizon
///             (the horizon itself when the run never settles)
enum class TuneCost { Ise, Peak, Effort, Settling };
enum class TuneAlgorithm { Bobyqa, Cobyla, Sbplx };

template <>
struct EnumNames<TuneCost> {
  static constexpr std::array<std::pair<TuneCost, const char*>, 4> table{{
      {TuneCost::Ise, "ise"},
      {TuneCost::Peak, "peak"},
      {TuneCost::Effort, "effort"},
      {TuneCost::Settling, "settling"},
  }};
};

template <>
struct EnumNames<TuneAlgorithm> {
  static constexpr std::array<std::pair<TuneAlgorithm, const char*>, 3> table{{
      {TuneAlgorithm::Bobyqa, "bobyqa"},
      {TuneAlgorithm::Cobyla, "cobyla"},
      {TuneAlgorithm::Sbplx, "sbplx"},
  }};
};

/// One tuned parameter: a dotted key (an array: every element set to the value) in [lo, hi].
struct TuneParam {
  std::string key;
  double lo = 0.0;
  double hi = 0.0;
};

/// Every setting with its default, in one place.
struct TuneSettings {
  TuneCost cost = TuneCost::Ise;
  // Sbplx by default: a rejected region is a jump in the penalised cost, which a simplex
  // method handles by comparison alone, while BOBYQA's quadratic model assumes smoothness.
  TuneAlgorithm algorithm = TuneAlgorithm::Sbplx;
  int max_evals = 60;
  unsigned long seed = 1;       // NLopt's seed (the three algorithms are deterministic anyway)
  double xtol_rel = 1e-4;       // NLopt stops when a step changes every x_i by less, relatively
  double initial_step = 0.25;   // NLopt's first step, as a fraction of each range hi - lo
  double settling_band = 0.02;  // Settling: |e1_i| <= band * kb1_i
  std::vector<double> start;    // empty: each key's value in the problem (see tune())
  SolverSettings solver;
  SimulationSettings simulation;  // the replay's integrator; its law is the problem's

  /// InputError naming the bad setting and its value.
  void validate(std::size_t parameters) const;
};

/// One evaluation of the (penalised) cost.
struct TuneEvaluation {
  std::vector<double> x;
  bool accepted = false;
  double cost = 0.0;       // the closed-loop cost (accepted points)
  double objective = 0.0;  // what the optimiser saw: the cost, or the penalty
  std::string reason;      // why the point was rejected
};

/// Upper bound B of every accepted cost of a problem with this scenario and controller:
/// 4 horizon (Ise), 1 (Peak), horizon (Settling); Effort has none a priori, so B = 1e6, taken
/// to be above the input of any run that holds its constraints.
double tune_cost_bound(TuneCost cost, const Scenario& scenario);

/// The document with every key set to its x_i.
nlohmann::json tuned_problem(const nlohmann::json& doc, const std::vector<TuneParam>& params,
                             const std::vector<double>& x);

/// The penalised cost at x (see the header comment). Never throws for a rejected point.
TuneEvaluation evaluate_tune_point(const nlohmann::json& doc, const std::vector<TuneParam>& params,
                                   const std::vector<double>& x, const TuneSettings& settings);

struct TuneResult {
  bool found = false;       // an accepted point was seen
  std::vector<double> x;    // the best accepted point (lowest cost, first seen on ties)
  double cost = 0.0;
  std::vector<double> start;
  TuneEvaluation start_evaluation;
  std::vector<TuneEvaluation> trace;  // every evaluation NLopt asked for, in order
  std::string stop_reason;            // NLopt's return code or exception
  nlohmann::json tuned;               // the problem at x (found only)
  Certificate certificate;            // synthesised for `tuned`, with its replay (found only)
};

/// Minimises the penalised cost over the box of `params` with NLopt, from `settings.start` or
/// else each key's value in `doc` (an array's value when all its elements are equal, else the
/// middle of the range), clamped to the bounds. `on_evaluation` sees each evaluation with the
/// best accepted cost so far (NaN while none). InputError for a bad key, bound or setting, or
/// a problem without controller and scenario.
TuneResult tune(const nlohmann::json& doc, const std::vector<TuneParam>& params,
                const TuneSettings& settings = {},
                const std::function<void(const TuneEvaluation&, double best)>& on_evaluation = {});

}  // namespace helisynth
