// Import of another SDP solver's answer to the exported program (export.hpp): CSDP's solution
// file or SDPA's output file -> the decision variables -> a certificate that verify re-proves.
#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <Eigen/Eigenvalues>

#include "helisynth/certificate.hpp"
#include "helisynth/error.hpp"
#include "helisynth/export.hpp"
#include "helisynth/solve.hpp"
#include "formats/format.hpp"

namespace helisynth {
namespace {

using nlohmann::json;

InputError bad(const std::string& name, const std::string& what) { return InputError("", name + ": " + what); }

// A whole token as a finite double (strtod, nothing left over).
bool parse_number(const std::string& token, double& out) {
  if (token.empty()) return false;
  errno = 0;
  char* end = nullptr;
  out = std::strtod(token.c_str(), &end);
  return end == token.c_str() + token.size() && errno != ERANGE && std::isfinite(out);
}

bool parse_int(const std::string& token, long& out) {
  if (token.empty()) return false;
  errno = 0;
  char* end = nullptr;
  out = std::strtol(token.c_str(), &end, 10);
  return end == token.c_str() + token.size() && errno != ERANGE;
}

std::vector<std::string> split(const std::string& line) {
  std::istringstream in(line);
  std::vector<std::string> tokens;
  std::string t;
  while (in >> t) tokens.push_back(t);
  return tokens;
}

// Zero matrices of the SDPA blocks' sizes (a diagonal block as a dense diagonal matrix).
std::vector<Eigen::MatrixXd> zero_blocks(const std::vector<int>& sizes) {
  std::vector<Eigen::MatrixXd> out;
  for (const int s : sizes) out.push_back(Eigen::MatrixXd::Zero(std::abs(s), std::abs(s)));
  return out;
}

}  // namespace

std::string read_file_bytes(const std::string& path, std::uintmax_t max_bytes) {
  const auto fail = [&path](const std::string& why) { return InputError("", "cannot read " + path + ": " + why); };
  // O_NONBLOCK: a FIFO without a writer would block the open; the type is checked on the
  // descriptor, so nothing can be swapped in between.
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY);
  if (fd < 0) throw fail(std::strerror(errno));
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  struct stat st {};
  if (::fstat(fd, &st) != 0) throw fail(std::strerror(errno));
  if (!S_ISREG(st.st_mode)) throw fail(S_ISDIR(st.st_mode) ? "is a folder" : "not a regular file; give a file");
  if (static_cast<std::uintmax_t>(st.st_size) > max_bytes)
    throw fail(std::to_string(st.st_size) + " bytes, over the input limit of " + std::to_string(max_bytes));
  std::string text;
  char buffer[1 << 16];
  for (;;) {
    const ssize_t got = ::read(fd, buffer, sizeof buffer);
    if (got < 0) {
      if (errno == EINTR) continue;
      throw fail(std::strerror(errno));
    }
    if (got == 0) break;
    text.append(buffer, static_cast<std::size_t>(got));
    if (text.size() > max_bytes) throw fail("more than " + std::to_string(max_bytes) + " bytes");
  }
  return text;
}

Problem problem_of_document(const json& doc) {
  if (!(doc.is_object() && doc.contains("format") && doc.at("format") == "helisynth-certificate"))
    return problem_from_json(doc);
  const Certificate c = certificate_from_json(doc);
  try {
    return problem_from_json(c.problem);
  } catch (const InputError& e) {
    throw InputError("/problem" + e.path(), e.reason());
  }
}

