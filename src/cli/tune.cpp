// helisynth tune: derivative-free tuning of controller or observer parameters against a
// closed-loop cost (tune.hpp); writes the tuned problem and its certificate.
#include <cmath>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "cli/commands.hpp"
#include "cli/common_options.hpp"
#include "helisynth/certificate.hpp"
#include "helisynth/error.hpp"
#include "helisynth/problem.hpp"
#include "helisynth/tune.hpp"
#include "formats/temp_file_guard.hpp"

namespace helisynth::cli {
namespace {

struct TuneOptions {
  std::string problem;
  std::vector<std::string> keys;
  std::vector<std::string> bounds;  // LO:HI per key
  TuneSettings settings;
  std::string output;
  std::string cert;
  bool json = false;
  bool quiet = false;
  double max_input_mb = default_max_input_mb();
};

double parse_number(const std::string& text, const std::string& what) {
  std::size_t used = 0;
  double v = 0.0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != text.size() || !std::isfinite(v)) {
    throw InputError("", what + ": '" + text + "' is not a finite number");
  }
  return v;
}

std::vector<TuneParam> parse_params(const TuneOptions& o) {
  if (o.bounds.size() != o.keys.size()) {
    throw InputError("", "--bounds has " + std::to_string(o.bounds.size()) + " ranges for " +
                             std::to_string(o.keys.size()) + " --params");
  }
  std::vector<TuneParam> params;
  for (std::size_t i = 0; i < o.keys.size(); ++i) {
    const std::string& b = o.bounds[i];
    const std::size_t colon = b.find(':');
    if (colon == std::string::npos) throw InputError("", "--bounds '" + b + "': expected LO:HI");
    params.push_back({o.keys[i], parse_number(b.substr(0, colon), "--bounds " + b),
                      parse_number(b.substr(colon + 1), "--bounds " + b)});
  }
  return params;
}

std::string vector_text(const std::vector<double>& x) {
  std::ostringstream out;
  out << std::setprecision(8) << "[";
  for (std::size_t i = 0; i < x.size(); ++i) out << (i ? ", " : "") << x[i];
  out << "]";
  return out.str();
}

std::string default_cert(const std::string& output) {
  std::string base = output;
  if (base.size() > 5 && base.compare(base.size() - 5, 5, ".json") == 0) base.resize(base.size() - 5);
  return base + ".cert.json";
}

int run_tune(const TuneOptions& o) {
  const std::string cert_path = o.cert.empty() ? default_cert(o.output) : o.cert;
  detail::check_outputs({{"-o", o.output}, {"--cert", cert_path}}, {{"problem", o.problem}});
  const Problem problem = load_problem_file(o.problem, input_limits(o.max_input_mb));
  const std::vector<TuneParam> params = parse_params(o);
  int count = 0;
  auto trace = [&](const TuneEvaluation& e, double best) {
    ++count;
    if (o.quiet) return;
    std::ostringstream line;
    line << std::setprecision(6) << "  eval " << std::setw(3) << count << "  x = " << vector_text(e.x);
    if (e.accepted) line << "  cost = " << e.cost;
    else line << "  rejected (" << e.reason << ")";
    line << "  best = " << best << "\n";
    std::cerr << line.str();
  };
  if (!o.quiet) {
    std::cerr << "helisynth tune: " << o.problem << ", cost " << enum_name(o.settings.cost) << ", "
              << enum_name(o.settings.algorithm) << ", at most " << o.settings.max_evals << " evaluations\n";
  }
  const TuneResult r = tune(problem.document, params, o.settings, trace);
  const TuneEvaluation& s = r.start_evaluation;
  if (!o.quiet) {
    std::ostringstream log;
    log << std::setprecision(6) << "  start " << vector_text(r.start) << ": "
        << (s.accepted ? "cost " + std::to_string(s.cost) : "rejected (" + s.reason + ")") << "\n"
        << "  stopped: " << r.stop_reason << " after " << r.trace.size() << " evaluations\n";
    std::cerr << log.str();
  }
  if (!r.found) {
    std::cerr << "tune: no evaluated point was accepted (every one had an infeasible LMI or a failed replay); "
                 "nothing written\n";
    return kExitNo;
  }
  write_file_atomically(o.output, r.tuned.dump(2) + "\n");
  write_file_atomically(cert_path, to_json(r.certificate).dump(2) + "\n");
  if (!o.quiet) {
    std::ostringstream log;
    log << std::setprecision(8) << "  best " << vector_text(r.x) << ": cost " << r.cost << "\n"
        << "  tuned problem: " << o.output << "\n  certificate: " << cert_path << "\n";
    std::cerr << log.str();
  }
  if (o.json) {
    nlohmann::json values = nlohmann::json::object();
    for (std::size_t i = 0; i < params.size(); ++i) values[params[i].key] = r.x[i];
    const nlohmann::json out = {{"values", values},
                                {"cost", r.cost},
                                {"start_cost", s.accepted ? nlohmann::json(s.cost) : nlohmann::json(nullptr)},
                                {"evaluations", r.trace.size()},
                                {"stop", r.stop_reason},
                                {"problem", o.output},
                                {"certificate", cert_path}};
    std::cout << out.dump() << "\n";
  }
  return kExitOk;
}

}  // namespace

