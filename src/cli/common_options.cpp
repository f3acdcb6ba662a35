#include "cli/common_options.hpp"

#include <charconv>
#include <cmath>
#include <cstdlib>
#include <memory>
#include <string>

#include "cli/commands.hpp"
#include "helisynth/error.hpp"
#include "helisynth/json.hpp"

namespace helisynth::cli {
namespace {

constexpr double kMinInputMb = 1e-6;
constexpr double kMaxInputMb = 1e6;

// Checks a number by validate(SolverSettings): `set` puts it into default settings, and
// validate's reason (naming its field) is the option's error.
CLI::Validator by_validate(const std::string& option, void (*set)(SolverSettings&, double)) {
  return CLI::Validator(
      [option, set](std::string& text) -> std::string {
        char* end = nullptr;
        const double v = std::strtod(text.c_str(), &end);
        if (end == text.c_str() || *end != '\0') return option + " must be a number, got " + text;
        SolverSettings s;
        set(s, v);
        try {
          validate(s);
        } catch (const InputError& e) {
          return option + ": " + e.reason();
        }
        return std::string();
      },
      "NUMBER");
}

}  // namespace

double default_max_input_mb() { return static_cast<double>(kDefaultMaxInputBytes >> 20); }

CLI::Option* add_input_limit_option(CLI::App* sub, double& mb, const std::string& what) {
  return sub->add_option("--max-input-mb", mb, "Refuse " + what + " larger than this many MiB")
      ->capture_default_str()
      ->check(CLI::Range(kMinInputMb, kMaxInputMb));
}

ReadLimits input_limits(double mb) {
  ReadLimits limits;
  limits.max_bytes = static_cast<std::uintmax_t>(std::min(mb, kMaxInputMb) * 1048576.0);
  return limits;
}

void add_solver_options(CLI::App* sub, SolverSettings& s) {
  sub->add_option("--gap-tol", s.gap_tol, "Stop when the duality gap m*mu <= gap-tol * max(1,|t|)")
      ->capture_default_str()
      ->check(by_validate("--gap-tol", [](SolverSettings& t, double v) { t.gap_tol = v; }));
  sub->add_flag("--no-reduce{false}", s.reduce,
                "Solve the full n-channel LMI instead of its n = 1 symmetry reduction (same t*, same certificate checks)");
  enum_option<LinearSolver>(sub->add_option_function<LinearSolver>(
      "--linear-solver", [&s](const LinearSolver& v) { s.newton.linear_solver = v; },
      "Ipopt's linear solver for the Newton steps: dense (LAPACK on the dense Hessian, default) or mumps "
      "(Ipopt's sparse solver; a second opinion, slower)"));
  sub->add_flag("--verbose-ipopt", s.newton.verbose, "Show the Newton engine's (Ipopt's) iteration log (stderr)");
}

CLI::Validator positive_finite(const std::string& what, double max, const std::string& above) {
  return CLI::Validator(
      [what, max, above](std::string& text) -> std::string {
        char* end = nullptr;
        const double v = std::strtod(text.c_str(), &end);
        if (end == text.c_str() || *end != '\0' || !std::isfinite(v) || !(v > 0.0)) {
          return what + " must be a finite number > 0, got " + text;
        }
        if (v > max) return what + " must be at most " + above + ", got " + text;
        return std::string();
      },
      "POSITIVE");
}

void add_replay_tolerance_options(CLI::App* sub, double& rtol, double& atol, const std::string& rtol_help,
                                  const std::string& atol_help,
                                  const std::function<void(const std::string&)>& given) {
  CLI::Option* r = sub->add_option("--rtol", rtol, rtol_help)->check(CLI::Range(1e-15, 0.1))->capture_default_str();
  CLI::Option* a = sub->add_option("--atol", atol, atol_help)->check(CLI::Range(1e-300, 0.1))->capture_default_str();
  if (given) {
    r->each([given](const std::string&) { given("rtol"); });
    a->each([given](const std::string&) { given("atol"); });
  }
}

std::uint64_t parse_seed(const std::string& text, const std::string& option) {
  std::uint64_t seed = 0;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, seed);
  if (text.empty() || ec != std::errc() || ptr != end || text.find_first_not_of("0123456789") != std::string::npos) {
    throw InputError("", option + " '" + text.substr(0, 30) + "': expected a decimal integer in [0, 2^64)");
  }
  return seed;
}

}  // namespace helisynth::cli