ExternalSolution read_csdp_solution(const std::string& text, const SdpaStructure& s, const std::string& name) {
  if (text.empty()) throw bad(name, "empty file (expected CSDP's solution file: line 1 the vector y)");
  if (text.back() != '\n') throw bad(name, "does not end with a newline: truncated? (CSDP ends every line)");
  std::istringstream in(text);
  std::string line;
  std::getline(in, line);
  const std::vector<std::string> first = split(line);
  ExternalSolution sol;
  sol.solver = "csdp";
  if (static_cast<int>(first.size()) != s.variables) {
    throw bad(name, "line 1 has " + std::to_string(first.size()) + " values, the exported program has " +
                        std::to_string(s.variables) + " variables (x, t): not CSDP's solution of this problem's export");
  }
  sol.y.resize(s.variables);
  for (int i = 0; i < s.variables; ++i) {
    if (!parse_number(first[static_cast<std::size_t>(i)], sol.y[i]))
      throw bad(name, "line 1, value " + std::to_string(i + 1) + ": '" + first[static_cast<std::size_t>(i)] +
                          "' is not a finite number");
  }
  std::vector<int> sizes;
  for (const auto& b : s.blocks) sizes.push_back(b.size);
  std::vector<Eigen::MatrixXd> X = zero_blocks(sizes);
  bool any_x = false;
  int lineno = 1;
  while (std::getline(in, line)) {
    ++lineno;
    const std::vector<std::string> f = split(line);
    if (f.empty()) continue;
    const std::string where = "line " + std::to_string(lineno) + ": ";
    long mat = 0, blk = 0, i = 0, j = 0;
    double v = 0.0;
    if (f.size() != 5 || !parse_int(f[0], mat) || !parse_int(f[1], blk) || !parse_int(f[2], i) || !parse_int(f[3], j) ||
        !parse_number(f[4], v))
      throw bad(name, where + "expected 'matno blkno i j value' (CSDP's Z and X entries), got '" + line.substr(0, 60) + "'");
    if (mat != 1 && mat != 2) throw bad(name, where + "matrix number " + std::to_string(mat) + " (CSDP writes 1 for Z, 2 for X)");
    if (blk < 1 || blk > static_cast<long>(s.blocks.size()))
      throw bad(name, where + "block " + std::to_string(blk) + ", the exported program has at most " +
                          std::to_string(s.blocks.size()));
    const int dim = std::abs(sizes[static_cast<std::size_t>(blk - 1)]);
    if (i < 1 || j < i || j > dim)
      throw bad(name, where + "entry (" + std::to_string(i) + ", " + std::to_string(j) + ") outside the upper triangle of block " +
                          std::to_string(blk) + " (size " + std::to_string(dim) + ")");
    if (sizes[static_cast<std::size_t>(blk - 1)] < 0 && i != j)
      throw bad(name, where + "off-diagonal entry in diagonal block " + std::to_string(blk));
    if (mat == 2) {
      Eigen::MatrixXd& B = X[static_cast<std::size_t>(blk - 1)];
      B(i - 1, j - 1) = v;
      B(j - 1, i - 1) = v;
      any_x = true;
    }
  }
  if (any_x) sol.dual = std::move(X);
  return sol;
}

namespace {

// A brace-nested list of numbers from SDPA's output: "{+1.0e+00,-2.0e+00}", "{ {..}, {..} }".
struct Nested {
  bool leaf = false;
  double value = 0.0;
  std::vector<Nested> items;
};

class BraceReader {
 public:
  BraceReader(const std::string& text, std::size_t pos, const std::string& name, const std::string& what)
      : text_(text), pos_(pos), name_(name), what_(what) {}

  Nested list() {
    skip();
    if (pos_ >= text_.size() || text_[pos_] != '{') throw fail("expected '{'");
    ++pos_;
    Nested n;
    for (;;) {
      skip();
      if (pos_ >= text_.size()) throw fail("ends inside a '{' list: truncated?");
      const char c = text_[pos_];
      if (c == '}') {
        ++pos_;
        return n;
      }
      if (c == ',') {
        ++pos_;
        continue;
      }
      if (c == '{') {
        if (++depth_ > 3) throw fail("nested deeper than a block matrix");
        n.items.push_back(list());
        --depth_;
        continue;
      }
      std::size_t end = pos_;
      while (end < text_.size() && text_[end] != ',' && text_[end] != '}' && text_[end] != '{' &&
             !std::isspace(static_cast<unsigned char>(text_[end])))
        ++end;
      Nested leaf;
      leaf.leaf = true;
      const std::string token = text_.substr(pos_, end - pos_);
      if (!parse_number(token, leaf.value)) throw fail("'" + token.substr(0, 40) + "' is not a finite number");
      n.items.push_back(leaf);
      pos_ = end;
    }
  }

