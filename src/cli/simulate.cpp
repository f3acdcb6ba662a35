// `helisynth simulate PROBLEM [--cert CERT] [--law blf|quadratic] [--integrator dopri5|rk4]
//  [--rtol R] [--atol A] [--step H] [--max-steps N] [--csv FILE] [--json]`: replays the closed loop of MODEL.md sections
// 1-5 with certified or given observer gains and reports whether every constraint held.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include "cli/commands.hpp"
#include "cli/common_options.hpp"
#include "helisynth/certificate.hpp"
#include "helisynth/closed_loop.hpp"
#include "helisynth/error.hpp"
#include "helisynth/json.hpp"
#include "helisynth/problem.hpp"
#include "helisynth/solve.hpp"
#include "formats/temp_file_guard.hpp"

namespace helisynth::cli {
namespace {

constexpr double kRk4CheckRtol = 1e-6;
constexpr double kRk4CheckAtol = 1e-8;

struct SimulateOptions {
  std::string problem;
  std::string cert;
  std::optional<Law> law;  // unset: the problem's controller.law
  Integrator integrator = Integrator::Dopri5;
  double rtol = SimulationSettings{}.rtol;
  double atol = SimulationSettings{}.atol;
  bool rtol_given = false;
  bool atol_given = false;
  double step = 0.0;
  long max_steps = SimulationSettings{}.max_steps;
  double max_csv_mb = 2048;
  double max_input_mb = default_max_input_mb();
  std::string csv;
  bool json = false;
  bool quiet = false;
};

// Where the gains and the controller's eps1, eps2 come from.
struct ResolvedGains {
  Eigen::MatrixXd L1, L2;
  double eps1 = 1.0, eps2 = 1.0;
  std::string source;
};

// The certificate is read in full (schema and shapes); the verifier judges its numbers.
ResolvedGains gains_from_certificate(const std::string& file, const Problem& problem, const ReadLimits& limits) {
  const Certificate cert = load_certificate_file(file, limits);
  // A certificate of another problem is still replayable (that is how gains are compared
  // across scenarios), but not silently.
  if (cert.problem_sha256 != problem_digest(problem.document)) {
    std::cerr << "simulate: warning: " << file
              << " was issued for a different problem (problem_sha256 differs)\n";
  }
  // Only a feasibility certificate certifies gains; an infeasible one that carries some is
  // forged or broken, and verify rejects it.
  if (cert.status != SolveStatus::Feasible) {
    throw InputError("/status", std::string("the certificate claims \"") + to_string(cert.status) +
                                    "\", not \"feasible\": it certifies no gains to replay");
  }
  ResolvedGains g;
  g.L1 = cert.gains.L1;
  g.L2 = cert.gains.L2;
  // The solved eps1, eps2 when the LMI solved for them.
  g.eps1 = cert.decision.epsilon[0];
  g.eps2 = cert.decision.epsilon[1];
  g.source = "certificate " + file;
  return g;
}

ResolvedGains gains_from_problem(const Problem& problem) {
  if (!problem.gains) throw InputError("/gains", "problem has no gains; pass --cert");
  ResolvedGains g;
  g.L1 = problem.gains->L1;
  g.L2 = problem.gains->L2;
  for (std::size_t i = 0; i < 2; ++i) {
    if (problem.lmi.epsilon[i].free) {
      throw InputError("/lmi/epsilon/" + std::to_string(i),
                       "eps" + std::to_string(i + 1) +
                           " is a decision variable; pass --cert for its solved value");
    }
  }
  g.eps1 = problem.lmi.epsilon[0].value;
  g.eps2 = problem.lmi.epsilon[1].value;
  g.source = "problem gains";
  return g;
}

// Streams the trajectory to its output by the output policy (temp_file_guard.hpp): a regular
// file appears by rename only when complete, so a reader never sees a partial CSV.
class CsvWriter {
 public:
  CsvWriter(const std::string& path, const Eigen::Vector4d& kb1, const Eigen::Vector4d& kb2)
      : out_(path), kb1_(kb1), kb2_(kb2) {
    buffer_ =
        "t,h,phi,theta,psi,v,p,q,r,"
        "h_hat,phi_hat,theta_hat,psi_hat,v_hat,p_hat,q_hat,r_hat,"
        "hd,phid,thetad,psid,e1_h,e1_phi,e1_theta,e1_psi,e2_v,e2_p,e2_q,e2_r,"
        "u1,tau_x,tau_y,tau_z,Tm,"
        "kb1_h,kb1_phi,kb1_theta,kb1_psi,kb2_v,kb2_p,kb2_q,kb2_r\n";
  }

