// helisynth synth: solve LMI (31) for a problem file and write its certificate.
#include <cstdint>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <limits>
#include <memory>
#include <optional>
#include <sstream>

#include "cli/commands.hpp"
#include "cli/common_options.hpp"
#include "helisynth/certificate.hpp"
#include "helisynth/closed_loop.hpp"
#include "helisynth/envelope.hpp"
#include "helisynth/error.hpp"
#include "helisynth/json.hpp"
#include "helisynth/problem.hpp"
#include "helisynth/solve.hpp"
#include "helisynth/synthesise.hpp"
#include "formats/temp_file_guard.hpp"

namespace helisynth::cli {
namespace {

struct SynthOptions {
  std::string problem;
  std::string output;
  std::optional<Objective> objective;  // unset: the problem's lmi.objective
  bool json = false;
  bool quiet = false;
  bool no_replay = false;
  double max_input_mb = default_max_input_mb();
  SolverSettings solver;
};

std::string default_output(const std::string& problem) {
  std::string base = problem.substr(problem.find_last_of('/') + 1);
  if (base.size() > 5 && base.compare(base.size() - 5, 5, ".json") == 0) base.resize(base.size() - 5);
  return base + ".cert.json";
}

// How to recover from an infeasible domain problem: the largest box of the same shape for the
// rate box (attitude box fixed) and for the attitude box (rate box fixed), each by bisection
// on the sign of t* over [kHintLo, 1] times the given box.
constexpr double kHintLo = 1e-3;

struct Hint {
  std::optional<LargestScale> rates, attitude;
};

Hint recovery_hint(const Problem& problem, const SolverSettings& solver) {
  Hint h;
  ScaleSearchSettings settings;
  settings.solver = solver;
  if (problem.lmi.rate_box) h.rates = largest_scale(problem.document, "lmi.lipschitz.rates", kHintLo, 1.0, settings);
  if (problem.lmi.attitude_box) {
    h.attitude = largest_scale(problem.document, "lmi.lipschitz.attitude", kHintLo, 1.0, settings);
  }
  return h;
}

nlohmann::json to_json(const std::optional<LargestScale>& s) {
  if (!s) return nullptr;
  return {{"scale", s->found ? nlohmann::json(s->scale_lo) : nlohmann::json(nullptr)},
          {"values", s->values},
          {"t", s->found ? nlohmann::json(s->t_lo) : nlohmann::json(nullptr)}};
}

std::string hint_line(const char* box, const char* fixed, const std::optional<LargestScale>& s) {
  if (!s) return "";
  std::ostringstream line;
  line << std::setprecision(6) << "  hint: ";
  if (!s->found) {
    line << "no " << box << " of this shape is certifiable (none down to " << kHintLo << " x the given one, "
         << fixed << " fixed)\n";
    return line.str();
  }
  line << "the largest certifiable " << box << " of this shape (" << fixed << " fixed) is " << s->scale_lo
       << " x the given one: [";
  for (std::size_t i = 0; i < s->values.size(); ++i) line << (i ? ", " : "") << s->values[i].get<double>();
  line << "] (t* = " << s->t_lo << ")\n";
  return line.str();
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
          {"epsilon", std::vector<double>(cert.decision.epsilon.begin(),
                                          cert.decision.epsilon.begin() + cert.epsilon_count)},
          {"form", cert.lmi_data.form},
          {"M1", cert.lmi_data.M1},
          {"M2", cert.lmi_data.M2},
          {"delta", cert.lmi_data.form == LmiForm::Sound ? nlohmann::json(cert.lmi_data.delta) : nlohmann::json(nullptr)},
          {"replay", cert.replay ? to_json(*cert.replay) : nlohmann::json(nullptr)},
          {"lambda_max", lambda_max},
          {"reason", cert.solver.reason},
          {"iterations", cert.solver.newton_iterations},
          {"seconds", cert.solver.seconds},
          {"certificate", certificate_path}};
}

// What the LMI's form proves, in one log line (MODEL.md 4, 4b).
std::string form_line(const LmiParams& p) {
  std::ostringstream line;
  line << std::setprecision(6);
  if (p.form == LmiForm::Paper) {
    line << "  form: paper ((31) derived with f1(x1) = I): the observer-error bound is not proven away from "
            "zero roll and pitch (add lmi.lipschitz.attitude for the sound form)\n";
  } else if (p.attitude_box) {
    line << "  form: sound (MODEL.md 4b), delta = " << p.delta << " >= |H(Omega) - I|_2 over |phi| <= "
         << (*p.attitude_box)(0) << ", |theta| <= " << (*p.attitude_box)(1) << " rad (rounded up)\n";
  } else {
    line << "  form: sound (MODEL.md 4b), typed-in delta = " << p.delta << "\n";
  }
  if (p.rate_bound == RateBound::Polytopic) {
    line << "  rate bound: polytopic (MODEL.md 4c): 64 vertex blocks, eps3 and eps4 unused; solved in full "
            "(D_v couples the channels: no n = 1 symmetry reduction), phase 1 by the primal-dual method\n";
  }
  if (p.decay_rate > 0.0) line << "  decay rate alpha = " << p.decay_rate << " (V3' <= -2 alpha V3 is required)\n";
  return line.str();
}

std::string replay_line(const Problem& problem, const SimulationSummary& r) {
  std::ostringstream line;
  line << std::setprecision(6);
  line << "  replay (" << to_string(problem.controller->law) << ", " << enum_name(r.integration.method) << ", "
       << r.integration.steps << " steps): ";
  if (r.constraints_held) {
    line << "every constraint held";
    if (problem.lmi.rate_box) {
      line << (problem.lmi.attitude_box ? "; x1 stayed in the attitude box, x2 and x2hat in the rate box"
                                        : "; x2 and x2hat stayed in the rate box");
    }
  } else {
    line << (!r.failure                                  ? "a constraint failed"
             : r.failure->kind == FailureKind::Domain   ? "left the certified domain"
             : r.failure->kind == FailureKind::Actuator ? "an actuator limit was exceeded"
                                                        : "a constraint failed");
    if (r.failure) line << " at t = " << r.failure->time << " (" << r.failure->channel << "): " << r.failure->reason;
  }
  line << "\n";
  if (r.empirical) line << "  " << empirical_note() << "\n";
  if (!r.constraints_held) {
    line << "  the LMI is feasible but the replay failed (exit 4): the certificate is written for inspection; "
            "verify will reject it\n";
  }
  return line.str();
}

int run_synth(const SynthOptions& o) {
  const ReadLimits limits = input_limits(o.max_input_mb);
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

  std::optional<Hint> hint;
  if (res.status == SolveStatus::Infeasible && problem.lmi.rate_box) hint = recovery_hint(problem, o.solver);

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
    log << "\n" << form_line(problem.lmi)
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
      for (int i = 0; i < cert.epsilon_count; ++i) {
        const double e = cert.decision.epsilon[static_cast<std::size_t>(i)];
        log << (i ? ", " : "");
        if (std::isnan(e)) log << "null"; else log << e;
      }
      log << "]\n  L1 =\n" << cert.gains.L1 << "\n  L2 =\n" << cert.gains.L2 << "\n";
    }
    if (res.status == SolveStatus::Infeasible)
      log << "  infeasible within radius " << problem.lmi.radius << ": no strictly feasible point with |x|_2 <= "
          << problem.lmi.radius << " (t* > 0 there; the LMI may be feasible outside); the certificate carries the "
             "dual matrices Z_k\n";
    if (hint) {
      log << hint_line("rate box", problem.lmi.attitude_box ? "attitude box" : "the rest of the problem", hint->rates)
          << hint_line("attitude box", "rate box", hint->attitude);
    }
    if (cert.replay) log << replay_line(problem, *cert.replay);
    log << "  certificate: " << out << "\n";
    std::cerr << log.str();
  }
  if (o.json) {
    nlohmann::json summary = synth_summary(cert, out);
    summary["hint"] = hint ? nlohmann::json{{"rates", to_json(hint->rates)}, {"attitude", to_json(hint->attitude)}}
                           : nlohmann::json(nullptr);
    std::cout << summary.dump() << "\n";
  }
  switch (res.status) {
    case SolveStatus::Feasible:
      return cert.replay && !cert.replay->constraints_held ? kExitReplayFailed : kExitOk;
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
      "The problem's lmi.form says which LMI: 'sound' (MODEL.md 4b, with an attitude box) proves the\n"
      "observer-error bound inside the certified boxes; 'paper' is (31) as printed, derived with f1(x1) = I.\n"
      "Exit: 0 feasible (and the replay, if any, held), 1 infeasible (certificate holds the dual proof),\n"
      "2 bad input, 3 inaccurate, 4 LMI feasible but the replay failed (certificate written), 5 internal error.");
  sub->add_option("problem", o->problem, "Problem file (schemas/problem.schema.json)")->required();
  sub->add_option("-o,--output", o->output, "Certificate to write (default: <problem stem>.cert.json)");
  enum_option<Objective>(sub->add_option_function<Objective>(
      "--objective", [o](const Objective& objective) { o->objective = objective; },
      "feasibility (t*), max-decay (maximise gamma, the margin of V3' in Theorem 1: not the observer's decay\n"
      "rate alpha, which is lmi.decay_rate) or analytic-center; default: the problem's lmi.objective"));
  sub->add_flag("--json", o->json, "Print a JSON summary on stdout");
  sub->add_flag("-q,--quiet", o->quiet, "No log on stderr");
  sub->add_flag("--no-replay", o->no_replay, "Do not replay the closed loop");
  add_solver_options(sub, o->solver);
  add_input_limit_option(sub, o->max_input_mb, "a problem file");
  sub->callback([o, &run]() { run = [o]() { return run_synth(*o); }; });
}

}  // namespace helisynth::cli
