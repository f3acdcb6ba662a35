// helisynth frontier: the largest factor s such that LMI (31) stays strictly feasible when the
// named parameters are multiplied by s (frontier.hpp).
#include <chrono>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "cli/commands.hpp"
#include "cli/common_options.hpp"
#include "helisynth/error.hpp"
#include "helisynth/frontier.hpp"
#include "helisynth/problem.hpp"
#include "helisynth/problem_edit.hpp"
#include "helisynth/sweep_grid.hpp"

namespace helisynth::cli {
namespace {

struct FrontierOptions {
  std::string problem;
  std::vector<std::string> keys;
  std::vector<std::string> set;  // KEY=VALUE edits applied before the ray
  FrontierSettings settings;
  std::size_t max_points = kDefaultMaxPoints;
  bool json = false;
  double max_input_mb = default_max_input_mb();
  bool quiet = false;  // accepted like every subcommand's: the report is on stdout, warnings always print
};

// KEY=VALUE with a finite number; the edit is checked by the validation of the scaled problem.
void apply_set(nlohmann::json& doc, const std::string& assignment) {
  const std::size_t eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0) {
    throw InputError("", "--set '" + assignment + "': expected KEY=VALUE, e.g. lmi.M2=0.3");
  }
  const std::string value = assignment.substr(eq + 1);
  std::size_t used = 0;
  double v = 0.0;
  try {
    v = std::stod(value, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != value.size() || !std::isfinite(v)) {
    throw InputError("", "--set '" + assignment + "': '" + value + "' is not a finite number");
  }
  // A field the schema allows but the file leaves at its default (lmi.decay_rate) is created.
  set_key(doc, assignment.substr(0, eq), v, KeyValue::Scalar);
}

std::string value_text(const nlohmann::json& v) {
  std::ostringstream out;
  out << std::setprecision(6);
  if (!v.is_array()) {
    out << v.get<double>();
    return out.str();
  }
  out << "[";
  for (std::size_t i = 0; i < v.size(); ++i) out << (i ? ", " : "") << v[i].get<double>();
  out << "]";
  return out.str();
}

int run_frontier(const FrontierOptions& o) {
  if (o.settings.grid > 0 && static_cast<std::size_t>(o.settings.grid) > o.max_points) {
    throw InputError("", "--grid: " + over_max_points("a coarse grid", static_cast<std::size_t>(o.settings.grid), o.max_points));
  }
  nlohmann::json doc = load_problem_file(o.problem, input_limits(o.max_input_mb)).document;
  for (const std::string& assignment : o.set) apply_set(doc, assignment);
  const auto start = std::chrono::steady_clock::now();
  const FrontierResult r = find_frontier(doc, o.keys, o.settings);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  if (!r.monotone) {
    std::ostringstream warn;
    warn << "frontier: warning: feasibility is not monotone along the ray on the " << o.settings.grid
         << "-point grid; it changes sign in";
    for (const auto& [a, b] : r.sign_changes) warn << " (" << a << ", " << b << ")";
    warn << "; the frontier below is the end of the feasible interval that starts at --lo = " << o.settings.lo
         << " (a finer --grid may find more changes)\n";
    std::cerr << warn.str();
  }
  if (o.json) {
    nlohmann::json changes = nlohmann::json::array();
    for (const auto& [a, b] : r.sign_changes) changes.push_back({a, b});
    const nlohmann::json out = {{"scale", r.scale_lo},   {"scale_hi", r.scale_hi}, {"values", r.values},
                                {"t_lo", r.t_lo},        {"t_hi", r.t_hi},         {"solves", r.solves},
                                {"inaccurate", r.inaccurate}, {"monotone", r.monotone},
                                {"sign_changes", changes}, {"seconds", seconds}};
    std::cout << out.dump() << "\n";
    return kExitOk;
  }
  std::ostringstream log;
  log << std::setprecision(6);
  log << "helisynth frontier: " << o.problem << "\n  ray: ";
  for (std::size_t i = 0; i < o.keys.size(); ++i) log << (i ? ", " : "") << o.keys[i];
  log << " multiplied by s in [" << o.settings.lo << ", " << o.settings.hi << "]\n"
      << "  coarse grid (" << o.settings.grid << " points): feasibility changes sign "
      << r.sign_changes.size() << (r.sign_changes.size() == 1 ? " time" : " times")
      << (r.monotone ? " (monotone)" : " (NOT monotone)") << "\n"
      << "  s = " << r.scale_lo << "   (strictly feasible, t* = " << r.t_lo << ")\n"
      << "  s = " << r.scale_hi << "   (not feasible,      t* = " << r.t_hi << ")\n";
  for (const std::string& key : o.keys) log << "  " << key << " = " << value_text(r.values[key]) << " at s = " << r.scale_lo << "\n";
  log << "  solves: " << r.solves << " (" << r.inaccurate << " inaccurate), " << std::setprecision(3) << seconds
      << " s\n";
  std::cout << log.str();
  return kExitOk;
}

}  // namespace

void setup_frontier(CLI::App& app, Runner& run) {
  auto o = std::make_shared<FrontierOptions>();
  CLI::App* sub = app.add_subcommand(
      "frontier",
      "The largest factor s such that LMI (31) stays strictly feasible (t* < 0) when every parameter named by\n"
      "--scale is multiplied by s (an array element by element). The LMI is solved on a coarse grid over\n"
      "[--lo, --hi] first (feasible at lo, not at hi, or the bracket is an error); a single sign change means\n"
      "feasibility is monotone along the ray as far as the grid sees; otherwise every change is reported and\n"
      "the first one is refined. Then bisection on the sign of t* until hi - lo <= tol * hi. Only the LMI is\n"
      "solved (feasibility objective, no replay). An inaccurate solve (|t*| inside the duality gap) counts as\n"
      "not feasible, so the s printed is always a factor at which (31) was solved strictly feasible.\n\n"
      "  helisynth frontier problems/certified.json --scale lmi.lipschitz.rates\n"
      "      the largest body-rate box, in the shape of the problem's, for which the observer is certified\n"
      "  helisynth frontier problems/default.json --set lmi.M1=0.2 --set lmi.M2=0.3 --scale lmi.M1,lmi.M2 --lo 0\n"
      "      how far the paper's (M1, M2) may grow, with eps3..eps6 free\n\n"
      "Exit: 0 frontier found, 2 bad input (a key not in the problem, a bad setting, a bracket that does not\n"
      "bracket).");
  sub->add_option("problem", o->problem, "Problem file (schemas/problem.schema.json)")->required();
  sub->add_option("--scale", o->keys,
                  "Dotted keys to multiply by s, comma-separated: lmi.M2, lmi.lipschitz.rates (every element),\n"
                  "lmi.lipschitz.rates.1 (one element), airframe.inertia.0, ...")
      ->required()
      ->delimiter(',');
  sub->add_option("--set", o->set, "KEY=VALUE: set a number (an array: every element) before scaling; repeatable");
  sub->add_option("--lo", o->settings.lo, "Lower end of the bracket (feasible there)")->capture_default_str();
  sub->add_option("--hi", o->settings.hi, "Upper end of the bracket (not feasible there)")->capture_default_str();
  sub->add_option("--tol", o->settings.tol,
                  "Relative width of the final bracket: stop when hi - lo <= tol * hi, or when lo and hi are\n"
                  "adjacent doubles (a tol below about 1.1e-16 stops there)")
      ->capture_default_str();
  sub->add_option("--grid", o->settings.grid,
                  "Points of the coarse monotonicity grid (geometric if lo > 0, else linear), at most --max-points")
      ->capture_default_str();
  sub->add_option("--max-points", o->max_points,
                  "Refuse a --grid of more points than this (one solve each); raise it explicitly")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  add_solver_options(sub, o->settings.solver);
  add_input_limit_option(sub, o->max_input_mb, "a problem file");
  sub->add_flag("-q,--quiet", o->quiet,
                "Accepted for uniformity: frontier writes no log on stderr (its report is on stdout; warnings and\n"
                "errors always print)");
  sub->add_flag("--json", o->json,
                "Print {\"scale\",\"scale_hi\",\"values\",\"t_lo\",\"t_hi\",\"solves\",\"inaccurate\",\"monotone\","
                "\"sign_changes\",\"seconds\"} on stdout");
  sub->callback([o, &run]() { run = [o]() { return run_frontier(*o); }; });
}

}  // namespace helisynth::cli
