// The ranges of SolverSettings, and the names of the Newton engine's stop reasons.
#include <array>
#include <cmath>
#include <string>
#include <utility>

#include "formats/format.hpp"
#include "helisynth/error.hpp"
#include "helisynth/json.hpp"
#include "helisynth/solve.hpp"
#include "solver/newton_engine.hpp"

namespace helisynth {
namespace {

void require_positive(const char* field, double value) {
  if (!(std::isfinite(value) && value > 0.0))
    throw InputError(field, "must be a finite number > 0, got " + detail::sci3(value));
}

void require_at_least_one(const char* field, int value) {
  if (value < 1) throw InputError(field, "must be at least 1, got " + std::to_string(value));
}

}  // namespace

void validate(const SolverSettings& s) {
  require_positive("gap_tol", s.gap_tol);
  require_positive("mu_init", s.mu_init);
  // mu <- mu_factor mu: 0 would leave the path after one centring, 1 would never shorten mu.
  if (!(s.mu_factor > 0.0 && s.mu_factor < 1.0))
    throw InputError("mu_factor", "must lie in (0, 1), got " + detail::sci3(s.mu_factor));
  require_at_least_one("max_outer", s.max_outer);
  require_at_least_one("newton.max_iterations", s.newton.max_iterations);
  require_positive("newton.tol", s.newton.tol);
}

// The stop reasons' names, in the project's one name-table mechanism (helisynth/json.hpp).
template <>
struct EnumNames<detail::NewtonStop> {
  static constexpr std::array<std::pair<detail::NewtonStop, const char*>, 9> table{{
      {detail::NewtonStop::Centred, "centred"},
      {detail::NewtonStop::Acceptable, "acceptable"},
      {detail::NewtonStop::TinyStep, "tiny-step"},
      {detail::NewtonStop::IterationLimit, "iteration-limit"},
      {detail::NewtonStop::Diverging, "diverging"},
      {detail::NewtonStop::StepFailure, "step-failure"},
      {detail::NewtonStop::LineSearchFailure, "line-search-failure"},
      {detail::NewtonStop::NonFinite, "non-finite"},
      {detail::NewtonStop::EngineFailure, "engine-failure"},
  }};
};

namespace detail {

const char* to_string(NewtonStop s) { return enum_name(s); }

}  // namespace detail
}  // namespace helisynth
