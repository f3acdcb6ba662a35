// `helisynth simulate PROBLEM [--cert CERT] [--law blf|quadratic] [--integrator rk4|dopri5]
//  [--rtol R] [--atol A] [--csv FILE] [--json]`: replays the closed loop of MODEL.md sections
// 1-5 with certified or given observer gains and reports whether every constraint held.
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "helisynth/closed_loop.hpp"
#include "helisynth/error.hpp"
#include "helisynth/problem.hpp"
#include "../temp_file_guard.hpp"

namespace helisynth::cli {
namespace {

struct SimulateOptions {
  std::string problem;
  std::string cert;
  std::string law;  // empty: the problem's controller.law
  std::string integrator = "rk4";
  double rtol = SimulationSettings{}.rtol;
  double atol = SimulationSettings{}.atol;
  std::string csv;
  bool json = false;
};

// Where the gains and the controller's eps1, eps2 come from.
struct ResolvedGains {
  Eigen::MatrixXd L1, L2;
  double eps1 = 1.0, eps2 = 1.0;
  std::string source;
};

Eigen::MatrixXd matrix_from_json(const nlohmann::json& j, const std::string& path) {
  if (!j.is_array() || j.empty()) throw InputError(path, "must be a non-empty array of rows");
  const auto rows = static_cast<Eigen::Index>(j.size());
  if (!j[0].is_array()) throw InputError(path + "/0", "must be an array of numbers");
  const auto cols = static_cast<Eigen::Index>(j[0].size());
  Eigen::MatrixXd M(rows, cols);
  for (Eigen::Index i = 0; i < rows; ++i) {
    const nlohmann::json& row = j[static_cast<std::size_t>(i)];
    const std::string row_path = path + "/" + std::to_string(i);
    if (!row.is_array() || static_cast<Eigen::Index>(row.size()) != cols) {
      throw InputError(row_path, "must be an array of " + std::to_string(cols) + " numbers");
    }
    for (Eigen::Index k = 0; k < cols; ++k) {
      const nlohmann::json& v = row[static_cast<std::size_t>(k)];
      if (!v.is_number()) throw InputError(row_path + "/" + std::to_string(k), "must be a number");
      M(i, k) = v.get<double>();
    }
  }
  return M;
}

const nlohmann::json& member(const nlohmann::json& j, const char* key, const std::string& path) {
  if (!j.is_object()) throw InputError(path, "must be an object");
  const auto it = j.find(key);
  if (it == j.end()) {
    throw InputError(path + "/" + key, "missing in the certificate");
  }
  return *it;
}

// Only the part of the certificate the replay needs: "gains" and "variables.epsilon"
// (the solved eps when the LMI solved for them). The verifier checks the rest.
ResolvedGains gains_from_certificate(const std::string& file, const Problem& problem) {
  const nlohmann::json cert = read_json_file(file);
  // A certificate of another problem is still replayable (that is how gains are compared
  // across scenarios), but not silently.
  const auto digest = cert.find("problem_sha256");
  if (digest != cert.end() && digest->is_string() &&
      *digest != problem_digest(problem.document)) {
    std::cerr << "simulate: warning: " << file
              << " was issued for a different problem (problem_sha256 differs)\n";
  }
  // Only a feasibility certificate certifies gains; an infeasible one that carries some is
  // forged or broken, and verify rejects it.
  const auto status = cert.find("status");
  if (status != cert.end() && *status != "feasible") {
    throw InputError("/status", "the certificate claims " + status->dump() +
                                    ", not \"feasible\": it certifies no gains to replay");
  }
  const nlohmann::json& gains = member(cert, "gains", "");
  if (gains.is_null()) {
    throw InputError("/gains", "the certificate carries no gains (an infeasible result); "
                               "there is nothing to replay");
  }
  ResolvedGains g;
  g.L1 = matrix_from_json(member(gains, "L1", "/gains"), "/gains/L1");
  g.L2 = matrix_from_json(member(gains, "L2", "/gains"), "/gains/L2");
  const nlohmann::json& eps = member(member(cert, "variables", ""), "epsilon", "/variables");
  if (!eps.is_array() || eps.size() != 6) {
    throw InputError("/variables/epsilon", "must be an array of 6 numbers");
  }
  for (std::size_t i = 0; i < 2; ++i) {
    if (!eps[i].is_number()) {
      throw InputError("/variables/epsilon/" + std::to_string(i), "must be a number");
    }
  }
  g.eps1 = eps[0].get<double>();
  g.eps2 = eps[1].get<double>();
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

// Streams the trajectory to a temporary file beside `path` and renames it into place only
// when complete, so a reader never sees a partial CSV.
class CsvWriter {
 public:
  CsvWriter(std::string path, const Eigen::Vector4d& kb1, const Eigen::Vector4d& kb2)
      : path_(std::move(path)), kb1_(kb1), kb2_(kb2) {
    // The name is chosen here rather than by mkstemp so that the guard is registered before
    // the file exists: a SIGINT or SIGTERM at any moment leaves no temporary file behind.
    std::random_device rd;
    int fd = -1;
    int error = EEXIST;
    for (int attempt = 0; attempt < 16 && fd < 0 && error == EEXIST; ++attempt) {
      tmp_ = path_ + ".tmp." + std::to_string(getpid()) + "-" + std::to_string(rd());
      guard_.reset();
      guard_.emplace(tmp_);
      fd = ::open(tmp_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
      error = fd < 0 ? errno : 0;
    }
    if (fd < 0) {
      throw InputError("", "cannot write " + path_ + ": cannot create " + tmp_ + ": " +
                               std::strerror(error));
    }
    file_ = fdopen(fd, "w");
    if (file_ == nullptr) {
      const int error = errno;
      ::close(fd);
      std::remove(tmp_.c_str());
      throw InputError("", "cannot write " + path_ + ": " + std::strerror(error));
    }
    std::fputs(
        "t,h,phi,theta,psi,v,p,q,r,"
        "h_hat,phi_hat,theta_hat,psi_hat,v_hat,p_hat,q_hat,r_hat,"
        "hd,phid,thetad,psid,e1_h,e1_phi,e1_theta,e1_psi,e2_v,e2_p,e2_q,e2_r,"
        "u1,tau_x,tau_y,tau_z,Tm,"
        "kb1_h,kb1_phi,kb1_theta,kb1_psi,kb2_v,kb2_p,kb2_q,kb2_r\n",
        file_);
  }
  CsvWriter(const CsvWriter&) = delete;
  CsvWriter& operator=(const CsvWriter&) = delete;

  ~CsvWriter() {
    if (file_ != nullptr) std::fclose(file_);
    if (!committed_) std::remove(tmp_.c_str());
  }

  void write(const Sample& s) {
    std::fprintf(file_, "%.17g", s.t);
    for (const Eigen::Vector4d* v : {&s.x1, &s.x2, &s.x1hat, &s.x2hat, &s.xd, &s.e1, &s.e2, &s.u}) {
      put(*v);
    }
    std::fprintf(file_, ",%.17g", s.Tm);
    put(kb1_);
    put(kb2_);
    std::fputc('\n', file_);
  }

  void commit() {
    errno = 0;
    const bool ok = std::ferror(file_) == 0 && std::fflush(file_) == 0 && fsync(fileno(file_)) == 0;
    int error = errno;
    const int close_rc = std::fclose(file_);
    if (close_rc != 0 && error == 0) error = errno;
    file_ = nullptr;
    if (!ok || close_rc != 0) {
      throw InputError("", "cannot write " + path_ + ": " +
                               (error != 0 ? std::strerror(error) : "write error"));
    }
    if (std::rename(tmp_.c_str(), path_.c_str()) != 0) {
      throw InputError("", "cannot write " + path_ + ": cannot rename " + tmp_ + " to it: " +
                               std::strerror(errno));
    }
    committed_ = true;
  }

 private:
  void put(const Eigen::Vector4d& v) {
    std::fprintf(file_, ",%.17g,%.17g,%.17g,%.17g", v(0), v(1), v(2), v(3));
  }

  std::string path_, tmp_;
  Eigen::Vector4d kb1_, kb2_;
  std::FILE* file_ = nullptr;
  bool committed_ = false;
  std::optional<detail::TempFileGuard> guard_;  // released after the destructor removed tmp_
};

std::string vec_text(const Eigen::Vector4d& v) {
  char buf[128];
  std::snprintf(buf, sizeof buf, "(%.4g, %.4g, %.4g, %.4g)", v(0), v(1), v(2), v(3));
  return buf;
}

void print_human(std::ostream& os, const SimulationSummary& s, const SimulationSettings& set,
                 const ResolvedGains& g) {
  os << "simulate: law " << to_string(set.law) << ", integrator "
     << (set.integrator == Integrator::Rk4 ? "rk4" : "dopri5") << ", gains from " << g.source
     << ", eps1 = " << g.eps1 << ", eps2 = " << g.eps2 << "\n";
  os << "  t_end " << s.t_end << " s after " << s.steps << " steps\n";
  os << "  max |e1|/kb1 (h, phi, theta, psi) " << vec_text(s.max_e1_ratio) << "\n";
  os << "  max |e2|/kb2 (v, p, q, r)         " << vec_text(s.max_e2_ratio) << "\n";
  os << "  max |u| (u1, tau_x, tau_y, tau_z) " << vec_text(s.max_abs_u) << "\n";
  os << "  final |e1| " << vec_text(s.final_abs_e1) << ", final |x2 - x2hat| "
     << vec_text(s.final_abs_x2til) << "\n";
  if (s.failure) {
    os << "  failure at t = " << s.failure->time << " s"
       << (s.failure->channel.empty() ? std::string() : ", channel " + s.failure->channel)
       << ": " << s.failure->reason << "\n";
  }
  os << (s.constraints_held ? "constraints held over the whole horizon\n"
                            : "constraints NOT held\n");
}

int run_simulate(const SimulateOptions& opt) {
  const Problem problem = load_problem_file(opt.problem);
  const ResolvedGains g = opt.cert.empty() ? gains_from_problem(problem)
                                           : gains_from_certificate(opt.cert, problem);
  const ClosedLoopSpec spec = make_closed_loop_spec(problem, g.L1, g.L2, g.eps1, g.eps2);

  SimulationSettings set;
  set.law = spec.controller.law;
  if (opt.law == "quadratic") set.law = Law::Quadratic;
  if (opt.law == "blf") set.law = Law::Blf;
  set.integrator = opt.integrator == "dopri5" ? Integrator::Dopri5 : Integrator::Rk4;
  set.rtol = opt.rtol;
  set.atol = opt.atol;

  std::optional<CsvWriter> csv;
  if (!opt.csv.empty()) csv.emplace(opt.csv, spec.controller.kb1, spec.controller.kb2);
  std::function<void(const Sample&)> on_sample;
  if (csv) on_sample = [&csv](const Sample& s) { csv->write(s); };
  const SimulationSummary summary = simulate(spec, set, on_sample);
  if (csv) csv->commit();

  print_human(std::cerr, summary, set, g);
  if (opt.json) std::cout << to_json(summary).dump(2) << std::endl;
  return summary.constraints_held ? kExitOk : kExitNegative;
}

}  // namespace

void setup_simulate(CLI::App& app, Runner& run) {
  auto opt = std::make_shared<SimulateOptions>();
  CLI::App* sub = app.add_subcommand(
      "simulate", "Replay the closed loop (plant, observer, controller) and check constraints");
  sub->add_option("PROBLEM", opt->problem, "problem file (JSON)")->required();
  sub->add_option("--cert", opt->cert,
                  "certificate whose gains L1, L2 and eps1, eps2 to use (default: the "
                  "problem's gains and fixed eps)");
  sub->add_option("--law", opt->law, "controller law (default: the problem's controller.law)")
      ->check(CLI::IsMember({"blf", "quadratic"}));
  sub->add_option("--integrator", opt->integrator,
                  "rk4: fixed step scenario.step; dopri5: adaptive Dormand-Prince 5(4)")
      ->check(CLI::IsMember({"rk4", "dopri5"}))
      ->capture_default_str();
  sub->add_option("--rtol", opt->rtol, "dopri5 relative tolerance")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  sub->add_option("--atol", opt->atol, "dopri5 absolute tolerance")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  sub->add_option("--csv", opt->csv, "write the trajectory, one row per step, to FILE");
  sub->add_flag("--json", opt->json, "print the summary as JSON on stdout");
  sub->callback([opt, &run]() { run = [opt]() { return run_simulate(*opt); }; });
}

}  // namespace helisynth::cli