  void write(const Sample& s) {
    put(s.t, "%.17g");
    for (const Eigen::Vector4d* v : {&s.x1, &s.x2, &s.x1hat, &s.x2hat, &s.xd, &s.e1, &s.e2, &s.u}) {
      put(*v);
    }
    put(s.Tm, ",%.17g");
    put(kb1_);
    put(kb2_);
    buffer_ += '\n';
    if (buffer_.size() >= kFlushBytes) flush();
  }

  void commit() {
    flush();
    out_.commit();
  }

 private:
  static constexpr std::size_t kFlushBytes = 1 << 16;

  void flush() {
    out_.write(buffer_);
    buffer_.clear();
  }
  void put(double x, const char* format) {
    char text[40];
    const int n = std::snprintf(text, sizeof text, format, x);
    buffer_.append(text, static_cast<std::size_t>(n));
  }
  void put(const Eigen::Vector4d& v) {
    for (Eigen::Index i = 0; i < 4; ++i) put(v(i), ",%.17g");
  }

  detail::OutputFile out_;
  Eigen::Vector4d kb1_, kb2_;
  std::string buffer_;
};

std::string vec_text(const Eigen::Vector4d& v) {
  char buf[128];
  std::snprintf(buf, sizeof buf, "(%.4g, %.4g, %.4g, %.4g)", v(0), v(1), v(2), v(3));
  return buf;
}

void print_human(std::ostream& os, const SimulationSummary& s, const SimulationSettings& set,
                 const ResolvedGains& g) {
  const IntegrationInfo& in = s.integration;
  os << "simulate: law " << enum_name(set.law) << ", gains from " << g.source
     << ", eps1 = " << g.eps1 << ", eps2 = " << g.eps2 << "\n";
  os << "  integrator " << enum_name(in.method) << " (rtol " << in.rtol << ", atol " << in.atol;
  if (in.method == Integrator::Rk4) os << ", step " << in.step;
  os << "): " << in.steps << " steps, " << in.rejected_steps
     << " rejected, largest error estimate " << in.max_error_estimate << " of the tolerance\n";
  os << "  t_end " << s.t_end << " s, " << s.samples << " samples\n";
  os << "  max |e1|/kb1 (h, phi, theta, psi) " << vec_text(s.max_e1_ratio) << "\n";
  os << "  max |e2|/kb2 (v, p, q, r)         " << vec_text(s.max_e2_ratio) << "\n";
  os << "  max |u| (u1, tau_x, tau_y, tau_z) " << vec_text(s.max_abs_u) << "\n";
  os << "  final |e1| " << vec_text(s.final_abs_e1) << ", final |x2 - x2hat| "
     << vec_text(s.final_abs_x2til) << "\n";
  os << "  max |F|^2 / (M1 |x1til|^2 + M2 |x2til|^2) " << s.max_lipschitz_ratio << "\n";
  if (s.max_rate_ratio.any()) {
    os << "  max |w|/rate box (p, q, r) over x2, x2hat (" << s.max_rate_ratio(0) << ", "
       << s.max_rate_ratio(1) << ", " << s.max_rate_ratio(2) << ")\n";
  }
  if (s.failure) {
    os << "  failure at t = " << s.failure->time << " s"
       << (s.failure->channel.empty() ? std::string() : ", channel " + s.failure->channel)
       << ": " << s.failure->reason << "\n";
  }
  if (!decided(s)) {
    os << "no verdict: the integration could not deliver the accuracy asked for\n";
  } else {
    os << (s.constraints_held ? "constraints held over the whole horizon\n"
                              : "constraints NOT held\n");
  }
}

int run_simulate(const SimulateOptions& opt) {
  const ReadLimits limits = input_limits(opt.max_input_mb);
  detail::check_outputs({{"--csv", opt.csv}}, {{"problem", opt.problem}, {"--cert", opt.cert}});
  const Problem problem = load_problem_file(opt.problem, limits);
  const ResolvedGains g = opt.cert.empty() ? gains_from_problem(problem)
                                           : gains_from_certificate(opt.cert, problem, limits);
  const ClosedLoopSpec spec = make_closed_loop_spec(problem, g.L1, g.L2, g.eps1, g.eps2);

  SimulationSettings set;
  set.law = opt.law.value_or(spec.controller.law);
  set.integrator = opt.integrator;
  set.rtol = opt.rtol;
  set.atol = opt.atol;
  if (set.integrator == Integrator::Rk4) {
    // rk4's tolerances only check its fixed steps; unless given, they are the loosest ones
    // verify accepts rather than dopri5's step control.
    if (!opt.rtol_given) set.rtol = kRk4CheckRtol;
    if (!opt.atol_given) set.atol = kRk4CheckAtol;
  }
  set.step = opt.step;
  set.max_steps = opt.max_steps;

  // The CSV has one row per sample (about 42 numbers of up to 24 characters): refuse, before
  // writing anything, a file far larger than anyone plots.
  const double step = set.integrator == Integrator::Rk4 && set.step > 0 ? set.step : spec.scenario.step;
  const double rows = std::floor(spec.scenario.horizon / step) + 2;
  const double estimated_mb = rows * 42 * 24 / 1e6;
  if (!opt.csv.empty() && estimated_mb > opt.max_csv_mb) {
    throw InputError("/scenario/step", "the CSV would have " + std::to_string(static_cast<long long>(rows)) +
                                           " rows, up to " + std::to_string(static_cast<long long>(estimated_mb)) +
                                           " MB, above --max-csv-mb " + std::to_string(static_cast<long long>(opt.max_csv_mb)) +
                                           "; use a larger scenario.step or raise the limit");
  }

  std::optional<CsvWriter> csv;
  if (!opt.csv.empty()) csv.emplace(opt.csv, spec.controller.kb1, spec.controller.kb2);
  std::function<void(const Sample&)> on_sample;
  if (csv) on_sample = [&csv](const Sample& s) { csv->write(s); };
  const SimulationSummary summary = simulate(spec, set, on_sample);
  if (csv) csv->commit();

  if (!opt.quiet) print_human(std::cerr, summary, set, g);
  if (opt.json) std::cout << to_json(summary).dump(2) << std::endl;
  if (!decided(summary)) return kExitNumerical;
  return summary.constraints_held ? kExitOk : kExitNo;
}

}  // namespace

void setup_simulate(CLI::App& app, Runner& run) {
  auto opt = std::make_shared<SimulateOptions>();
  CLI::App* sub = app.add_subcommand(
      "simulate",
      "Replay the closed loop (plant, observer, controller) and check every constraint.\n"
      "The default integrator is Boost.Odeint's adaptive Dormand-Prince 5(4): every accepted step\n"
      "and every sample (scenario.step apart) is checked, and a crossing is located on the dense\n"
      "output, so the verdict does not depend on scenario.step. With lmi.lipschitz the body rates\n"
      "of x2 and x2hat must also stay in the certified box.\n"
      "Exit: 0 every constraint held, 1 a constraint failed or the run left a domain, 2 bad input,\n"
      "3 no verdict (rk4 step too large for its error estimate, or the step limit).");
  sub->add_option("PROBLEM", opt->problem, "problem file (JSON)")->required();
  sub->add_option("--cert", opt->cert,
                  "certificate whose gains L1, L2 and eps1, eps2 to use (default: the "
                  "problem's gains and fixed eps)");
  enum_option<Law>(sub->add_option_function<Law>(
      "--law", [opt](const Law& law) { opt->law = law; },
      "controller law (default: the problem's controller.law)"));
  enum_option<Integrator>(sub->add_option(
      "--integrator", opt->integrator,
      "dopri5: adaptive, error-controlled (default); rk4: fixed step (scenario.step or\n"
      "--step), refused (exit 3) where its step-doubling error estimate exceeds the tolerance"))
      ->default_str(enum_name(opt->integrator));
  add_replay_tolerance_options(sub, opt->rtol, opt->atol,
                               "relative tolerance of dopri5's step control (rk4's step check: 1e-6)",
                               "absolute tolerance of dopri5's step control (rk4's step check: 1e-8)",
                               [opt](const std::string& which) { (which == "rtol" ? opt->rtol_given : opt->atol_given) = true; });
  sub->add_option("--step", opt->step, "rk4's fixed step in s (default: scenario.step)")
      ->check(CLI::PositiveNumber);
  sub->add_option("--max-steps", opt->max_steps,
                  "accepted steps after which the run stops without a verdict (exit 3)")
      ->check(CLI::Range(1L, 1000000000L))
      ->capture_default_str();
  add_input_limit_option(sub, opt->max_input_mb, "a problem or certificate file");
  sub->add_option("--max-csv-mb", opt->max_csv_mb, "refuse a --csv larger than this estimate")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  sub->add_option("--csv", opt->csv, "write the trajectory, one row per sample (scenario.step apart), to FILE");
  sub->add_flag("--json", opt->json, "print the summary as JSON on stdout");
  sub->add_flag("-q,--quiet", opt->quiet, "no log on stderr (warnings and errors still print; the exit code says the verdict)");
  sub->callback([opt, &run]() { run = [opt]() { return run_simulate(*opt); }; });
}

}  // namespace helisynth::cli