void setup_tune(CLI::App& app, Runner& run) {
  auto o = std::make_shared<TuneOptions>();
  CLI::App* sub = app.add_subcommand(
      "tune",
      "Derivative-free tuning (NLopt) of controller or observer parameters against a closed-loop cost. Each\n"
      "evaluation sets the --params to a point, solves LMI (31), and replays the closed loop with the\n"
      "synthesised gains. A point is rejected when its problem is invalid, (31) is not strictly feasible, or\n"
      "the replay breaks a constraint, leaves the certified rate box or fails otherwise; the optimiser sees a\n"
      "graded penalty above every accepted cost (not an NLopt constraint: BOBYQA and Sbplx take bounds only),\n"
      "and the result is always the best accepted point. Deterministic: the same inputs give the same trace.\n"
      "Writes the tuned problem (-o) and its certificate (with the replay); the trace goes to stderr.\n\n"
      "  helisynth tune problems/certified.json --params controller.k1 --bounds 0.5:4 -o out/tuned.json\n"
      "  helisynth tune problems/certified.json --params controller.k1,controller.k2 --bounds 0.5:4,0.5:4 \\\n"
      "      --cost peak --algorithm bobyqa --max-evals 40 -o out/tuned.json\n\n"
      "Exit: 0 tuned, 1 no accepted point (nothing written), 2 bad input.");
  sub->add_option("problem", o->problem, "Problem file with a controller and a scenario")->required();
  sub->add_option("--params", o->keys,
                  "Dotted keys, comma-separated: controller.k1, controller.k2, lmi.lipschitz.rates (every element\n"
                  "set to the value), lmi.lipschitz.rates.2, ...")
      ->required()
      ->delimiter(',');
  sub->add_option("--bounds", o->bounds, "LO:HI for each key, comma-separated, in the order of --params")
      ->required()
      ->delimiter(',');
  enum_option<TuneCost>(sub->add_option(
      "--cost", o->settings.cost,
      "ise: integral of sum (e1_i/kb1_i)^2 dt (trapezoid on the scenario.step samples); peak: max |e1_i|/kb1_i;\n"
      "effort: max |u_i|; settling: first time from which every |e1_i| <= band kb1_i"))
      ->default_str("ise");
  enum_option<TuneAlgorithm>(sub->add_option("--algorithm", o->settings.algorithm,
                                             "NLopt's LN_SBPLX (simplex, default: robust to the penalty's jump), "
                                             "LN_BOBYQA or LN_COBYLA"))
      ->default_str("sbplx");
  sub->add_option("--max-evals", o->settings.max_evals, "Evaluations NLopt may ask for")->capture_default_str();
  sub->add_option("--seed", o->settings.seed, "NLopt's random seed")->capture_default_str();
  sub->add_option("--xtol", o->settings.xtol_rel, "Stop when a step changes every parameter by less (relative)")
      ->capture_default_str();
  sub->add_option("--start", o->settings.start,
                  "Start point, comma-separated (default: each key's value in the problem, clamped to its bounds)")
      ->delimiter(',');
  sub->add_option("--settling-band", o->settings.settling_band, "settling cost: band as a fraction of kb1")
      ->capture_default_str();
  enum_option<Integrator>(sub->add_option("--integrator", o->settings.simulation.integrator,
                                          "The replay's integrator (recorded in the certificate; verify re-runs it)"))
      ->default_str("dopri5");
  add_replay_tolerance_options(sub, o->settings.simulation.rtol, o->settings.simulation.atol,
                               "The replay's relative tolerance", "The replay's absolute tolerance");
  add_solver_options(sub, o->settings.solver);
  add_input_limit_option(sub, o->max_input_mb, "a problem file");
  sub->add_option("-o,--output", o->output, "Tuned problem to write")->required();
  sub->add_option("--cert", o->cert, "Its certificate (default: <output stem>.cert.json)");
  sub->add_flag("--json", o->json,
                "Print {\"values\",\"cost\",\"start_cost\",\"evaluations\",\"stop\",\"problem\",\"certificate\"} on stdout");
  sub->add_flag("-q,--quiet", o->quiet, "No trace on stderr");
  sub->callback([o, &run]() { run = [o]() { return run_tune(*o); }; });
}

}  // namespace helisynth::cli
