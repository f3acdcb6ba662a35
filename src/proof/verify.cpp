// The verifier of issue 3: re-proves a certificate from its numbers and its embedded problem.
//
// Nothing the solver reported (t, lambda_max, the solver section) is relied on. Every block of
// LMI (31) is rebuilt from the problem and the stored variables, and its definiteness is proven
// by prove_positive_definite with an entrywise bound on the rounding of forming it; an
// infeasibility certificate is re-proven by prove_infeasible against the LMI rebuilt from the
// problem, with the rounding of forming F_k0 bounded. What the solver reported is then checked
// against those proven bounds where they determine it (t, lambda_max), and labelled as not
// proven where they do not (the objective's optimality, the solver section). A wrong
// certificate yields failed checks; only an unreadable one throws.
#include "helisynth/verify.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "helisynth/certificate.hpp"
#include "helisynth/closed_loop.hpp"
#include "helisynth/error.hpp"
#include "helisynth/lmi.hpp"
#include "helisynth/json_io.hpp"
#include "helisynth/schemas_embedded.hpp"
#include "helisynth/synthesise.hpp"
#include "proof/directed_rounding.hpp"
#include "formats/format.hpp"

namespace helisynth {
namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using nlohmann::json;

using detail::add_down;
using detail::add_up;
using detail::div_down;
using detail::div_up;
using detail::kEta;
using detail::kInf;
using detail::kUnitRoundoff;
using detail::mul_up;
using detail::next_up;
using detail::sqrt_up;

// The replay is deterministic (same integrator settings, same inputs, same code); this only
// absorbs a different compiler's contraction of a multiply-add.
constexpr double kReplayRtol = 1e-9;
// Integration settings looser than these give a replay whose verdict could depend on them;
// a certificate recording them is not replayed.
constexpr double kLoosestReplayRtol = 1e-6;
constexpr double kLoosestReplayAtol = 1e-8;
// What the solver reported (lambda_max, t) was computed in floating point by another route
// (the affine builder, another eigensolver): it may sit outside the proven enclosure by that
// route's rounding, a few ulps of the block's largest entry. 1e-8 of it is far above that and
// far below any difference that matters.
constexpr double kReportedRtol = 1e-8;


// A proven lower bound as text, rounded toward zero so that the printed number is itself a
// valid bound (the 1e-6 relative nudge exceeds the half-unit rounding of "%.6e").
std::string sci_lower(double v) {
  return detail::sci6(v > 0.0 ? v * (1.0 - 1e-6) : v * (1.0 + 1e-6));
}

using detail::sci6;

std::string num(double v) { return detail::num6(v); }

std::string vec_text(const std::vector<double>& v) {
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + num(v[i]);
  return s + "]";
}


class Checks {
 public:
  void add(std::string name, bool passed, std::string detail) {
    checks_.push_back({std::move(name), passed, std::move(detail)});
  }
  std::vector<Check> take() { return std::move(checks_); }

