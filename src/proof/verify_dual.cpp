// The proof of an infeasible certificate: its dual matrices re-proven against the LMI rebuilt from
// the problem (prove_infeasible), and what the solver reported checked against that proof.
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

namespace {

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
std::vector<MatrixXd> f0_error_bounds(const Lmi& lmi, const LmiParams& params) {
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
  return F0_error;
}

// With the polytopic bound the vertex blocks' coefficients include the entries of D_v,
// fl(a_i * rate), each stored unmerged (no other coefficient of the same variable lands on
// the same entry: the diagonal of D_v is zero) or doubled exactly; their relative error is
// at most D_error / |D|. A D_v entry computed as 0 with a non-zero error bound (a_i
// cancelling to 0 in floating point) has no relative bound: the proof is then refused.
// Empty `degenerate` unless such an entry exists (then it names the vertex).
double coefficient_rtol_bound(const LmiParams& params, std::string& degenerate) {
  const bool longer = params.form == LmiForm::Sound || params.decay_rate != 0.0;
  double coefficient_rtol = gamma_up(longer ? 3 : 2);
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
  return coefficient_rtol;
}

}  // namespace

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
  const std::vector<MatrixXd> F0_error = f0_error_bounds(lmi, params);
  std::string degenerate;
  const double coefficient_rtol = coefficient_rtol_bound(params, degenerate);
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

}  // namespace helisynth::verify_detail
