#pragma once
// Internal: the one probe that the frontier and the envelope bisect on.
#include <nlohmann/json.hpp>

#include "helisynth/frontier.hpp"
#include "helisynth/solve.hpp"

namespace helisynth::detail {

/// Solves the LMI of the problem document `doc` (already scaled to `scale`, which is only
/// recorded) for feasibility only, no replay: the sign of t* is all a bisection needs. An
/// attitude box reaching pi/2 has no delta (H(Omega) is unbounded there): nothing of that
/// shape is certifiable, and the probe says Inaccurate with t = +inf without solving.
FrontierProbe feasibility_probe(const nlohmann::json& doc, double scale, const SolverSettings& solver);

}  // namespace helisynth::detail