 private:
  std::vector<Check> checks_;
};

// ---------------------------------------------------------------------------------------------
// Individual checks.

void check_digest(const Certificate& cert, const VerifyOptions& options, Checks& out) {
  std::string embedded;
  try {
    embedded = problem_digest(cert.problem);
  } catch (const InputError& e) {
    out.add("digest", false, std::string("cannot serialise the embedded problem: ") + e.what());
    return;
  }
  if (embedded != cert.problem_sha256) {
    out.add("digest", false,
            "recorded problem_sha256 " + cert.problem_sha256 +
                " differs from the sha256 of the embedded problem " + embedded +
                " (the embedded problem or the recorded digest was changed)");
    return;
  }
  if (!options.problem) {
    out.add("digest", true, "sha256 of the embedded problem = recorded " + embedded);
    return;
  }
  std::string given;
  try {
    given = problem_digest(*options.problem);
  } catch (const InputError& e) {
    out.add("digest", false, std::string("cannot serialise --problem: ") + e.what());
    return;
  }
  if (given != embedded) {
    // The paths where the two documents differ, with the certificate's value and --problem's,
    // tell the user what changed (values as written in the files, cut to a readable length).
    const auto text = [](const json& v) {
      std::string t = v.dump(-1, ' ', false, json::error_handler_t::replace);
      return t.size() > 40 ? t.substr(0, 36) + " ..." : t;
    };
    const auto old_value = [&](const std::string& pointer) {
      try {
        return text(cert.problem.at(json::json_pointer(pointer)));
      } catch (const json::exception&) {
        return std::string("(absent)");  // an "add", also one at the end of an array ("/-")
      }
    };
    const json patch = json::diff(cert.problem, *options.problem);
    std::string where;
    std::size_t listed = 0;
    for (const json& op : patch) {
      if (listed == 4) {
        where += "; ... (" + std::to_string(patch.size() - listed) + " more)";
        break;
      }
      const std::string pointer = op.value("path", std::string());
      where += (listed++ ? "; " : "") + (pointer.empty() ? std::string("/") : pointer) + ": " +
               old_value(pointer) + " in the certificate, " +
               (op.contains("value") ? text(op["value"]) : std::string("(absent)")) + " in --problem";
    }
    out.add("digest", false,
            "--problem (sha256 " + given + ") differs from the embedded problem (sha256 " + embedded + ") at " +
                (where.empty() ? std::string("its serialisation") : where) +
                ": if the change is intended, re-run synth and commit the new certificate");
    return;
  }
  out.add("digest", true, "sha256 of the embedded problem = recorded = --problem's " + embedded);
}

bool check_status(const Certificate& cert, Checks& out) {
  switch (cert.status) {
    case SolveStatus::Feasible:
      out.add("status", true, "claims feasible: the variables must satisfy LMI (31) strictly");
      return true;
    case SolveStatus::Infeasible:
      out.add("status", true, "claims infeasible: the dual point must prove it");
      return true;
    case SolveStatus::Inaccurate:
      break;
  }
  out.add("status", false,
          "claimed status 'inaccurate': the solver did not decide, so the certificate proves "
          "nothing");
  return false;
}

// Shapes and exact symmetry of the variables: the LMI of the problem is over symmetric P1, P3
// of its channel count, and a non-symmetric P1 would make assemble_M differ from F(x).
bool check_variables(const Decision& d, const LmiParams& params, Checks& out) {
  const Index n = params.channels;
  std::string bad;
  if (d.P1.rows() != n) {
    bad = "variables are " + std::to_string(d.P1.rows()) + " x " + std::to_string(d.P1.rows()) +
          ", the problem has " + std::to_string(n) + " channels";
  } else if (d.P1 != d.P1.transpose()) {
    bad = "P1 is not exactly symmetric";
  } else if (d.P3 != d.P3.transpose()) {
    bad = "P3 is not exactly symmetric";
  }
  out.add("variables", bad.empty(),
          bad.empty() ? "n = " + std::to_string(n) + ", P1 and P3 exactly symmetric" : bad);
  return bad.empty();
}

void check_epsilon(const Certificate& cert, const LmiParams& params, Checks& out) {
  const Decision& d = cert.decision;
  const int count = epsilon_count(params);
  std::string bad;
  if (cert.epsilon_count != count) {
    bad = std::to_string(cert.epsilon_count) + " multipliers recorded, the " + to_string(params.form) +
          " form has " + std::to_string(count);
  }
  for (std::size_t i = 0; i < static_cast<std::size_t>(count) && bad.empty(); ++i) {
    const EpsilonSpec& spec = params.epsilon[i];
    const double e = d.epsilon[i];
    const std::string name = "eps" + std::to_string(i + 1);
    const bool used = epsilon_used(params, static_cast<int>(i));
    if (!used) {
      if (!std::isnan(e)) bad = name + " = " + num(e) + " is recorded, but the polytopic rate bound does not use it (must be null)";
      continue;
    }
    if (std::isnan(e)) {
      bad = name + " is null, but the " + std::string(to_string(params.form)) + " form uses it";
    } else if (!spec.free && e != spec.value) {
      bad = name + " = " + num(e) + " but the problem fixes it to " + num(spec.value);
    } else if (spec.free && !(e >= spec.min && e <= spec.max)) {
      bad = name + " = " + num(e) + " is outside the problem's [" + num(spec.min) + ", " +
            num(spec.max) + "]";
    }
  }
  std::string text = "eps = [";
  for (int i = 0; i < count; ++i) {
    const double e = d.epsilon[static_cast<std::size_t>(i)];
    text += (i ? ", " : "") + (std::isnan(e) ? std::string("null") : num(e));
  }
  out.add("epsilon", bad.empty(), bad.empty() ? text + "]" : bad);
}

double gamma_up(int k) { return detail::gamma_up(k); }

// Proven enclosure [lo, hi] of lambda_max(F_k) of one block at the certificate's point, and the
// scale (largest entry, at least 1) its reported value is compared at.
struct Enclosure {
  double lo = -kInf, hi = kInf, scale = 1.0;
};
using Enclosures = std::vector<std::pair<std::string, Enclosure>>;

// F_k = -A with lambda_min(A) proven in [lower_bound, upper_bound].
Enclosure enclosure_of(const DefinitenessProof& p, const MatrixXd& A) {
  return {-p.upper_bound, -p.lower_bound, std::max(1.0, A.cwiseAbs().maxCoeff())};
}

// `claim` is what definiteness of A means ("M(x) < 0 of (31)"), `margin` what the proven lower
// bound on lambda_min(A) bounds ("-lambda_max(M)").
DefinitenessProof report_definite(const std::string& name, const std::string& claim,
                                  const std::string& margin, const MatrixXd& A,
                                  const MatrixXd& err, Checks& out) {
  const DefinitenessProof p = prove_positive_definite(A, err);
  if (p.proven) {
    out.add(name, true,
            "proven margin " + sci_lower(p.lower_bound) + " <= " + margin + ": " + claim + " [" +
                p.detail + "]");
  } else {
    out.add(name, false, claim + " not proven: " + p.detail);
  }
  return p;
}

// What definiteness of M means, per form.
std::string m_claim(const LmiParams& params) {
  if (params.rate_bound == RateBound::Polytopic) {
    return std::string("M_v(x) < 0 at all 64 vertices of the polytopic bound (MODEL.md 4c") +
           (params.form == LmiForm::Sound ? ", sound form 4b" : ", paper form") + ")";
  }
  return params.form == LmiForm::Sound ? "M(x) < 0 of the sound form (MODEL.md 4b), i.e. -M(x) > 0"
                                       : "M(x) < 0 of (31), i.e. -M(x) > 0";
}

// The rounding count of forming an entry of M (assemble_M), for gamma_k below.
int m_rounding_count(const LmiParams& params) {
  if (params.form == LmiForm::Paper && params.decay_rate == 0.0 && params.rate_bound == RateBound::Norm) return 6;
  // The polytopic bound drops the eps3 M2, eps4 M2 terms and adds P2 D_v to block (1,2) and
  // P3 D_v + (P3 D_v)^T to Pi22, each entry of a product a sum of at most 2 products (a column
  // of D_v has 2 non-zeros): counted as elementary terms, Pi22's diagonal of the sound form
  // with a decay rate then has 10 terms (P2 twice, gamma, eps7 delta^2, eps8 delta^2, 2 alpha
  // P3, 2 + 2 products of P3 and D_v), 9 additions and at most 4 roundings in a term: gamma_13
  // sum |t|, and the magnitude sum |P3| |D_v| etc. is formed with at most 10 roundings of its
  // own; gamma_24 covers gamma_13 / (1 - gamma_10). The error of D_v itself (its entries
  // a_i * rate) is data, bounded separately (vertex_data_error).
  // Pi22's diagonal of the sound form with a decay rate is the longest sum: two entries of P2,
  // eps3 M2, eps4 M2, gamma, eps7 delta^2, eps8 delta^2, 2 alpha P3: 8 terms, 7 additions. A
  // term has at most 4 roundings (eps7 and delta read from decimal text, delta * delta, the
  // product), so |fl(m_ij) - m_ij| <= gamma_11 sum_t |t|; the floating-point magnitude sum is
  // at least (1 - gamma_7) / (1 + gamma_4) of the exact one, which gamma_24 covers with room.
  return 24;
}

// Entrywise bound on M_v(exact D) - M_v(fl D) for one vertex: the data error of D_v (its
// entries fl(a_i * rate), rate_vertices' D_error E) enters P2 D_v in block (1,2) and
// P3 D_v + (P3 D_v)^T in (2,2), so it is at most |P2| E there and |P3| E + (|P3| E)^T in
// (2,2), mirrored. Evaluated in floating point (each entry a sum of at most 2 products) and
// raised by gamma_4, then one ulp and one eta.
MatrixXd vertex_data_error(const Decision& d, const LmiParams& params, const RateVertex& v) {
  const Index n = d.P1.rows();
  const int m = m_block_count(params) * static_cast<int>(n);
  MatrixXd err = MatrixXd::Zero(m, m);
  const MatrixXd E = v.D_error;
  const double g = 1.0 + gamma_up(4);
  const auto raise = [g](MatrixXd A) {
    for (Index j = 0; j < A.cols(); ++j)
      for (Index i = 0; i < A.rows(); ++i) A(i, j) = A(i, j) == 0.0 ? 0.0 : next_up(next_up(A(i, j) * g) + kEta);
    return A;
  };
  const MatrixXd e12 = raise(d.P2.cwiseAbs() * E);
  const MatrixXd p3e = d.P3.cwiseAbs() * E;
  const MatrixXd e22 = raise(p3e + p3e.transpose());
  const Index b1 = m_block_position(params, 1) * n, b2 = m_block_position(params, 2) * n;
  err.block(b1, b2, n, n) = e12;
  err.block(b2, b1, n, n) = e12.transpose();
  err.block(b2, b2, n, n) = e22;
  return err;
}

// One M block: -M proven positive definite with the rounding of forming it (and, for a vertex
// block, the data error of D_v) in the entry error.
DefinitenessProof prove_M_block(const Decision& d, const LmiParams& params, const RateVertex* v, MatrixXd& A) {
  A = -assemble_M(d, params, v);  // negation is exact
  const MatrixXd mag = assemble_M_magnitude(d, params, v);
  const double g6 = gamma_up(m_rounding_count(params));
  MatrixXd err(mag.rows(), mag.cols());
  for (Index j = 0; j < mag.cols(); ++j)
    for (Index i = 0; i < mag.rows(); ++i) err(i, j) = next_up(next_up(g6 * mag(i, j)) + kEta);
  if (v != nullptr) {
    const MatrixXd data = vertex_data_error(d, params, *v);
    for (Index j = 0; j < err.cols(); ++j)
      for (Index i = 0; i < err.rows(); ++i) err(i, j) = add_up(err(i, j), data(i, j));
  }
  return prove_positive_definite(A, err);
}

void check_lmi_M(const Decision& d, const LmiParams& params, Checks& out, Enclosures& enc) {
  if (params.rate_bound == RateBound::Polytopic) {
    // Every one of the 64 vertex blocks, re-formed from the embedded problem's airframe and
    // rate box; one check, naming the first block that fails and the smallest margin.
    double worst = kInf;
    std::string worst_name, failed;
    for (const RateVertex& v : rate_vertices(params)) {
      MatrixXd A;
      const DefinitenessProof p = prove_M_block(d, params, &v, A);
      if (!p.proven) {
        if (failed.empty()) failed = v.name + ": " + p.detail;
        continue;
      }
      enc.push_back({v.name, enclosure_of(p, A)});
      if (p.lower_bound < worst) {
        worst = p.lower_bound;
        worst_name = v.name;
      }
    }
    if (failed.empty()) {
      out.add("lmi-M", true, "proven margin " + sci_lower(worst) + " <= -lambda_max(M_v) for all 64 vertex "
              "blocks (smallest at " + worst_name + "): " + m_claim(params) +
              " [entry error: rounding of forming M_v and the data error of D_v's entries a_i * rate]");
    } else {
      out.add("lmi-M", false, m_claim(params) + " not proven at " + failed);
    }
    return;
  }
  const MatrixXd A = -assemble_M(d, params);  // negation is exact
  // Rounding of forming M (paper form, no decay rate). Every entry is a floating-point sum,
  // left to right from an exact 0 + t1, of at most 5 terms (the Pi11 and Pi22 diagonals: two
  // entries of X or P2, eps3 M1, eps4 M1, gamma), each an exact copy or one product. A term
  // meets at most 4 additions and at most one product, and none meets both 4 additions and a
  // product; counting one more for reading M1, M2 or a fixed eps from its decimal text still
  // gives at most 5 roundings, so |fl(m_ij) - m_ij| <= gamma_5 sum_t |t| (Higham, Lemma 3.1
  // and eq. (3.5)) for the numbers as written in the problem file. assemble_M_magnitude forms
  // sum_t |t| in floating point, which gives at least (1 - gamma_5) sum_t |t|; k = 6 covers
  // that factor, as gamma_5 / (1 - gamma_5) = 5u / (1 - 10u) <= gamma_6. The sound form and a
  // decay rate add terms (m_rounding_count). A product that underflows adds at most eta/2
  // absolutely (sums of subnormals are exact): one eta per entry covers it.
  const MatrixXd mag = assemble_M_magnitude(d, params);
  const double g6 = gamma_up(m_rounding_count(params));
  MatrixXd err(mag.rows(), mag.cols());
  for (Index j = 0; j < mag.cols(); ++j)
    for (Index i = 0; i < mag.rows(); ++i) err(i, j) = next_up(next_up(g6 * mag(i, j)) + kEta);
  const DefinitenessProof p =
      report_definite("lmi-M", m_claim(params), "-lambda_max(M)", A, err, out);
  if (p.proven) enc.push_back({"M", enclosure_of(p, A)});
}

void check_lmi_P(const Decision& d, Checks& out, Enclosures& enc) {
  const Index n = d.P1.rows();
  MatrixXd P(2 * n, 2 * n);
  P << d.P1, d.P2, d.P2.transpose(), d.P3;  // exact copies: no entry error
  const DefinitenessProof p = report_definite("lmi-P", "[[P1, P2], [P2^T, P3]] > 0 (Theorem 1)",
                                              "lambda_min(P)", P, MatrixXd::Zero(2 * n, 2 * n), out);
  if (p.proven) enc.push_back({"P", enclosure_of(p, P)});
}

// S - eps I > 0 (eq. (30)). Only the diagonal is computed: one subtraction, which rounds by at
// most u |s - eps| <= u (|s| + |eps|) (exact under gradual underflow), plus at most u |eps| for
// reading a fixed eps from its decimal text: u (|s| + 2 |eps|) in all.
void check_shifted(const std::string& name, const std::string& block, const std::string& matrix,
                   const MatrixXd& S, double eps, Checks& out, Enclosures& enc) {
  const Index n = S.rows();
  MatrixXd A = S;
  MatrixXd err = MatrixXd::Zero(n, n);
  for (Index i = 0; i < n; ++i) {
    A(i, i) = S(i, i) - eps;
    err(i, i) = next_up(kUnitRoundoff * next_up(std::fabs(S(i, i)) + 2.0 * std::fabs(eps)));
  }
  const DefinitenessProof p =
      report_definite(name, matrix + " > 0 (30)", "lambda_min(" + matrix + ")", A, err, out);
  if (p.proven) enc.push_back({block, enclosure_of(p, A)});
}

void check_gamma(const Decision& d, Checks& out, Enclosures& enc) {
  out.add("gamma", d.gamma > 0.0,
          "gamma = " + num(d.gamma) + (d.gamma > 0.0 ? " > 0" : " is not > 0"));
  enc.push_back({"gamma", {-d.gamma, -d.gamma, std::max(1.0, std::fabs(d.gamma))}});  // exact
}

// The hard bounds min - eps_i <= 0 and eps_i - max <= 0 of the free multipliers: 1 x 1 blocks
// of one subtraction each.
void bound_enclosures(const Decision& d, const LmiParams& params, Enclosures& enc) {
  for (std::size_t i = 0; i < static_cast<std::size_t>(epsilon_count(params)); ++i) {
    const EpsilonSpec& spec = params.epsilon[i];
    if (!spec.free) continue;
    const std::string name = "eps" + std::to_string(i + 1);
    const double e = d.epsilon[i];
    enc.push_back({name + "-min", {add_down(spec.min, -e), add_up(spec.min, -e),
                                   std::max({1.0, std::fabs(spec.min), std::fabs(e)})}});
    enc.push_back({name + "-max", {add_down(e, -spec.max), add_up(e, -spec.max),
                                   std::max({1.0, std::fabs(spec.max), std::fabs(e)})}});
  }
}

// |x|_2 of the decision vector in build_lmi's packing (P1, P3 upper triangles, P2, X, Y in
// full, gamma, the free eps), rounded up: every term is a square, so rounding each step up
// bounds the sum.
double decision_norm_upper(const Decision& d, const LmiParams& params) {
  double sq = 0.0;
  const auto add = [&sq](double v) { sq = add_up(sq, mul_up(v, v)); };
  const Index n = d.P1.rows();
  for (const MatrixXd* S : {&d.P1, &d.P3})
    for (Index i = 0; i < n; ++i)
      for (Index j = i; j < n; ++j) add((*S)(i, j));
  for (const MatrixXd* F : {&d.P2, &d.X, &d.Y})
    for (Index i = 0; i < F->rows(); ++i)
      for (Index j = 0; j < F->cols(); ++j) add((*F)(i, j));
  add(d.gamma);
  for (std::size_t i = 0; i < static_cast<std::size_t>(epsilon_count(params)); ++i)
    if (params.epsilon[i].free) add(d.epsilon[i]);
  return sqrt_up(sq);
}

// The problem's claim is about |x|_2 <= radius (feasp's ball): a point outside it proves
// nothing about that ball, and would let a feasible and an infeasible certificate of the same
// problem both verify.
void check_radius(const Decision& d, const LmiParams& params, Checks& out) {
  const double norm = decision_norm_upper(d, params);
  const bool ok = norm <= params.radius;
  out.add("radius", ok,
          "|x|_2 <= " + detail::sci3(norm) + (ok ? " <= " : " exceeds ") + "the problem's radius " +
              detail::sci3(params.radius) + (ok ? "" : ": the point is outside the ball the problem asks about"));
}

bool within(double reported, const Enclosure& e) {
  const double tol = kReportedRtol * e.scale;
  return reported >= e.lo - tol && reported <= e.hi + tol;
}

// The reported lambda_max of every block against the proven enclosures, and feasp's t.
void check_reported_feasible(const Certificate& cert, const LmiParams& params,
                             const Enclosures& enc, Checks& out) {
  const Lmi lmi = build_lmi(params);
  std::string bad;
  if (cert.block_names.size() != lmi.blocks.size()) {
    bad = std::to_string(cert.block_names.size()) + " blocks reported, the problem's LMI has " +
          std::to_string(lmi.blocks.size());
  }
  double t_floor = -kInf;   // proven lower bound on max over relaxed blocks of lambda_max
  double t_ceiling = -kInf; // proven upper bound on it, when every relaxed block has one
  bool ceiling_known = true;
  double t_scale = 1.0;
  for (std::size_t k = 0; k < lmi.blocks.size() && bad.empty(); ++k) {
    const AffineBlock& b = lmi.blocks[k];
    if (cert.block_names[k] != b.name) {
      bad = "block " + std::to_string(k) + " is reported as '" + cert.block_names[k] +
            "', the problem's LMI has '" + b.name + "'";
      break;
    }
    const auto it = std::find_if(enc.begin(), enc.end(),
                                 [&b](const auto& e) { return e.first == b.name; });
    if (it == enc.end()) {  // that block's proof failed: already a failed check
      if (b.relaxed) ceiling_known = false;
      continue;
    }
    const Enclosure& e = it->second;
    const double reported = cert.lambda_max[k];
    if (!within(reported, e)) {
      bad = "reported lambda_max(" + b.name + ") = " + sci6(reported) +
            " is outside the proven [" + sci6(e.lo) + ", " + sci6(e.hi) + "]";
    }
    if (b.relaxed) {
      t_floor = std::max(t_floor, e.lo);
      t_ceiling = std::max(t_ceiling, e.hi);
      t_scale = std::max(t_scale, e.scale);
    }
  }
  out.add("blocks", bad.empty(),
          bad.empty() ? "every reported lambda_max lies in its proven enclosure (within " +
                            detail::sci3(kReportedRtol) + " of the block's largest entry)"
                      : bad);

  // Which point t belongs to is the embedded problem's objective (digest-protected; the
  // certificate's own label is checked against it in note_unproven). With feasibility, t is
  // feasp's value at this point and bounds every relaxed block from above. After max-decay or
  // analytic-center the point is phase 2's and t is phase 1's value at a point the certificate
  // does not carry: what is provable for any objective is that this point, inside the ball and
  // the hard bounds, has t* <= max_k lambda_max(F_k), so the dual bound t_lower cannot exceed
  // the proven upper bound on it.
  const double tol = kReportedRtol * t_scale;
  ceiling_known = ceiling_known && bad.empty() && std::isfinite(t_ceiling);
  std::string t_bad;
  std::string t_text = "t = " + sci6(cert.t);
  if (!(cert.t < 0.0)) {
    t_bad = t_text + " is not < 0, which a feasible claim needs";
  } else if (params.objective == Objective::Feasibility) {
    if (cert.t < t_floor - tol) {
      t_bad = t_text + " is below the proven max_k lambda_max(F_k) >= " + sci6(t_floor) +
              " of the relaxed blocks: F_k(x) <= t I cannot hold";
    } else {
      t_text += " >= proven max_k lambda_max(F_k) >= " + sci6(t_floor) + " (relaxed blocks)";
    }
  } else {
    t_text += " < 0 is phase 1's value at a point the certificate does not carry (the point is the " +
              std::string(to_string(params.objective)) + " one): not proven beyond t >= t_lower";
  }
  if (t_bad.empty() && !(cert.t_lower <= cert.t)) {
    t_bad = "t_lower = " + sci6(cert.t_lower) + " exceeds t = " + sci6(cert.t);
  }
  std::string lower_text = "t_lower = " + sci6(cert.t_lower);
  if (t_bad.empty() && ceiling_known) {
    if (cert.t_lower > t_ceiling + tol) {
      t_bad = lower_text + " exceeds the proven max_k lambda_max(F_k) <= " + sci6(t_ceiling) +
              " of the relaxed blocks at this point, an upper bound on t*: it is no lower bound on t*";
    } else {
      lower_text += " <= proven max_k lambda_max(F_k) <= " + sci6(t_ceiling) +
                    " at this point (t* <= that; that t_lower is a lower bound on t* is not proven)";
    }
  } else if (t_bad.empty()) {
    lower_text += " not checked (no proven bound on every relaxed block: see the failed checks)";
  }
  out.add("t", t_bad.empty(), t_bad.empty() ? t_text + "; " + lower_text : t_bad);
}

// The certificate's top-level objective is outside the digest: it must agree with the embedded
// problem's lmi.objective, which decides how t is checked (a relabelled certificate would
// otherwise choose a check it passes).
void note_unproven(const Certificate& cert, const LmiParams& params, Checks& out) {
  if (cert.objective != params.objective) {
    out.add("objective", false,
            "the certificate's objective '" + std::string(to_string(cert.objective)) +
                "' is not its embedded problem's lmi.objective '" + to_string(params.objective) +
                "' (the label is outside the digest; synth records an --objective in the embedded problem)");
    out.add("solver", true,
            "solver section (engine, iterations, mu, gap, seconds, message) is informational: not "
            "checked");
    return;
  }
  std::string what;
  switch (cert.objective) {
    case Objective::Feasibility:
      what = "feasibility: only this point's strict feasibility is proven, not that t* is minimal";
      break;
    case Objective::MaxDecay:
      what = "max-decay: optimality of gamma = " + num(cert.decision.gamma) + " is not proven";
      break;
    case Objective::AnalyticCenter:
      what = "analytic-center: centrality of the point is not proven";
      break;
  }
  if (cert.status != SolveStatus::Feasible) {
    what = std::string(to_string(cert.objective)) + ": not used by an infeasibility proof";
  }
  out.add("objective", true, "recorded objective = the embedded problem's lmi.objective; " + what);
  out.add("solver", true,
          "solver section (engine, iterations, mu, gap, seconds, message) is informational: not "
          "checked");
}

// ||G - R||_F / ||R||_F, with 0/0 = 0.
double relative_error(const MatrixXd& G, const MatrixXd& R) {
  const double diff = (G - R).norm();
  const double scale = R.norm();
  if (diff == 0.0) return 0.0;
  return scale > 0.0 ? diff / scale : kInf;
}

// Solves S L = B for symmetric S by LDLT with pivoting: another factorisation than the LU of
// extract_gains, so a wrong certificate cannot agree with it by sharing a route.
std::optional<MatrixXd> solve_symmetric(const MatrixXd& S, const MatrixXd& B) {
  const Eigen::LDLT<MatrixXd> ldlt(S);
  if (ldlt.info() != Eigen::Success) return std::nullopt;
  const Eigen::VectorXd D = ldlt.vectorD();
  if ((D.array() == 0.0).any() || !D.allFinite()) return std::nullopt;
  MatrixXd L = ldlt.solve(B);
  if (!L.allFinite()) return std::nullopt;
  return L;
}

void check_gains(const Certificate& cert, double rtol, Checks& out) {
  if (!(rtol > 0.0 && rtol <= kMaxGainRtol)) {
    out.add("gains", false,
            "tolerance " + detail::sci3(rtol) + " is outside (0, " + detail::sci3(kMaxGainRtol) +
                "]: the gains were not checked");
    return;
  }
  const Decision& d = cert.decision;
  const Index n = d.P1.rows();
  const Gains& g = cert.gains;
  if (g.L1.size() == 0 || g.L2.size() == 0) {
    out.add("gains", false, "a feasible certificate must carry gains L1, L2");
    return;
  }
  if (g.L1.rows() != n || g.L1.cols() != n || g.L2.rows() != n || g.L2.cols() != n) {
    out.add("gains", false,
            "gains are " + std::to_string(g.L1.rows()) + "x" + std::to_string(g.L1.cols()) +
                " and " + std::to_string(g.L2.rows()) + "x" + std::to_string(g.L2.cols()) +
                ", the variables are " + std::to_string(n) + "x" + std::to_string(n));
    return;
  }
  const std::optional<MatrixXd> L1 = solve_symmetric(d.P1, d.X);  // L1 = P1^-1 X (Theorem 1)
  const std::optional<MatrixXd> L2 =
      solve_symmetric(d.P3, MatrixXd(d.Y.transpose()));  // L2 = P3^-1 Y^T
  if (!L1 || !L2) {
    out.add("gains", false, std::string(!L1 ? "P1" : "P3") + " is singular: no gains to compare");
    return;
  }
  const double e1 = relative_error(g.L1, *L1);
  const double e2 = relative_error(g.L2, *L2);
  const bool ok = e1 <= rtol && e2 <= rtol;
  out.add("gains", ok,
          "relative error |L1 - P1^-1 X|_F / |P1^-1 X|_F = " + detail::sci3(e1) +
              ", |L2 - P3^-1 Y^T|_F / |P3^-1 Y^T|_F = " + detail::sci3(e2) + (ok ? " <= " : ", tolerance ") +
              detail::sci3(rtol));
}

// What a dual proof says about feasp's t: for |x|_2 <= R with F_k(x) <= t I on the relaxed
// blocks and F_k(x) <= 0 on the hard ones, c0 - R |r|_2 <= sum_k <Z_k, F_k(x)>
// <= t sum_relaxed tr(Z_k), so t* >= (c0 - R |r|_2) / sum_relaxed tr(Z_k). The recorded t
// is feasp's value at a point of that ball, an upper bound on t*: below the bound it is false.
void check_reported_infeasible(const Certificate& cert, const LmiParams& params,
                               const DualProof& p, Checks& out) {
  double floor = -kInf;
  if (p.proven && p.relaxed_trace_upper > 0.0 && std::isfinite(p.relaxed_trace_upper)) {
    const double slack = p.residual_l2_upper == 0.0 ? 0.0 : mul_up(params.radius, p.residual_l2_upper);
    const double numerator = add_down(p.objective_lower, -slack);
    floor = numerator >= 0.0 ? div_down(numerator, p.relaxed_trace_upper)
                             : -kInf;  // the bound says nothing about t's sign then
  }
  std::string bad;
  std::string text = "t = " + sci6(cert.t);
  if (std::isfinite(floor)) {
    if (cert.t < floor) {
      bad = text + " is below the dual's proven t* >= " + sci6(floor) + " within radius " +
            detail::sci3(params.radius);
    } else {
      text += " >= the dual's proven t* >= " + sci6(floor) + " within radius " + detail::sci3(params.radius);
    }
  } else {
    text += " (the dual gives no lower bound on t* to check it against)";
  }
  if (bad.empty() && !(cert.t_lower <= cert.t)) {
    bad = "t_lower = " + sci6(cert.t_lower) + " exceeds t = " + sci6(cert.t);
  }
  out.add("t", bad.empty(),
          bad.empty() ? text + "; t_lower = " + sci6(cert.t_lower) +
                            " and the blocks' lambda_max (at the last iterate) are not proven"
                      : bad);
}

std::optional<DualProof> check_dual(const Certificate& cert, const LmiParams& params, Checks& out) {
  const Lmi lmi = build_lmi(params);
  if (cert.dual.empty()) {
    out.add("dual", false, "an infeasible certificate must carry the dual matrices Z_k");
    return std::nullopt;
  }
  if (cert.dual.size() != lmi.blocks.size()) {
    out.add("dual", false,
            std::to_string(cert.dual.size()) + " dual blocks, the problem's LMI has " +
                std::to_string(lmi.blocks.size()));
    return std::nullopt;
  }
  std::vector<MatrixXd> Z;
  double asymmetry = 0.0;
  for (std::size_t k = 0; k < lmi.blocks.size(); ++k) {
    const AffineBlock& b = lmi.blocks[k];
    const DualBlock& z = cert.dual[k];
    if (z.name != b.name || z.Z.rows() != b.size || z.Z.cols() != b.size) {
      out.add("dual", false,
              "dual block " + std::to_string(k) + " is '" + z.name + "' " +
                  std::to_string(z.Z.rows()) + "x" + std::to_string(z.Z.cols()) +
                  ", the problem's LMI has '" + b.name + "' " + std::to_string(b.size) + "x" +
                  std::to_string(b.size));
      return std::nullopt;
    }
    // The proof is run on the symmetric part of Z_k, which is exactly symmetric as computed
    // ((a + b) / 2 and (b + a) / 2 round alike) and is checked in full like any dual point:
    // a solver that returns mu S^-1 without symmetrising it still has its proof checked.
    const MatrixXd sym = (z.Z + z.Z.transpose()) * 0.5;
    asymmetry = std::max(asymmetry, (z.Z - z.Z.transpose()).cwiseAbs().maxCoeff());
    Z.push_back(sym);
  }
  // Rounding of forming F_k0 from the problem's decimal numbers (build_lmi): an entry of F_k0
  // is a single term (a fixed eps, 1, min_i or -max_i) or the sum of two (M1 eps3 + M1 eps4 and
  // M2 eps3 + M2 eps4 on the Pi11 and Pi22 diagonals); each term is a product of at most two
  // numbers read from decimal text, so every term meets at most 4 roundings and
  // |fl - exact| <= gamma_4 sum |terms|. The terms of one entry have one sign (M1, M2 >= 0 and
  // eps > 0 by the schema), so sum |terms| = |exact| <= |fl| / (1 - gamma_4), and gamma_5 |fl|
  // bounds the error; one eta per entry covers a product that underflows. The coefficients of
  // F_ki are exact small integers or M1, M2 as read (one rounding, at most one addition when
  // entries are merged): gamma_2 relative. The sound form adds eps7 delta^2 + eps8 delta^2 to
  // Pi22's diagonal (4 terms, 3 additions, a term of 4 roundings: eps and delta read, delta *
  // delta, the product): gamma_7 of |exact| <= |fl| / (1 - gamma_7), covered by gamma_9; its
  // coefficients delta^2 and a decay rate's 2 alpha have two roundings: gamma_3 covers all.
  std::vector<MatrixXd> F0_error;
  const bool longer = params.form == LmiForm::Sound || params.decay_rate != 0.0;
  const double g5 = gamma_up(longer ? 9 : 5);
  for (const AffineBlock& b : lmi.blocks) {
    MatrixXd e(b.size, b.size);
    for (Index j = 0; j < b.size; ++j)
      for (Index i = 0; i < b.size; ++i)
        e(i, j) = b.F0(i, j) == 0.0 ? 0.0 : next_up(next_up(g5 * std::fabs(b.F0(i, j))) + kEta);
    F0_error.push_back(std::move(e));
  }
  // With the polytopic bound the vertex blocks' coefficients include the entries of D_v,
  // fl(a_i * rate), each stored unmerged (no other coefficient of the same variable lands on
  // the same entry: the diagonal of D_v is zero) or doubled exactly; their relative error is
  // at most D_error / |D|. A D_v entry computed as 0 with a non-zero error bound (a_i
  // cancelling to 0 in floating point) has no relative bound: the proof is then refused.
  double coefficient_rtol = gamma_up(longer ? 3 : 2);
  std::string degenerate;
  for (const RateVertex& v : rate_vertices(params)) {
    for (Index j = 0; j < 4; ++j)
      for (Index i = 0; i < 4; ++i) {
        if (v.D_error(i, j) == 0.0) continue;
        if (v.D(i, j) == 0.0) {
          degenerate = v.name;
          continue;
        }
        coefficient_rtol = std::max(coefficient_rtol, div_up(v.D_error(i, j), std::fabs(v.D(i, j))));
      }
  }
  if (!degenerate.empty()) {
    out.add("dual", false, "infeasibility not proven: a coefficient a_i of the airframe rounds to 0 in floating "
            "point, so the vertex blocks' data error (at " + degenerate + ") has no relative bound");
    return std::nullopt;
  }
  const DualProof p = prove_infeasible(lmi, Z, F0_error, coefficient_rtol);
  const std::string numbers =
      "sum <Z,F0> >= " + sci6(p.objective_lower) + ", |r|_2 <= " + sci6(p.residual_l2_upper) +
      ", proven radius " + sci6(p.radius) +
      (asymmetry > 0.0 ? "; Z_k symmetrised, max |Z - Z^T| = " + detail::sci3(asymmetry) : std::string());
  if (!p.proven) {
    out.add("dual", false, "infeasibility not proven: " + p.detail + " (" + numbers + ")");
    return p;
  }
  // The claim is "no strictly feasible x with |x|_2 <= R": a proof for |x|_2 <= radius covers
  // it when radius >= R.
  if (p.radius >= params.radius) {
    out.add("dual", true,
            numbers + " >= problem radius " + detail::sci3(params.radius) +
                ": infeasible within radius " + detail::sci3(params.radius) + " (no x with |x|_2 <= " +
                detail::sci3(params.radius) + " satisfies LMI (31) strictly" +
                (params.rate_bound == RateBound::Polytopic ? " at all 64 vertex blocks" : "") +
                "; the LMI may be feasible outside that ball)");
  } else {
    out.add("dual", false,
            "infeasibility proven only within |x|_2 <= " + detail::sci3(p.radius) +
                ", the problem's radius is " + detail::sci3(params.radius) + " (" + numbers + ")");
  }
  return p;
}

// The recorded summary against the recomputed one, field by field: every recorded field must be
// one the replay produces and every produced field must be recorded; integers (step counts),
// booleans, strings and nulls must be equal, floating-point numbers equal within kReplayRtol
// relative. Returns the first difference, or "" when they agree. The walk follows the
// recomputed summary, which is shallow, so a deeply nested recorded value ends it at once.
std::string replay_difference(const json& recorded, const json& replayed, const std::string& path) {
  const auto shown = [](const json& v) {
    std::string text = v.dump(-1, ' ', false, json::error_handler_t::replace);
    return text.size() > 60 ? text.substr(0, 56) + " ..." : text;
  };
  const std::string where = path.empty() ? "/" : path;
  if (replayed.is_object()) {
    if (!recorded.is_object()) return where + ": recorded " + shown(recorded) + ", replay gives an object";
    for (const auto& [key, value] : recorded.items()) {
      if (!replayed.contains(key)) {
        return path + "/" + key + ": recorded, but the replay has no such field";
      }
    }
    for (const auto& [key, value] : replayed.items()) {
      const auto it = recorded.find(key);
      if (it == recorded.end()) return path + "/" + key + ": missing from the recorded summary";
      std::string diff = replay_difference(*it, value, path + "/" + key);
      if (!diff.empty()) return diff;
    }
    return "";
  }
  if (replayed.is_array()) {
    if (!recorded.is_array() || recorded.size() != replayed.size()) {
      return where + ": recorded " + shown(recorded) + ", replay gives " + shown(replayed);
    }
    for (std::size_t i = 0; i < replayed.size(); ++i) {
      std::string diff = replay_difference(recorded[i], replayed[i], path + "/" + std::to_string(i));
      if (!diff.empty()) return diff;
    }
    return "";
  }
  if (replayed.is_number_float()) {
    if (recorded.is_number()) {
      const double a = recorded.get<double>();
      const double b = replayed.get<double>();
      if (a == b || std::fabs(a - b) <= kReplayRtol * std::max(std::fabs(a), std::fabs(b))) return "";
      return where + ": recorded " + sci6(a) + ", replay gives " + sci6(b) + " (beyond " +
             detail::sci3(kReplayRtol) + " relative)";
    }
  } else if (replayed.is_number()) {
    if (recorded.is_number_integer() && recorded == replayed) return "";
  } else if (recorded == replayed) {
    return "";
  }
  return where + ": recorded " + shown(recorded) + ", replay gives " + shown(replayed);
}

// The integration settings the certificate's replay records, if they are ones a verdict can
// rest on.
std::optional<SimulationSettings> recorded_settings(const Certificate& cert, std::string& why) {
  if (!cert.replay) {
    why = "the certificate records no replay summary";
    return std::nullopt;
  }
  const IntegrationInfo& in = cert.replay->integration;
  SimulationSettings set;
  set.integrator = in.method;
  set.rtol = in.rtol;
  set.atol = in.atol;
  set.step = in.step;
  if (!(set.rtol > 0 && set.rtol <= kLoosestReplayRtol && set.atol > 0 &&
        set.atol <= kLoosestReplayAtol && std::isfinite(set.step) && set.step >= 0)) {
    why = "recorded integration settings (rtol " + detail::sci3(set.rtol) + ", atol " + detail::sci3(set.atol) +
          ") are looser than rtol " + detail::sci3(kLoosestReplayRtol) + ", atol " +
          detail::sci3(kLoosestReplayAtol) + ": a verdict would depend on them";
    return std::nullopt;
  }
  return set;
}

std::string box_text(const std::optional<Eigen::Vector3d>& rates, const std::optional<Eigen::Vector2d>& attitude) {
  std::string text;
  if (rates) text += "rate box " + vec_text({(*rates)(0), (*rates)(1), (*rates)(2)}) + " rad/s";
  if (attitude) text += (text.empty() ? "" : ", ") + std::string("attitude box ") + vec_text({(*attitude)(0), (*attitude)(1)}) + " rad";
  return text;
}

// The vertex blocks the certificate records must be exactly those re-formed from the embedded
// problem (names, order and the six signed rate values of each).
bool check_vertices(const Certificate& cert, const LmiParams& params, Checks& out) {
  const std::vector<RateVertex> vs = rate_vertices(params);
  const auto& rec = cert.lmi_data.vertices;
  std::string bad;
  if (rec.size() != vs.size()) {
    bad = std::to_string(rec.size()) + " vertices recorded, the problem's rate box has " + std::to_string(vs.size());
  }
  for (std::size_t k = 0; k < vs.size() && bad.empty(); ++k) {
    if (rec[k].first != vs[k].name) {
      bad = "vertex " + std::to_string(k) + " is recorded as '" + rec[k].first + "', the problem's is '" + vs[k].name + "'";
    } else if (rec[k].second != vs[k].rates) {
      bad = "vertex " + vs[k].name + " records rates " + vec_text({rec[k].second.begin(), rec[k].second.end()}) +
            ", the problem's rate box gives " + vec_text({vs[k].rates.begin(), vs[k].rates.end()});
    }
  }
  out.add("vertices", bad.empty(),
          bad.empty() ? "the 64 recorded vertices (names and signed rates) are those of the problem's rate box" : bad);
  return bad.empty();
}

// The form label and the domain the certificate claims must be the digest-protected embedded
// problem's: a relabelled form would be checked as the wrong LMI, an enlarged box would claim
// a domain the LMI data was not derived over.
bool check_form(const Certificate& cert, const LmiParams& params, Checks& out) {
  const LmiData& d = cert.lmi_data;
  std::string bad;
  if (d.form != params.form) {
    bad = "recorded form '" + std::string(to_string(d.form)) + "' differs from the embedded problem's '" +
          to_string(params.form) + "'";
  } else if (d.rates.has_value() != params.rate_box.has_value() || (d.rates && *d.rates != *params.rate_box)) {
    bad = "recorded rate box differs from the embedded problem's lmi.lipschitz.rates";
  } else if (d.rate_bound != params.rate_bound) {
    bad = "recorded rate bound '" + std::string(to_string(d.rate_bound)) + "' differs from the embedded problem's '" +
          to_string(params.rate_bound) + "'";
  } else if (d.attitude.has_value() != params.attitude_box.has_value() ||
             (d.attitude && *d.attitude != *params.attitude_box)) {
    bad = "recorded attitude box differs from the embedded problem's lmi.lipschitz.attitude";
  }
  const std::string version = cert.format_version < 2 ? " (format version 1: read as the paper form, version-1 fields)" : "";
  const std::string bound = params.rate_bound == RateBound::Polytopic ? ", polytopic rate bound" : "";
  out.add("form", bad.empty(), bad.empty() ? std::string(to_string(params.form)) + " form" + bound + version : bad);
  if (bad.empty() && params.rate_bound == RateBound::Polytopic) return check_vertices(cert, params, out);
  return bad.empty();
}

// The LMI data the certificate claims to have been solved with must be at least what the
// embedded problem gives (the LMI only gets harder as M1, M2 grow, since eps3, eps4 > 0, and as
// delta grows, since eps7, eps8 > 0), and the proof then uses the recorded data.
bool check_lmi_data(const Certificate& cert, const LmiParams& params, Checks& out) {
  const LmiData& d = cert.lmi_data;
  const bool sound = params.form == LmiForm::Sound;
  const bool derived = params.rate_box.has_value();
  std::string numbers = "recorded M1 = " + num(d.M1) + ", M2 = " + num(d.M2) +
                        (sound ? ", delta = " + num(d.delta) : "") + "; from the problem M1 = " +
                        num(params.M1) + ", M2 = " + num(params.M2) +
                        (sound ? ", delta = " + num(params.delta) : "") +
                        (derived ? " (airframe over the " + box_text(params.rate_box, params.attitude_box) + ", rounded up)" : "");
  const bool data_ok = d.M1 >= params.M1 && d.M2 >= params.M2 && std::isfinite(d.M1) && std::isfinite(d.M2) &&
                       (!sound || (d.delta >= params.delta && std::isfinite(d.delta)));
  if (!data_ok) {
    out.add("lmi-data", false, "the LMI data is smaller than the problem's: " + numbers);
    return false;
  }
  out.add("lmi-data", true, numbers);
  return true;
}

// What a valid certificate of this form proves, in one line (and no more than that).
void note_claim(const Certificate& cert, const LmiParams& params, bool off_nominal_replay, Checks& out) {
  if (cert.status != SolveStatus::Feasible) return;
  const std::string decay = params.decay_rate > 0.0 ? " with decay rate alpha = " + num(params.decay_rate) +
                                                          " (V3' <= -2 alpha V3)" : "";
  std::string claim;
  if (params.form == LmiForm::Paper) {
    claim = "paper form: LMI (31) holds" + decay + "; its derivation takes f1(x1) = I, so the observer-error "
            "bound of Theorem 1 is not proven where roll or pitch is non-zero";
  } else if (params.rate_box) {
    claim = "sound form: the observer-error bound of Theorem 1" + decay + " holds for trajectories whose x1 "
            "stays in the attitude box and whose x2, x2hat stay in the rate box (" +
            box_text(params.rate_box, params.attitude_box) + "); that the boxes hold is checked on the "
            "replayed trajectory only";
  } else {
    claim = "sound form with typed-in data: the observer-error bound of Theorem 1" + decay + " holds where "
            "|F|^2 <= M1 |x1til|^2 + M2 |x2til|^2 and |H(Omega) - I|_2 <= delta; the tool did not derive "
            "M1, M2, delta, so that domain is not stated";
  }
  if (off_nominal_replay) {
    claim += "; the embedded scenario is off nominal, so its replay is empirical: the proof does not cover it";
  }
  out.add("claim", true, claim);
}

// The replay's domain ratios, and whether the run stayed in the certified domain.
std::string domain_text(const LmiParams& params, const SimulationSummary& s) {
  if (!params.rate_box) return "";
  std::string text = ", max |w|/rate box = " + vec_text({s.max_rate_ratio(0), s.max_rate_ratio(1), s.max_rate_ratio(2)});
  if (s.max_attitude_ratio) {
    text += ", max |phi|, |theta| / attitude box = " + vec_text({(*s.max_attitude_ratio)(0), (*s.max_attitude_ratio)(1)});
  }
  const bool left = s.failure && s.failure->kind == FailureKind::Domain;
  if (left) return text + " (the run left the certified domain)";
  if (!decided(s) || !s.constraints_held) return text;
  return text + (params.attitude_box ? " (x1 stayed in the attitude box, x2 and x2hat in the rate box)"
                                     : " (x2 and x2hat stayed in the rate box)");
}

// The replay summary in the certificate's format version: version 1 has no max_attitude_ratio
// (it had no attitude box, so the field is null in the replay); certificates written before
// actuator limits have no max_actuator_ratio (null without airframe.limits).
json replayed_as_recorded(const Certificate& cert, const json& recorded, const SimulationSummary& s) {
  json j = to_json(s);
  if (cert.format_version < 2 && j.at("max_attitude_ratio").is_null()) j.erase("max_attitude_ratio");
  if (recorded.is_object() && !recorded.contains("max_actuator_ratio") && j.at("max_actuator_ratio").is_null()) {
    j.erase("max_actuator_ratio");
  }
  return j;
}

// `recorded` is the certificate's replay as written, so that a field the typed summary does not
// know is still compared (and named) rather than dropped.
void check_replay(const Certificate& cert, const json& recorded_json, const Problem& problem, bool required,
                  Checks& out) {
  if (!problem.scenario || !problem.controller) {
    if (cert.replay) {
      out.add("replay", false,
              "the certificate records a replay summary, but the embedded problem has no "
              "controller and scenario to replay");
    } else if (required) {
      out.add("replay", false,
              "--require-replay: the embedded problem has no controller and scenario, so the "
              "gains were not replayed (pin the problem file with --problem)");
    } else {
      out.add("replay", true, "no scenario: nothing to replay");
    }
    return;
  }
  std::string unusable;
  const std::optional<SimulationSettings> recorded = recorded_settings(cert, unusable);
  SimulationSummary s;
  try {
    s = replay(problem, cert, recorded.value_or(SimulationSettings{}));
  } catch (const InputError& e) {
    out.add("replay", false, std::string("cannot replay the closed loop: ") + e.what());
    return;
  }
  const std::vector<double> e1(s.max_e1_ratio.data(), s.max_e1_ratio.data() + 4);
  const std::vector<double> e2(s.max_e2_ratio.data(), s.max_e2_ratio.data() + 4);
  // The Lipschitz-type ratio is reported, not judged: above 1 the LMI's assumption did not
  // hold along this run, so the replay (not the theorem) is what shows these bounds held.
  const std::string ratios =
      "max |e1|/kb1 = " + vec_text(e1) + ", max |e2|/kb2 = " + vec_text(e2) +
      ", max |F|^2/(M1|x1til|^2 + M2|x2til|^2) = " + num(s.max_lipschitz_ratio) +
      (s.max_lipschitz_ratio > 1.0 ? " (> 1: the LMI's Lipschitz-type bound did not hold along this run)" : "") +
      domain_text(problem.lmi, s) +
      (s.max_actuator_ratio ? ", max actuator use / limits (thrust, tau) = " +
                                  vec_text({s.max_actuator_ratio->thrust, s.max_actuator_ratio->torque(0),
                                            s.max_actuator_ratio->torque(1), s.max_actuator_ratio->torque(2)})
                            : std::string());
  std::string bad;
  if (!decided(s)) {
    bad = "the replay gives no verdict: " + s.failure->reason;
  } else if (!s.constraints_held) {
    bad = !s.failure                                  ? "the closed loop with the certified gains violates a constraint"
          : s.failure->kind == FailureKind::Domain   ? "the closed loop with the certified gains leaves the certified domain"
          : s.failure->kind == FailureKind::Actuator ? "the closed loop with the certified gains exceeds an actuator limit"
                                                     : "the closed loop with the certified gains violates a constraint";
    if (s.failure) {
      bad += " at t = " + num(s.failure->time) +
             (s.failure->channel.empty() ? "" : " (" + s.failure->channel + ")") + ": " +
             s.failure->reason;
    }
  }
  const std::string why = !unusable.empty() ? unusable
                          : replay_difference(recorded_json, replayed_as_recorded(cert, recorded_json, s), "/replay");
  if (!why.empty()) bad += (bad.empty() ? "" : "; ") + why;
  const std::string empirical = s.empirical ? std::string(empirical_note()) + "; " : "";
  out.add("replay", bad.empty(),
          empirical +
              (bad.empty() ? std::string("every constraint held, every recorded field agrees with "
                                         "the replay; ")
                           : bad + "; ") +
              ratios);
}

}  // namespace

