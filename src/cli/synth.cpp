// helisynth synth: solve LMI (31) for a problem file and write its certificate.
#include <cstdint>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>

#include "commands.hpp"
#include "helisynth/certificate.hpp"
#include "helisynth/closed_loop.hpp"
#include "helisynth/error.hpp"
#include "helisynth/problem.hpp"
#include "helisynth/solve.hpp"

namespace helisynth::cli {
namespace {

struct SynthOptions {
  std::string problem;
  std::string output;
  std::string objective;  // empty: the problem's
  bool json = false;
  bool quiet = false;
  bool no_replay = false;
  double max_input_mb = static_cast<double>(kDefaultMaxInputBytes >> 20);
  SolverSettings solver;
};

Objective parse_objective(const std::string& s) {
  if (s == "feasibility") return Objective::Feasibility;
  if (s == "max-decay") return Objective::MaxDecay;
  if (s == "analytic-center") return Objective::AnalyticCenter;
  throw InputError("", "--objective must be feasibility, max-decay or analytic-center");
}

std::string default_output(const std::string& problem) {
  std::string base = problem.substr(problem.find_last_of('/') + 1);
  if (base.size() > 5 && base.compare(base.size() - 5, 5, ".json") == 0) base.resize(base.size() - 5);
  return base + ".cert.json";
}

int run_synth(const SynthOptions& o) {
  ReadLimits limits;
  limits.max_bytes = static_cast<std::uintmax_t>(o.max_input_mb * 1048576.0);
  const Problem problem = load_problem_file(o.problem, limits);
  const Objective objective = o.objective.empty() ? problem.lmi.objective : parse_objective(o.objective);
  const Lmi lmi = build_lmi(problem.lmi);
  const SolveResult res = solve_lmi(lmi, objective, o.solver);

  const Certificate cert = make_certificate(problem, lmi, objective, res, !o.no_replay);
  const std::string out = o.output.empty() ? default_output(o.problem) : o.output;
  write_file_atomically(out, to_json(cert).dump(2) + "\n");

  if (!o.quiet) {
    std::ostringstream log;
    log << std::setprecision(6);
    log << "helisynth synth: " << (problem.name.empty() ? o.problem : problem.name) << "\n"
        << "  LMI (31): n = " << lmi.layout.n << ", " << lmi.layout.count << " variables, "
        << lmi.blocks.size() << " blocks, total size " << lmi.total_size() << "\n"
        << "  status: " << to_string(res.status) << "   t* = " << res.t << "  (dual bound " << res.t_lower
        << ")\n"
        << "  solver: " << res.info.outer_iterations << " centring steps, " << res.info.newton_iterations
        << " Newton iterations (" << res.info.engine << "), gap " << res.info.gap << ", "
        << res.info.seconds * 1e3 << " ms: " << res.info.message << "\n";
    if (res.status == SolveStatus::Feasible) {
      log << "  gamma = " << res.gamma << ", eps = [";
      for (std::size_t i = 0; i < 6; ++i) log << (i ? ", " : "") << cert.decision.epsilon[i];
      log << "]\n  L1 =\n" << cert.gains.L1 << "\n  L2 =\n" << cert.gains.L2 << "\n";
    }
    if (res.status == SolveStatus::Infeasible)
      log << "  infeasible within radius " << problem.lmi.radius << ": no strictly feasible point with |x|_2 <= "
          << problem.lmi.radius << " (t* > 0 there; the LMI may be feasible outside); the certificate carries the "
             "dual matrices Z_k\n";
    if (cert.replay) {
      const nlohmann::json& r = *cert.replay;
      log << "  replay (" << to_string(problem.controller->law) << "): "
          << (r.at("constraints_held").get<bool>() ? "every constraint held" : "a constraint failed");
      if (!r.at("failure").is_null())
        log << " at t = " << r["failure"]["time"].get<double>() << " (" << r["failure"]["channel"].get<std::string>()
            << "): " << r["failure"]["reason"].get<std::string>();
      log << "\n";
    }
    log << "  certificate: " << out << "\n";
    std::cerr << log.str();
  }
  if (o.json) {
    nlohmann::json s;
    s["status"] = to_string(res.status);
    s["t"] = res.t;
    s["L1"] = res.status == SolveStatus::Feasible ? matrix_to_json(cert.gains.L1) : nlohmann::json(nullptr);
    s["L2"] = res.status == SolveStatus::Feasible ? matrix_to_json(cert.gains.L2) : nlohmann::json(nullptr);
    s["gamma"] = res.gamma;
    s["epsilon"] = std::vector<double>(cert.decision.epsilon.begin(), cert.decision.epsilon.end());
    nlohmann::json lm;
    for (std::size_t k = 0; k < lmi.blocks.size(); ++k) lm[lmi.blocks[k].name] = res.lambda_max[k];
    s["lambda_max"] = lm;
    s["iterations"] = res.info.newton_iterations;
    s["seconds"] = res.info.seconds;
    s["certificate"] = out;
    std::cout << s.dump() << "\n";
  }
  switch (res.status) {
    case SolveStatus::Feasible:
      return kExitOk;
    case SolveStatus::Infeasible:
      return kExitNegative;
    case SolveStatus::Inaccurate:
      return kExitNumerical;
  }
  return kExitNumerical;
}

}  // namespace

void setup_synth(CLI::App& app, Runner& run) {
  auto o = std::make_shared<SynthOptions>();
  CLI::App* sub = app.add_subcommand(
      "synth",
      "Solve LMI (31) for PROBLEM with the log-det barrier method (feasp semantics: minimise t with every\n"
      "block <= t I; strictly feasible iff t* < 0), extract L1 = P1^-1 X, L2 = P3^-1 Y^T, replay the closed\n"
      "loop when the problem has a scenario, and write the certificate.\n"
      "Exit: 0 feasible, 1 infeasible (certificate holds the dual proof), 2 bad input, 3 inaccurate.");
  sub->add_option("problem", o->problem, "Problem file (schemas/problem.schema.json)")->required();
  sub->add_option("-o,--output", o->output, "Certificate to write (default: <problem stem>.cert.json)");
  sub->add_option("--objective", o->objective,
                  "feasibility (t*), max-decay (maximise gamma) or analytic-center; default: the problem's lmi.objective")
      ->check(CLI::IsMember({"feasibility", "max-decay", "analytic-center"}));
  sub->add_flag("--json", o->json, "Print a JSON summary on stdout");
  sub->add_flag("-q,--quiet", o->quiet, "No log on stderr");
  sub->add_flag("--no-replay", o->no_replay, "Do not replay the closed loop");
  sub->add_option("--gap-tol", o->solver.gap_tol, "Stop when the duality gap m*mu <= gap-tol * max(1,|t|)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  sub->add_option("--max-input-mb", o->max_input_mb, "Refuse a problem file larger than this many MiB")
      ->capture_default_str()
      ->check(CLI::Range(1e-6, 1e6));
  sub->add_flag("--verbose-ipopt", o->solver.verbose, "Show Ipopt's iteration log (stderr)");
  sub->callback([o, &run]() { run = [o]() { return run_synth(*o); }; });
}

}  // namespace helisynth::cli
