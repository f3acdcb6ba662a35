// tune(): NLopt's derivative-free minimisers over the penalised closed-loop cost of tune.cpp.
// The only file that includes NLopt.
#include <cmath>
#include <exception>
#include <limits>
#include <map>
#include <string>

#include <nlopt.hpp>

#include "formats/format.hpp"
#include "helisynth/error.hpp"
#include "helisynth/problem.hpp"
#include "helisynth/problem_edit.hpp"
#include "helisynth/synthesise.hpp"
#include "helisynth/tune.hpp"

namespace helisynth {
namespace {

using nlohmann::json;

nlopt::algorithm nlopt_algorithm(TuneAlgorithm a) {
  switch (a) {
    case TuneAlgorithm::Bobyqa: return nlopt::LN_BOBYQA;
    case TuneAlgorithm::Cobyla: return nlopt::LN_COBYLA;
    case TuneAlgorithm::Sbplx: return nlopt::LN_SBPLX;
  }
  return nlopt::LN_SBPLX;
}

// The one mapping of NLopt's return codes to words.
std::string stop_reason(nlopt::result r) {
  switch (r) {
    case nlopt::SUCCESS: return "success";
    case nlopt::STOPVAL_REACHED: return "stopval reached";
    case nlopt::FTOL_REACHED: return "ftol reached";
    case nlopt::XTOL_REACHED: return "xtol reached (steps below the tolerance)";
    case nlopt::MAXEVAL_REACHED: return "max-evals reached";
    case nlopt::MAXTIME_REACHED: return "max time reached";
    default: return "NLopt code " + std::to_string(static_cast<int>(r));
  }
}

// The problem's value of one key as a start: a number, or an array whose elements are equal.
double start_value(const json& doc, const TuneParam& p) {
  const json& v = doc[numeric_key(doc, p.key)];
  double x = 0.5 * (p.lo + p.hi);
  if (v.is_number()) {
    x = v.get<double>();
  } else {
    bool equal = true;
    for (const json& e : v) equal = equal && e.get<double>() == v[0].get<double>();
    if (equal) x = v[0].get<double>();
  }
  return std::min(std::max(x, p.lo), p.hi);
}

struct Search {
  const json& doc;
  const std::vector<TuneParam>& params;
  const TuneSettings& settings;
  const std::function<void(const TuneEvaluation&, double)>& on_evaluation;
  TuneResult& result;
  std::map<std::vector<double>, TuneEvaluation> seen;  // NLopt may ask for a point twice

  const TuneEvaluation& evaluate(const std::vector<double>& x) {
    auto it = seen.find(x);
    if (it == seen.end()) it = seen.emplace(x, evaluate_tune_point(doc, params, x, settings)).first;
    return it->second;
  }

  double operator()(const std::vector<double>& x) {
    const TuneEvaluation& e = evaluate(x);
    result.trace.push_back(e);
    if (e.accepted && (!result.found || e.cost < result.cost)) {
      result.found = true;
      result.x = e.x;
      result.cost = e.cost;
    }
    if (on_evaluation) on_evaluation(e, result.found ? result.cost : std::numeric_limits<double>::quiet_NaN());
    return e.objective;
  }

  // NLopt's C++ wrapper swallows a callback's exception into a generic failure, so it is kept
  // here and rethrown after optimize(): an InputError must still reach main as exit 2.
  std::exception_ptr error;