 private:
  void skip() {
    while (pos_ < text_.size() && std::isspace(static_cast<unsigned char>(text_[pos_]))) ++pos_;
  }
  InputError fail(const std::string& why) const { return bad(name_, what_ + ": " + why); }

  const std::string& text_;
  std::size_t pos_;
  const std::string& name_;
  std::string what_;
  int depth_ = 0;
};

// The value after "key =" (SDPA's output lines "objValPrimal = -8.99e-01", "phase.value = pdOPT").
std::string sdpa_value(const std::string& text, const std::string& key) {
  const std::string needle = "\n" + key;
  std::size_t p = text.rfind(needle);
  if (p == std::string::npos) return {};
  p = text.find('=', p + needle.size());
  if (p == std::string::npos) return {};
  const std::size_t end = text.find('\n', p);
  std::string v = text.substr(p + 1, end == std::string::npos ? std::string::npos : end - p - 1);
  const auto b = v.find_first_not_of(" \t");
  const auto e = v.find_last_not_of(" \t\r");
  return b == std::string::npos ? std::string() : v.substr(b, e - b + 1);
}

// Position after the last "key =" (SDPA prints the result section at the end of the file).
std::size_t sdpa_list_start(const std::string& text, const std::string& key, const std::string& name) {
  const std::size_t p = text.rfind("\n" + key + " =");
  if (p == std::string::npos) throw bad(name, "no '" + key + " =' section: not SDPA's output file, or truncated");
  return p + key.size() + 3;
}

}  // namespace

ExternalSolution read_sdpa_output(const std::string& text, const SdpaStructure& s, const std::string& name) {
  ExternalSolution sol;
  sol.solver = "sdpa";
  const std::string wrapped = "\n" + text;  // a key on the first line
  const Nested xvec = BraceReader(wrapped, sdpa_list_start(wrapped, "xVec", name), name, "xVec").list();
  if (static_cast<int>(xvec.items.size()) != s.variables)
    throw bad(name, "xVec has " + std::to_string(xvec.items.size()) + " values, the exported program has " +
                        std::to_string(s.variables) + " variables (x, t): not SDPA's solution of this problem's export");
  sol.y.resize(s.variables);
  for (int i = 0; i < s.variables; ++i) {
    const Nested& v = xvec.items[static_cast<std::size_t>(i)];
    if (!v.leaf) throw bad(name, "xVec value " + std::to_string(i + 1) + " is a list");
    sol.y[i] = v.value;
  }
  const std::string phase = sdpa_value(wrapped, "phase.value");
  const std::string primal = sdpa_value(wrapped, "objValPrimal");
  const std::string dual = sdpa_value(wrapped, "objValDual");
  sol.note = "SDPA phase " + (phase.empty() ? std::string("?") : phase) + ", objValPrimal " +
             (primal.empty() ? std::string("?") : primal) + ", objValDual " + (dual.empty() ? std::string("?") : dual);
  // yMat: SDPA's dual matrix, one item per block: a list of rows, or a list of numbers for a
  // diagonal block. Without the radius block the file has one block less.
  const Nested ymat = BraceReader(wrapped, sdpa_list_start(wrapped, "yMat", name), name, "yMat").list();
  std::vector<int> sizes;
  for (const auto& b : s.blocks) sizes.push_back(b.size);
  const std::size_t nb = ymat.items.size();
  if (nb != sizes.size() && !(nb + 1 == sizes.size() && s.blocks.back().radius))
    throw bad(name, "yMat has " + std::to_string(nb) + " blocks, the exported program has " + std::to_string(sizes.size()) +
                        (s.blocks.back().radius ? " (or one less without the radius block)" : ""));
  std::vector<Eigen::MatrixXd> Y = zero_blocks(sizes);
  for (std::size_t b = 0; b < nb; ++b) {
    const Nested& item = ymat.items[b];
    const int size = sizes[b];
    const std::string where = "yMat block " + std::to_string(b + 1);
    if (size < 0) {
      if (static_cast<int>(item.items.size()) != -size)
        throw bad(name, where + " has " + std::to_string(item.items.size()) + " values, expected " + std::to_string(-size));
      for (int i = 0; i < -size; ++i) {
        if (!item.items[static_cast<std::size_t>(i)].leaf) throw bad(name, where + ": a diagonal block holds numbers");
        Y[b](i, i) = item.items[static_cast<std::size_t>(i)].value;
      }
    } else {
      if (static_cast<int>(item.items.size()) != size)
        throw bad(name, where + " has " + std::to_string(item.items.size()) + " rows, expected " + std::to_string(size));
      for (int i = 0; i < size; ++i) {
        const Nested& row = item.items[static_cast<std::size_t>(i)];
        if (row.leaf || static_cast<int>(row.items.size()) != size)
          throw bad(name, where + " row " + std::to_string(i + 1) + " is not a list of " + std::to_string(size) + " numbers");
        for (int j = 0; j < size; ++j) {
          if (!row.items[static_cast<std::size_t>(j)].leaf) throw bad(name, where + ": nested too deep");
          Y[b](i, j) = row.items[static_cast<std::size_t>(j)].value;
        }
      }
    }
  }
  sol.dual = std::move(Y);
  return sol;
}

