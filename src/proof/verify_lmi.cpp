// The primal proofs of a feasible certificate: every block of the LMI rebuilt from the problem and
// the stored variables, its definiteness proven with rounding bounds, and what the solver reported
// checked against the proven enclosures.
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
#include "proof/verify_checks.hpp"

namespace helisynth::verify_detail {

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

}  // namespace helisynth::verify_detail
