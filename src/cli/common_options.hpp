#pragma once
// The options several subcommands share, each defined once: the input-size limit, the solver's
// options (ranges from validate(SolverSettings)) and the replay's tolerances.
#include <cstdint>
#include <functional>
#include <string>

#include <CLI/CLI.hpp>

#include "helisynth/json_io.hpp"
#include "helisynth/solve.hpp"

namespace helisynth::cli {

/// The default of --max-input-mb (json_io's cap, in MiB).
double default_max_input_mb();

/// --max-input-mb MB: refuse an input file (`what`: "a problem file", ...) larger than MB MiB,
/// MB in [1e-6, 1e6].
CLI::Option* add_input_limit_option(CLI::App* sub, double& mb, const std::string& what);

/// The ReadLimits of --max-input-mb.
ReadLimits input_limits(double mb);

/// --gap-tol, --no-reduce, --linear-solver and --verbose-ipopt, bound to `s`. A value outside
/// the range validate(SolverSettings) states is refused with its reason (exit 2).
void add_solver_options(CLI::App* sub, SolverSettings& s);

/// A finite number in (0, max]; `above` explains max. (CLI11's PositiveNumber accepts nan and
/// prints its range as a 300-digit number.)
CLI::Validator positive_finite(const std::string& what, double max = 1.7976931348623157e308,
                               const std::string& above = "");

/// A seed option's text (`option`, e.g. "--seed") as an integer in [0, 2^64): decimal digits only
/// (CLI11 would wrap -1 to 2^64 - 1 and saturate 2^64).
std::uint64_t parse_seed(const std::string& text, const std::string& option);

/// --rtol and --atol of the replay's step control, with the ranges the integrator accepts;
/// `given` (optional) is told which of the two the user set ("rtol", "atol").
void add_replay_tolerance_options(CLI::App* sub, double& rtol, double& atol, const std::string& rtol_help,
                                  const std::string& atol_help,
                                  const std::function<void(const std::string&)>& given = {});

}  // namespace helisynth::cli
