// helisynth envelope: for each rate-box scale on a grid, the largest attitude box of the
// problem's shape that the sound form certifies (envelope.hpp).
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "formats/temp_file_guard.hpp"
#include "cli/commands.hpp"
#include "cli/common_options.hpp"
#include "helisynth/certificate.hpp"
#include "helisynth/envelope.hpp"
#include "helisynth/error.hpp"
#include "helisynth/problem.hpp"

namespace helisynth::cli {
namespace {

struct EnvelopeOptions {
  std::string problem;
  std::string rates = "0.25:2:8";  // LO:HI:N, linear, both ends included
  double attitude_lo = 1e-3;
  std::string output;
  bool quiet = false;
  double max_input_mb = default_max_input_mb();
  ScaleSearchSettings settings;
};

std::vector<double> rate_grid(const std::string& text) {
  const auto fail = [&text](const std::string& why) {
    return InputError("", "--rates '" + text + "': " + why + " (expected LO:HI:N, e.g. 0.25:2:8)");
  };
  std::vector<std::string> parts;
  std::stringstream in(text);
  for (std::string part; std::getline(in, part, ':');) parts.push_back(part);
  if (parts.size() != 3) throw fail("three fields needed");
  double lo = 0, hi = 0;
  long n = 0;
  try {
    std::size_t used = 0;
    lo = std::stod(parts[0], &used);
    if (used != parts[0].size()) throw fail("LO is not a number");
    hi = std::stod(parts[1], &used);
    if (used != parts[1].size()) throw fail("HI is not a number");
    n = std::stol(parts[2], &used);
    if (used != parts[2].size()) throw fail("N is not an integer");
  } catch (const std::logic_error&) {
    throw fail("not a number");
  }
  if (!(std::isfinite(lo) && std::isfinite(hi) && lo > 0 && hi >= lo)) throw fail("need 0 < LO <= HI");
  if (n < 1 || n > 10000 || (n == 1 && hi != lo)) throw fail("N must be 1 (with LO = HI) to 10000");
  std::vector<double> g;
  for (long i = 0; i < n; ++i) g.push_back(n == 1 ? lo : lo + (hi - lo) * static_cast<double>(i) / static_cast<double>(n - 1));
  g.back() = hi;
  return g;
}

int run_envelope(const EnvelopeOptions& o) {
  detail::check_outputs({{"-o", o.output}}, {{"problem", o.problem}});
  const nlohmann::json doc = load_problem_file(o.problem, input_limits(o.max_input_mb)).document;
  const std::vector<double> grid = rate_grid(o.rates);
  const bool progress = !o.quiet && isatty(STDERR_FILENO);
  std::string lines;
  int certifiable = 0;
  for (std::size_t i = 0; i < grid.size(); ++i) {
    const EnvelopePoint p = envelope_point(doc, grid[i], o.attitude_lo, o.settings);
    if (p.attitude.found) ++certifiable;
    const std::string line = to_json(p).dump() + "\n";
    lines += line;
    if (o.output.empty()) std::cout << line << std::flush;
    if (progress) std::fprintf(stderr, "\r  envelope: %zu/%zu rate scales", i + 1, grid.size());
  }
  if (progress) std::fprintf(stderr, "\n");
  if (!o.output.empty()) write_file_atomically(o.output, lines);
  if (!o.quiet) {
    std::ostringstream log;
    log << std::setprecision(6) << "helisynth envelope: " << o.problem << ": " << certifiable << " of " << grid.size()
        << " rate-box scales have a certifiable attitude box (sound form, MODEL.md 4b)"
        << (o.output.empty() ? "" : "; written to " + o.output) << "\n";
    std::cerr << log.str();
  }
  return kExitOk;
}

}  // namespace

void setup_envelope(CLI::App& app, Runner& run) {
  auto o = std::make_shared<EnvelopeOptions>();
  CLI::App* sub = app.add_subcommand(
      "envelope",
      "The certified envelope of a sound-form problem: for each scale of the body-rate box on the --rates grid\n"
      "(lmi.lipschitz.rates times the scale), the largest attitude box of the problem's shape\n"
      "(lmi.lipschitz.attitude times s) for which the LMI is strictly feasible, by bisection on the sign of t*\n"
      "over s in [--attitude-lo, the largest s keeping the box below pi/2]. One JSON line per rate scale:\n"
      "  {rates_scale, rates, attitude_scale_lo, attitude_scale_hi, attitude, t_lo, t_hi, solves}\n"
      "with the attitude fields null where no attitude box down to --attitude-lo is certifiable\n"
      "(attitude_scale_hi null where even the largest box is). Only the LMI is solved (no replay), so the\n"
      "envelope is what the LMI certifies, not what a trajectory flies. Plot: scripts/plot_envelope2d.py.\n\n"
      "  helisynth envelope problems/near-hover.json --rates 0.25:2:8 -o envelope.jsonl\n\n"
      "Exit: 0 done, 2 bad input (not a sound-form problem with both boxes, a bad grid).");
  sub->add_option("problem", o->problem, "Problem file of the sound form (lmi.lipschitz.rates and .attitude)")->required();
  sub->add_option("--rates", o->rates, "Rate-box scales LO:HI:N (linear grid, both ends)")->capture_default_str();
  sub->add_option("--attitude-lo", o->attitude_lo, "Smallest attitude scale tried")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  sub->add_option("--tol", o->settings.tol, "Relative width of each attitude bracket")
      ->capture_default_str()
      ->check(CLI::Range(1e-12, 0.5));
  sub->add_option("-o,--output", o->output, "Write the JSON lines here (atomically) instead of stdout");
  add_solver_options(sub, o->settings.solver);
  add_input_limit_option(sub, o->max_input_mb, "a problem file");
  sub->add_flag("-q,--quiet", o->quiet, "No log on stderr");
  sub->callback([o, &run]() { run = [o]() { return run_envelope(*o); }; });
}

}  // namespace helisynth::cli
