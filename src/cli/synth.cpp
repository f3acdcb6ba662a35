// helisynth synth: solve LMI (31) for a problem file and write its certificate.
#include <cstdint>
#include <iomanip>
#include <iostream>
#include <limits>
#include <memory>
#include <optional>
#include <sstream>

#include "commands.hpp"
#include "helisynth/certificate.hpp"
#include "helisynth/closed_loop.hpp"
#include "helisynth/error.hpp"
#include "helisynth/json.hpp"
#include "helisynth/problem.hpp"
#include "helisynth/solve.hpp"
#include "helisynth/synthesise.hpp"
#include "../temp_file_guard.hpp"

namespace helisynth::cli {
namespace {

struct SynthOptions {
  std::string problem;
  std::string output;
  std::optional<Objective> objective;  // unset: the problem's lmi.objective
  bool json = false;
  bool quiet = false;
  bool no_replay = false;
  double max_input_mb = static_cast<double>(kDefaultMaxInputBytes >> 20);
  SolverSettings solver;
};

std::string default_output(const std::string& problem) {
  std::string base = problem.substr(problem.find_last_of('/') + 1);
  if (base.size() > 5 && base.compare(base.size() - 5, 5, ".json") == 0) base.resize(base.size() - 5);
  return base + ".cert.json";
}

// The --json line (README: synth): what a script needs without parsing the certificate.
nlohmann::json synth_summary(const Certificate& cert, const std::string& certificate_path) {
  const bool feasible = cert.status == SolveStatus::Feasible;
  nlohmann::json lambda_max = nlohmann::json::object();
  for (std::size_t k = 0; k < cert.block_names.size(); ++k) lambda_max[cert.block_names[k]] = cert.lambda_max[k];
  return {{"status", cert.status},
          {"t", cert.t},
          {"L1", feasible ? nlohmann::json(cert.gains.L1) : nlohmann::json(nullptr)},
          {"L2", feasible ? nlohmann::json(cert.gains.L2) : nlohmann::json(nullptr)},
          {"gamma", cert.decision.gamma},
          {"epsilon", cert.decision.epsilon},
          {"M1", cert.lmi_data.M1},
          {"M2", cert.lmi_data.M2},
          {"lambda_max", lambda_max},
          {"reason", cert.solver.reason},
          {"iterations", cert.solver.newton_iterations},
          {"seconds", cert.solver.seconds},
          {"certificate", certificate_path}};
}

int run_synth(const SynthOptions& o) {
  ReadLimits limits;
  limits.max_bytes = static_cast<std::uintmax_t>(o.max_input_mb * 1048576.0);
  const std::string out = o.output.empty() ? default_output(o.problem) : o.output;
  detail::check_outputs({{"-o", out}}, {{"problem", o.problem}});
  const Problem problem = load_problem_file(o.problem, limits);
  SynthesisOptions options;
  options.objective = o.objective;
  options.solver = o.solver;
  options.replay = !o.no_replay;
  const Synthesis synthesis = synthesise(problem, options);
  const Lmi& lmi = synthesis.lmi;
  const SolveResult& res = synthesis.result;
  const Certificate& cert = synthesis.certificate;
  write_file_atomically(out, to_json(cert).dump(2) + "\n");

  if (!o.quiet) {
    std::ostringstream log;
    log << std::setprecision(6);
    log << "helisynth synth: " << (problem.name.empty() ? o.problem : problem.name) << "\n"
        << "  LMI (31): n = " << lmi.variables.n << ", " << lmi.variables.count << " variables, "
        << lmi.blocks.size() << " blocks, total size " << lmi.total_size() << "\n"
        << "  Lipschitz-type data: M1 = " << problem.lmi.M1 << ", M2 = " << problem.lmi.M2;
    if (problem.lmi.rate_box) {
      const Eigen::Vector3d& b = *problem.lmi.rate_box;
      log << " (from the airframe over |p| <= " << b(0) << ", |q| <= " << b(1) << ", |r| <= " << b(2)
          << " rad/s, rounded up)";
    }
    log << "\n"
        << "  status: " << to_string(res.status)
        << (res.status == SolveStatus::Inaccurate ? std::string(" (") + to_string(res.info.reason) + ")" : "")
        << "   t* = " << res.t;
    if (res.t_lower == std::numeric_limits<double>::lowest())
      log << "  (an upper bound; no dual bound: the path stopped off its centre)\n";
    else
      log << "  (dual bound " << res.t_lower << ")\n";
    log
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
      const SimulationSummary& r = *cert.replay;
      log << "  replay (" << to_string(problem.controller->law) << ", " << enum_name(r.integration.method)
          << ", " << r.integration.steps << " steps): "
          << (r.constraints_held ? "every constraint held" : "a constraint failed");
      if (r.failure) log << " at t = " << r.failure->time << " (" << r.failure->channel << "): " << r.failure->reason;
      log << "\n";
    }
    log << "  certificate: " << out << "\n";
    std::cerr << log.str();
  }
  if (o.json) std::cout << synth_summary(cert, out).dump() << "\n";
  switch (res.status) {
    case SolveStatus::Feasible:
      return kExitOk;
    case SolveStatus::Infeasible:
      return kExitNo;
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
  enum_option<Objective>(sub->add_option_function<Objective>(
      "--objective", [o](const Objective& objective) { o->objective = objective; },
      "feasibility (t*), max-decay (maximise gamma) or analytic-center; default: the problem's lmi.objective"));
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
  sub->add_flag("--no-reduce{false}", o->solver.reduce,
                "Solve the full n-channel LMI instead of its n = 1 symmetry reduction (same t*, same certificate checks)");
  enum_option<LinearSolver>(sub->add_option_function<LinearSolver>(
      "--linear-solver", [o](const LinearSolver& s) { o->solver.linear_solver = s; },
      "Ipopt's linear solver for the Newton steps: dense (LAPACK on the dense Hessian, default) or mumps "
      "(Ipopt's sparse solver; a second opinion, slower)"));
  sub->callback([o, &run]() { run = [o]() { return run_synth(*o); }; });
}

}  // namespace helisynth::cli