  static double thunk(const std::vector<double>& x, std::vector<double>& grad, void* self) {
    auto* search = static_cast<Search*>(self);
    try {
      if (!grad.empty()) throw std::logic_error("derivative-free algorithm asked for a gradient");
      return (*search)(x);
    } catch (...) {
      search->error = std::current_exception();
      throw nlopt::forced_stop();
    }
  }
};

}  // namespace

TuneResult tune(const json& doc, const std::vector<TuneParam>& params, const TuneSettings& settings,
                const std::function<void(const TuneEvaluation&, double)>& on_evaluation) {
  if (params.empty()) throw InputError("", "no parameter to tune");
  settings.validate(params.size());
  const Problem base = problem_from_json(doc);
  if (!base.controller) throw InputError("/controller", "tune needs a problem with a controller and a scenario");
  if (!base.scenario) throw InputError("/scenario", "tune needs a problem with a controller and a scenario");
  for (const TuneParam& p : params) {
    const std::string where = numeric_key(doc, p.key).to_string();
    if (!std::isfinite(p.lo) || !std::isfinite(p.hi) || !(p.lo < p.hi)) {
      throw InputError(where, "bounds " + detail::num6(p.lo) + ":" + detail::num6(p.hi) + " of " + p.key +
                                  " are not an interval LO < HI");
    }
  }
  // Both corners of the box must be valid problems, so that an invalid value inside is a
  // rejected point of the search, not a mistake in the bounds.
  std::vector<double> lo, hi;
  for (const TuneParam& p : params) {
    lo.push_back(p.lo);
    hi.push_back(p.hi);
  }
  problem_from_json(tuned_problem(doc, params, lo));
  problem_from_json(tuned_problem(doc, params, hi));

  TuneResult result;
  if (settings.start.empty()) {
    for (const TuneParam& p : params) result.start.push_back(start_value(doc, p));
  } else {
    for (std::size_t i = 0; i < params.size(); ++i) {
      const double s = settings.start[i];
      if (!(s >= params[i].lo && s <= params[i].hi)) {
        throw InputError("", "--start value " + detail::num6(s) + " of " + params[i].key + " is outside its bounds");
      }
      result.start.push_back(s);
    }
  }

  Search search{doc, params, settings, on_evaluation, result, {}, nullptr};
  result.start_evaluation = search.evaluate(result.start);

  nlopt::srand(settings.seed);
  nlopt::opt opt(nlopt_algorithm(settings.algorithm), static_cast<unsigned>(params.size()));
  opt.set_lower_bounds(lo);
  opt.set_upper_bounds(hi);
  std::vector<double> step;
  for (const TuneParam& p : params) step.push_back(settings.initial_step * (p.hi - p.lo));
  opt.set_initial_step(step);
  opt.set_xtol_rel(settings.xtol_rel);
  opt.set_maxeval(settings.max_evals);
  opt.set_min_objective(&Search::thunk, &search);
  std::vector<double> x = result.start;
  double f = 0.0;
  try {
    result.stop_reason = stop_reason(opt.optimize(x, f));
  } catch (const std::exception& e) {
    if (search.error) std::rethrow_exception(search.error);
    // NLopt stops with an exception on round-off or an invalid argument; the best accepted
    // point so far stands.
    result.stop_reason = std::string("NLopt stopped: ") + e.what();
  }
  if (!result.found) return result;

  result.tuned = tuned_problem(doc, params, result.x);
  std::string note = " Tuned by helisynth tune (cost " + std::string(enum_name(settings.cost)) + ", " +
                     enum_name(settings.algorithm) + ", " + std::to_string(result.trace.size()) + " evaluations):";
  for (std::size_t i = 0; i < params.size(); ++i) {
    note += std::string(i ? "," : "") + " " + params[i].key + " = " + detail::num6(result.x[i]) + " in [" +
            detail::num6(params[i].lo) + ", " + detail::num6(params[i].hi) + "]";
  }
  note += "; cost " + detail::num6(result.cost) + " (start " +
          (result.start_evaluation.accepted ? detail::num6(result.start_evaluation.cost) : std::string("rejected")) +
          ").";
  result.tuned["description"] = result.tuned.value("description", std::string()) + note;

  SynthesisOptions options;
  options.solver = settings.solver;
  options.replay = true;
  options.replay_settings = settings.simulation;
  result.certificate = synthesise(problem_from_json(result.tuned), options).certificate;
  return result;
}

}  // namespace helisynth
