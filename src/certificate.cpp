// Certificate <-> JSON, and atomic file output.
#include "helisynth/certificate.hpp"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <optional>
#include <random>

#include <fcntl.h>
#include <unistd.h>

#include "helisynth/closed_loop.hpp"
#include "helisynth/error.hpp"
#include "temp_file_guard.hpp"

namespace helisynth {
namespace {

using nlohmann::json;

const json& member(const json& j, const std::string& key, const std::string& path) {
  if (!j.is_object()) throw InputError(path, "expected an object");
  auto it = j.find(key);
  if (it == j.end()) throw InputError(path + "/" + key, "missing");
  return *it;
}

double number(const json& j, const std::string& path) {
  if (!j.is_number()) throw InputError(path, "expected a number");
  const double v = j.get<double>();
  if (!std::isfinite(v)) throw InputError(path, "not a finite number");
  return v;
}

std::string string_at(const json& j, const std::string& path) {
  if (!j.is_string()) throw InputError(path, "expected a string");
  return j.get<std::string>();
}

Eigen::MatrixXd matrix_from_json(const json& j, const std::string& path, Eigen::Index rows = -1) {
  if (!j.is_array() || j.empty()) throw InputError(path, "expected a non-empty array of rows");
  const auto r = static_cast<Eigen::Index>(j.size());
  if (rows >= 0 && r != rows) throw InputError(path, "expected " + std::to_string(rows) + " rows, got " + std::to_string(r));
  if (!j[0].is_array()) throw InputError(path + "/0", "expected an array");
  const auto c = static_cast<Eigen::Index>(j[0].size());
  Eigen::MatrixXd M(r, c);
  for (Eigen::Index i = 0; i < r; ++i) {
    const json& row = j[static_cast<std::size_t>(i)];
    const std::string rp = path + "/" + std::to_string(i);
    if (!row.is_array() || static_cast<Eigen::Index>(row.size()) != c)
      throw InputError(rp, "expected an array of " + std::to_string(c) + " numbers");
    for (Eigen::Index k = 0; k < c; ++k) M(i, k) = number(row[static_cast<std::size_t>(k)], rp + "/" + std::to_string(k));
  }
  return M;
}

SolveStatus status_from(const std::string& s, const std::string& path) {
  if (s == "feasible") return SolveStatus::Feasible;
  if (s == "infeasible") return SolveStatus::Infeasible;
  if (s == "inaccurate") return SolveStatus::Inaccurate;
  throw InputError(path, "unknown status '" + s + "'");
}

Objective objective_from(const std::string& s, const std::string& path) {
  if (s == "feasibility") return Objective::Feasibility;
  if (s == "max-decay") return Objective::MaxDecay;
  if (s == "analytic-center") return Objective::AnalyticCenter;
  throw InputError(path, "unknown objective '" + s + "'");
}

}  // namespace

json matrix_to_json(const Eigen::MatrixXd& M) {
  json rows = json::array();
  for (Eigen::Index i = 0; i < M.rows(); ++i) {
    json row = json::array();
    for (Eigen::Index j = 0; j < M.cols(); ++j) row.push_back(M(i, j));
    rows.push_back(std::move(row));
  }
  return rows;
}

Certificate make_certificate(const Problem& problem, const Lmi& lmi, Objective objective, const SolveResult& res,
                             bool replay) {
  Certificate cert;
  cert.tool_version = HELISYNTH_VERSION;
  cert.problem = problem.document;
  cert.problem_sha256 = problem_digest(problem.document);
  cert.status = res.status;
  cert.objective = objective;
  cert.t = res.t;
  cert.t_lower = res.t_lower;
  cert.decision = unpack(lmi, res.x);
  if (res.status == SolveStatus::Feasible) cert.gains = extract_gains(cert.decision);
  for (const auto& b : lmi.blocks) cert.block_names.push_back(b.name);
  cert.lambda_max = res.lambda_max;
  cert.solver = res.info;
  cert.dual = res.dual;
  if (replay && res.status == SolveStatus::Feasible && problem.scenario && problem.controller) {
    const ClosedLoopSpec spec = make_closed_loop_spec(problem, cert.gains.L1, cert.gains.L2,
                                                      cert.decision.epsilon[0], cert.decision.epsilon[1]);
    SimulationSettings settings;
    settings.law = problem.controller->law;
    cert.replay = to_json(simulate(spec, settings));
  }
  return cert;
}

json to_json(const Certificate& c) {
  json j;
  j["format"] = "helisynth-certificate";
  j["format_version"] = c.format_version;
  j["tool"] = {{"name", "helisynth"}, {"version", c.tool_version}};
  j["problem"] = c.problem;
  j["problem_sha256"] = c.problem_sha256;
  j["status"] = to_string(c.status);
  j["objective"] = to_string(c.objective);
  j["t"] = c.t;
  j["t_lower"] = c.t_lower;
  json vars;
  vars["P1"] = matrix_to_json(c.decision.P1);
  vars["P2"] = matrix_to_json(c.decision.P2);
  vars["P3"] = matrix_to_json(c.decision.P3);
  vars["X"] = matrix_to_json(c.decision.X);
  vars["Y"] = matrix_to_json(c.decision.Y);
  vars["gamma"] = c.decision.gamma;
  vars["epsilon"] = json(std::vector<double>(c.decision.epsilon.begin(), c.decision.epsilon.end()));
  j["variables"] = vars;
  if (c.status == SolveStatus::Feasible) {
    j["gains"] = {{"L1", matrix_to_json(c.gains.L1)}, {"L2", matrix_to_json(c.gains.L2)}};
  } else {
    j["gains"] = nullptr;
  }
  json blocks = json::array();
  for (std::size_t k = 0; k < c.block_names.size(); ++k)
    blocks.push_back({{"name", c.block_names[k]}, {"lambda_max", c.lambda_max[k]}});
  j["blocks"] = blocks;
  j["solver"] = {{"method", "log-det barrier path following (feasp semantics)"},
                 {"newton_engine", c.solver.engine},
                 {"outer_iterations", c.solver.outer_iterations},
                 {"newton_iterations", c.solver.newton_iterations},
                 {"mu", c.solver.mu},
                 {"gap", c.solver.gap},
                 {"newton_decrement", c.solver.newton_decrement},
                 {"seconds", c.solver.seconds},
                 {"message", c.solver.message}};
  if (c.dual.empty()) {
    j["dual"] = nullptr;
  } else {
    json d = json::array();
    for (const auto& b : c.dual) d.push_back({{"name", b.name}, {"Z", matrix_to_json(b.Z)}});
    j["dual"] = {{"blocks", d}};
  }
  j["replay"] = c.replay ? *c.replay : json(nullptr);
  return j;
}

Certificate certificate_from_json(const json& j) {
  Certificate c;
  if (!j.is_object()) throw InputError("", "a certificate is a JSON object");
  if (string_at(member(j, "format", ""), "/format") != "helisynth-certificate")
    throw InputError("/format", "not a helisynth certificate");
  const json& fv = member(j, "format_version", "");
  if (!fv.is_number_integer() || fv.get<int>() != kCertificateFormatVersion)
    throw InputError("/format_version", "unsupported format version (this helisynth reads " +
                                            std::to_string(kCertificateFormatVersion) + ")");
  c.format_version = fv.get<int>();
  c.tool_version = string_at(member(member(j, "tool", ""), "version", "/tool"), "/tool/version");
  c.problem = member(j, "problem", "");
  if (!c.problem.is_object()) throw InputError("/problem", "expected an object");
  c.problem_sha256 = string_at(member(j, "problem_sha256", ""), "/problem_sha256");
  c.status = status_from(string_at(member(j, "status", ""), "/status"), "/status");
  c.objective = objective_from(string_at(member(j, "objective", ""), "/objective"), "/objective");
  c.t = number(member(j, "t", ""), "/t");
  c.t_lower = number(member(j, "t_lower", ""), "/t_lower");

  const json& v = member(j, "variables", "");
  c.decision.P1 = matrix_from_json(member(v, "P1", "/variables"), "/variables/P1");
  const Eigen::Index n = c.decision.P1.rows();
  if (c.decision.P1.cols() != n) throw InputError("/variables/P1", "must be square");
  auto square = [&](const char* name) {
    const std::string p = std::string("/variables/") + name;
    Eigen::MatrixXd M = matrix_from_json(member(v, name, "/variables"), p, n);
    if (M.cols() != n) throw InputError(p, "must be " + std::to_string(n) + " x " + std::to_string(n));
    return M;
  };
  c.decision.P2 = square("P2");
  c.decision.P3 = square("P3");
  c.decision.X = square("X");
  c.decision.Y = square("Y");
  c.decision.gamma = number(member(v, "gamma", "/variables"), "/variables/gamma");
  const json& eps = member(v, "epsilon", "/variables");
  if (!eps.is_array() || eps.size() != 6) throw InputError("/variables/epsilon", "expected 6 numbers");
  for (std::size_t i = 0; i < 6; ++i) c.decision.epsilon[i] = number(eps[i], "/variables/epsilon/" + std::to_string(i));

  const json& g = member(j, "gains", "");
  if (!g.is_null()) {
    c.gains.L1 = matrix_from_json(member(g, "L1", "/gains"), "/gains/L1", n);
    c.gains.L2 = matrix_from_json(member(g, "L2", "/gains"), "/gains/L2", n);
    if (c.gains.L1.cols() != n) throw InputError("/gains/L1", "must be " + std::to_string(n) + " x " + std::to_string(n));
    if (c.gains.L2.cols() != n) throw InputError("/gains/L2", "must be " + std::to_string(n) + " x " + std::to_string(n));
  }
  const json& blocks = member(j, "blocks", "");
  if (!blocks.is_array()) throw InputError("/blocks", "expected an array");
  for (std::size_t k = 0; k < blocks.size(); ++k) {
    const std::string p = "/blocks/" + std::to_string(k);
    c.block_names.push_back(string_at(member(blocks[k], "name", p), p + "/name"));
    c.lambda_max.push_back(number(member(blocks[k], "lambda_max", p), p + "/lambda_max"));
  }
  const json& s = member(j, "solver", "");
  if (!s.is_object()) throw InputError("/solver", "expected an object");
  c.solver.engine = s.value("newton_engine", "");
  c.solver.outer_iterations = s.value("outer_iterations", 0);
  c.solver.newton_iterations = s.value("newton_iterations", 0);
  c.solver.mu = s.value("mu", 0.0);
  c.solver.gap = s.value("gap", 0.0);
  c.solver.seconds = s.value("seconds", 0.0);
  c.solver.message = s.value("message", "");

  const json& d = member(j, "dual", "");
  if (!d.is_null()) {
    const json& db = member(d, "blocks", "/dual");
    if (!db.is_array()) throw InputError("/dual/blocks", "expected an array");
    for (std::size_t k = 0; k < db.size(); ++k) {
      const std::string p = "/dual/blocks/" + std::to_string(k);
      DualBlock b;
      b.name = string_at(member(db[k], "name", p), p + "/name");
      b.Z = matrix_from_json(member(db[k], "Z", p), p + "/Z");
      if (b.Z.rows() != b.Z.cols()) throw InputError(p + "/Z", "must be square");
      c.dual.push_back(std::move(b));
    }
  }
  auto r = j.find("replay");
  if (r != j.end() && !r->is_null()) c.replay = *r;
  return c;
}

// The temporary file is in the target's folder (rename is atomic only within a file system),
// fsynced before the rename so that a crash cannot leave a renamed but empty file, and removed
// on failure or on SIGINT/SIGTERM. Every error names the target file.
void write_file_atomically(const std::string& path, const std::string& text) {
  const auto fail = [&path](const std::string& what, int error) {
    return InputError("", "cannot write " + path + ": " + what + std::strerror(error));
  };
  const auto slash = path.find_last_of('/');
  const std::string dir = slash == std::string::npos ? "." : path.substr(0, slash);
  std::random_device rd;
  std::string tmp;
  int fd = -1;
  std::optional<detail::TempFileGuard> guard;
  for (int attempt = 0; attempt < 16 && fd < 0; ++attempt) {
    tmp = dir + "/.helisynth-" + std::to_string(getpid()) + "-" + std::to_string(rd()) + ".tmp";
    guard.reset();
    guard.emplace(tmp);  // registered before the file exists: no unguarded moment
    fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd < 0 && errno != EEXIST) throw fail("", errno);
  }
  if (fd < 0) throw fail("", EEXIST);
  const auto abandon = [&](const std::string& what, int error) {
    ::close(fd);
    ::unlink(tmp.c_str());
    return fail(what, error);
  };
  for (std::size_t done = 0; done < text.size();) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw abandon("", errno);
    }
    done += static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0) throw abandon("fsync: ", errno);
  if (::close(fd) != 0) {
    const int error = errno;
    ::unlink(tmp.c_str());
    throw fail("", error);
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const int error = errno;
    ::unlink(tmp.c_str());
    throw fail("", error);
  }
  // The rename itself is durable once the folder is synced; a failure here loses nothing
  // written, so it is not an error.
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd >= 0) {
    ::fsync(dfd);
    ::close(dfd);
  }
}

}  // namespace helisynth
