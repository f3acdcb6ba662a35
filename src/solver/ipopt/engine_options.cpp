// The Ipopt options of the Newton engine (engine_options.hpp). A file of its own so that
// bench/ipopt_floor.cpp can set Ipopt up as every engine does without linking
// ipopt_backend.cpp (and its getrusage, whose cheap clock only answers inside an engine call).
#include "solver/ipopt/engine_options.hpp"

#include <IpOptionsList.hpp>

#include "solver/ipopt/dense_linear_solver.hpp"

namespace helisynth::detail {

void set_engine_options(Ipopt::OptionsList& opt, const NewtonEngineSettings& settings) {
  opt.SetIntegerValue("print_level", settings.verbose ? 5 : 0);
  opt.SetStringValue("sb", "yes");
  opt.SetStringValue("hessian_approximation", "exact");
  opt.SetStringValue("nlp_scaling_method", "none");
  opt.SetIntegerValue("min_refinement_steps", 0);
  // A Newton direction below 1e-13 relative to every component is rounding noise (at the
  // last centre S_k has condition ~1/mu); Ipopt's default, 10 eps, let the last centring of a
  // near-boundary LMI cycle at that floor for 200 iterations (its watchdog and line search
  // turning over steps of ~7e-14). Two such directions in a row end the call, which reports
  // "Newton step below rounding level" (docs/PERFORMANCE.md).
  opt.SetNumericValue("tiny_step_tol", 1e-13);
  if (settings.linear_solver == LinearSolver::Dense) {
    // Ipopt's MA27 slot, filled with the dense factorisation of dense_linear_solver.hpp; the
    // workspace it asks for is exact, so no headroom (the factors alone, n^2 doubles).
    register_dense_linear_solver();
    opt.SetStringValue("linear_solver", "ma27");
    opt.SetStringValue("linear_system_scaling", "none");
    opt.SetNumericValue("ma27_la_init_factor", 1.0);
    opt.SetNumericValue("ma27_liw_init_factor", 1.0);
  } else {
    opt.SetStringValue("linear_solver", "mumps");
    // MUMPS allocates its workspace with this much headroom (percent) on every factorisation;
    // the default 1000 makes allocation and page faults dominate a small dense system.
    // Measured: ~15% less time, the same Newton iteration counts (docs/PERFORMANCE.md).
    opt.SetIntegerValue("mumps_mem_percent", 5);
  }
}

}  // namespace helisynth::detail