Verdict verify_certificate(const nlohmann::json& certificate, const VerifyOptions& options) {
  // Before anything recursive (the schema validator, copies, the digest's serialiser): a deeply
  // nested value would otherwise exhaust the stack.
  require_nesting_depth(certificate, kMaxNestingDepth);
  const Certificate cert = certificate_from_json(certificate);

  Verdict v;
  v.status = to_string(cert.status);
  Checks out;
  check_digest(cert, options, out);

  std::optional<Problem> problem;
  try {
    problem = problem_from_json(cert.problem);
    out.add("problem", true,
            "embedded problem '" + problem->name + "' is valid (" +
                std::to_string(problem->lmi.channels) + " channels)");
  } catch (const InputError& e) {
    out.add("problem", false, std::string("embedded problem is invalid: ") + e.what());
  }

  const bool decided = check_status(cert, out);
  if (problem && decided) {
    LmiParams params = problem->lmi;
    const bool form_ok = check_form(cert, params, out);
    if (cert.status == SolveStatus::Feasible && form_ok && check_lmi_data(cert, params, out)) {
      params.M1 = cert.lmi_data.M1;
      params.M2 = cert.lmi_data.M2;
      if (params.form == LmiForm::Sound) params.delta = cert.lmi_data.delta;
    }
    if (cert.status == SolveStatus::Feasible) {
      if (check_variables(cert.decision, params, out)) {
        Enclosures enc;
        check_epsilon(cert, params, out);
        check_radius(cert.decision, params, out);
        check_lmi_M(cert.decision, params, out, enc);
        check_lmi_P(cert.decision, out, enc);
        check_shifted("lmi-P1-eps5", "P1-eps5", "P1 - eps5 I", cert.decision.P1,
                      cert.decision.epsilon[4], out, enc);
        check_shifted("lmi-P3-eps6", "P3-eps6", "P3 - eps6 I", cert.decision.P3,
                      cert.decision.epsilon[5], out, enc);
        check_gamma(cert.decision, out, enc);
        bound_enclosures(cert.decision, params, enc);
        check_reported_feasible(cert, params, enc, out);
        check_gains(cert, options.gain_rtol, out);
        if (options.replay) check_replay(cert, certificate.at("replay"), *problem, options.require_replay, out);
      }
    } else {
      if (cert.gains.L1.size() != 0 || cert.gains.L2.size() != 0) {
        out.add("gains", false,
                "an infeasible certificate must not carry gains (gains must be null): no LMI "
                "solution certifies them");
      }
      const std::optional<DualProof> dual = check_dual(cert, params, out);
      if (dual) check_reported_infeasible(cert, params, *dual, out);
      if (options.require_replay) {
        out.add("feasible", false,
                "LMI infeasible (t* = " + sci6(cert.t) + "): --require-replay needs a feasible certificate, "
                "with gains to replay");
      }
    }
    note_unproven(cert, params, out);
    note_claim(cert, params, off_nominal(*problem), out);
  }

  v.checks = out.take();
  v.valid = std::all_of(v.checks.begin(), v.checks.end(), [](const Check& c) { return c.passed; });
  return v;
}

nlohmann::json to_json(const Verdict& v) {
  json checks = json::array();
  for (const Check& c : v.checks) {
    checks.push_back({{"name", c.name}, {"passed", c.passed}, {"detail", c.detail}});
  }
  return {{"valid", v.valid}, {"status", v.status}, {"checks", checks}};
}

}  // namespace helisynth
