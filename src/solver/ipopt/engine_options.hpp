#pragma once
// Internal, Ipopt engine only: the Ipopt options every NewtonEngine sets (ipopt_backend.cpp),
// shared with bench/ipopt_floor.cpp so that the floor it measures is the engine's own set-up.
#include "helisynth/solve.hpp"

namespace Ipopt {
class OptionsList;
}

namespace helisynth::detail {

/// Sets Ipopt up as the barrier path's Newton engine: print level (5 when settings.verbose),
/// exact Hessian, no NLP scaling, tiny_step_tol 1e-13, and the linear solver (the dense LDL^T of
/// dense_linear_solver.hpp in MA27's slot, registered here, or MUMPS with 5% workspace headroom).
/// The per-call tolerances and iteration limit are NewtonEngine::minimise's.
void set_engine_options(Ipopt::OptionsList& options, const NewtonEngineSettings& settings);

}  // namespace helisynth::detail