namespace {

// The hard eps bounds are not relaxed by t, and an interior-point solver meets them only to
// its tolerance (CSDP's point of problems/certified.json has eps4 = 1000.00000008 against
// max 1000): a free eps outside [min, max] is put on the bound, and every lambda_max is then
// computed at that point, which is the one the certificate records and verify checks.
// Returns the names of the eps moved ("" for none); `largest` gets the largest relative move.
std::string clamp_free_eps(const Lmi& lmi, Eigen::VectorXd& x, double& largest) {
  largest = 0.0;
  std::string names;
  for (std::size_t i = 0; i < lmi.variables.eps.size(); ++i) {
    const int k = lmi.variables.eps[i];
    if (k < 0) continue;
    const EpsilonSpec& spec = lmi.params.epsilon[i];
    const double v = x[k];
    const double c = std::min(std::max(v, spec.min), spec.max);
    if (c != v) {
      largest = std::max(largest, std::fabs(c - v) / std::fabs(c));
      names += (names.empty() ? "" : ", ") + std::string("eps") + std::to_string(i + 1);
      x[k] = c;
    }
  }
  return names;
}

// The dual matrices on the LMI blocks (the radius block's part is dropped: verify's proof
// accounts for the residual that leaves), and sum_k <Z_k, F_k0> (NaN without dual matrices).
double import_dual(const Lmi& lmi, const SdpaStructure& s, const ExternalSolution& solution, std::vector<DualBlock>& dual) {
  if (solution.dual.empty()) return std::numeric_limits<double>::quiet_NaN();
  dual.resize(lmi.blocks.size());
  for (std::size_t sb = 0; sb < s.blocks.size() && sb < solution.dual.size(); ++sb) {
    const SdpaBlock& b = s.blocks[sb];
    const Eigen::MatrixXd& Y = solution.dual[sb];
    if (b.lmi_block >= 0) {
      dual[static_cast<std::size_t>(b.lmi_block)].Z = Y;
    } else if (!b.radius) {
      for (std::size_t p = 0; p < b.members.size(); ++p)
        dual[static_cast<std::size_t>(b.members[p])].Z = Eigen::MatrixXd::Constant(1, 1, Y(p, p));
    }
  }
  double objective = 0.0;
  for (std::size_t k = 0; k < lmi.blocks.size(); ++k) {
    dual[k].name = lmi.blocks[k].name;
    objective += (dual[k].Z.array() * lmi.blocks[k].F0.array()).sum();
  }
  return objective;
}

// The claim the imported point and dual support, as status and reason of `res`, and its rule.
std::string decide_import(SolveResult& res, double t, bool hard_ok, double dual_objective, std::vector<DualBlock>& dual) {
  if (t < 0.0 && hard_ok) {
    res.status = SolveStatus::Feasible;
    res.info.reason = SolveReason::Decided;
    return "feasible: every relaxed block has lambda_max < 0 at x and every eps bound holds";
  }
  if (!std::isnan(dual_objective) && dual_objective > 0.0) {
    res.status = SolveStatus::Infeasible;
    res.info.reason = SolveReason::Decided;
    res.dual = std::move(dual);
    return "infeasible: x is not strictly feasible and the file's dual gives sum_k <Z_k, F_k0> > 0";
  }
  res.status = SolveStatus::Inaccurate;
  res.info.reason = SolveReason::GapTooWide;
  return std::string("inaccurate: x is not strictly feasible (") + (hard_ok ? "t >= 0" : "an eps bound fails") + ") and " +
         (std::isnan(dual_objective) ? "the file has no dual matrices" : "the file's dual gives sum_k <Z_k, F_k0> <= 0") +
         ": neither claim can be made";
}

}  // namespace

