#pragma once
// Internal: the seam between the barrier method (solve.cpp) and the engine that minimises
// each centring objective with exact derivatives. The engine is chosen at build time
// (HELISYNTH_NEWTON_ENGINE names a folder of src/solver/, today only ipopt/), as SCS chooses its
// linear-system backend; nothing outside that folder knows which engine it is.
#include <memory>
#include <string>

#include <Eigen/Dense>

#include "helisynth/solve.hpp"

namespace helisynth::detail {

class BarrierFunction;

/// Why the engine stopped. The first three end at a point the caller may treat as centred
/// (it measures the Newton decrement itself before trusting one).
enum class NewtonStop {
  Centred,            // the gradient test passed
  Acceptable,         // the engine's looser test held for several successive iterates
  TinyStep,           // Newton steps below rounding level
  IterationLimit,     // NewtonLimits::max_iterations reached
  Diverging,          // iterates growing without bound (an unbounded objective)
  StepFailure,        // no Newton step could be computed
  LineSearchFailure,  // no acceptable step along the Newton direction
  NonFinite,          // a non-finite value or derivative
  EngineFailure,      // anything else, or the engine could not start
};
/// "centred", "acceptable", "tiny-step", "iteration-limit", "diverging", "step-failure",
/// "line-search-failure", "non-finite", "engine-failure".
const char* to_string(NewtonStop);
inline bool is_centred(NewtonStop s) {
  return s == NewtonStop::Centred || s == NewtonStop::Acceptable || s == NewtonStop::TinyStep;
}

/// The stopping rule of one minimisation (set per call: loose for intermediate centres, tight
/// for the last).
struct NewtonLimits {
  int max_iterations = 200;
  double tol = 1e-10;            // gradient norm (max norm) of the centring objective
  double acceptable_tol = 1e-7;  // a looser gradient level...
  int acceptable_iter = 5;       // ...held for this many successive iterates also stops
};

struct NewtonOutcome {
  Eigen::VectorXd z;
  int iterations = 0;
  NewtonStop stop = NewtonStop::EngineFailure;
  std::string message;  // the engine's words for `stop` (for SolveInfo::message)
  bool converged() const { return is_centred(stop); }
};

/// Minimises centring objectives from strictly feasible start points. One engine serves a
/// whole solve: it sets itself up once (SolverSettings::newton) and re-reads only the limits
/// per call. Not shared between threads.
class NewtonEngine {
 public:
  explicit NewtonEngine(const NewtonEngineSettings& settings);
  ~NewtonEngine();
  NewtonEngine(const NewtonEngine&) = delete;
  NewtonEngine& operator=(const NewtonEngine&) = delete;

  NewtonOutcome minimise(BarrierFunction& f, const Eigen::VectorXd& z0, const NewtonLimits& limits);

 private:
  struct Backend;
  std::unique_ptr<Backend> backend_;
};

/// The engine and its linear solver, for SolveInfo::engine (e.g. "Ipopt 3.11.9, dense LDL^T").
std::string newton_engine_name(const NewtonEngineSettings& settings);

}  // namespace helisynth::detail