ImportedCertificate import_certificate(const Problem& problem, const ExternalSolution& solution,
                                       const std::string& file_sha256) {
  const Lmi lmi = build_lmi(problem.lmi);
  const SdpaStructure s = sdpa_structure(lmi, true);
  const int nx = lmi.variables.count;
  if (solution.y.size() != nx + 1)
    throw InputError("", "the solution has " + std::to_string(solution.y.size()) + " values, the problem's program has " +
                             std::to_string(nx + 1));
  Eigen::VectorXd x = solution.y.head(nx);
  const double t_reported = solution.y[nx];
  double clamped = 0.0;  // largest relative move of a free eps put on its bound
  const std::string clamped_names = clamp_free_eps(lmi, x, clamped);

  SolveResult res;
  res.objective = Objective::Feasibility;
  res.x = x;
  res.t_lower = std::numeric_limits<double>::lowest();  // no dual bound is imported for t*
  double t = -std::numeric_limits<double>::infinity();
  bool hard_ok = true;
  for (const AffineBlock& b : lmi.blocks) {
    const Eigen::MatrixXd F = b.evaluate(x);
    const double lmax = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(F, Eigen::EigenvaluesOnly).eigenvalues().maxCoeff();
    res.lambda_max.push_back(lmax);
    if (b.relaxed) {
      t = std::max(t, lmax);
    } else if (!(lmax <= 0.0)) {
      hard_ok = false;
    }
  }
  res.t = t;

  std::vector<DualBlock> dual;
  const double dual_objective = import_dual(lmi, s, solution, dual);

  std::ostringstream msg;
  msg.precision(6);
  const auto [t_reported_text, t_text] = detail::distinct(t_reported, t);
  msg << "point imported by helisynth import from " << solution.solver << "'s file (sha256 " << file_sha256
      << "); the solver's t = " << t_reported_text << ", recomputed max lambda_max of the relaxed blocks t = " << t_text;
  if (!clamped_names.empty())
    msg << "; " << clamped_names << " put on its hard bound (largest relative move " << clamped << ")";
  if (!std::isnan(dual_objective)) msg << ", the file's dual sum_k <Z_k, F_k0> = " << dual_objective;
  if (!solution.note.empty()) msg << "; " << solution.note;

  const std::string rule = decide_import(res, t, hard_ok, dual_objective, dual);
  msg << "; " << rule;
  res.info.engine = "external: " + solution.solver;
  res.info.message = msg.str();

  const Certificate cert = make_certificate(problem, lmi, Objective::Feasibility, res, true);
  json j = to_json(cert);
  j["solver"] = {{"name", "external"},
                 {"file_sha256", file_sha256},
                 {"method", "external SDP solver (" + solution.solver + "), point imported by helisynth import"},
                 {"newton_engine", res.info.engine},
                 {"reason", to_string(res.info.reason)},
                 {"message", res.info.message}};
  ImportedCertificate out;
  out.certificate = std::move(j);
  out.status = to_string(res.status);
  out.t = t;
  out.summary = rule;
  return out;
}

}  // namespace helisynth
