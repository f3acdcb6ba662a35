#pragma once
// Internal to src/proof/verify*.cpp: the verifier's shared vocabulary (a check list, proven
// enclosures, number formatting) and the checks each file defines for verify_certificate.
#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "helisynth/certificate.hpp"
#include "helisynth/closed_loop.hpp"
#include "helisynth/lmi.hpp"
#include "helisynth/verify.hpp"
#include "proof/directed_rounding.hpp"
#include "formats/format.hpp"

namespace helisynth::verify_detail {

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
inline constexpr double kReplayRtol = 1e-9;
// Integration settings looser than these give a replay whose verdict could depend on them;
// a certificate recording them is not replayed.
inline constexpr double kLoosestReplayRtol = 1e-6;
inline constexpr double kLoosestReplayAtol = 1e-8;
// What the solver reported (lambda_max, t) was computed in floating point by another route
// (the affine builder, another eigensolver): it may sit outside the proven enclosure by that
// route's rounding, a few ulps of the block's largest entry. 1e-8 of it is far above that and
// far below any difference that matters.
inline constexpr double kReportedRtol = 1e-8;
// A proven lower bound as text, rounded toward zero so that the printed number is itself a
// valid bound (the 1e-6 relative nudge exceeds the half-unit rounding of "%.6e").
inline std::string sci_lower(double v) {
  return detail::sci6(v > 0.0 ? v * (1.0 - 1e-6) : v * (1.0 + 1e-6));
}
using detail::sci6;
inline std::string num(double v) { return detail::num6(v); }
inline std::string vec_text(const std::vector<double>& v) {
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
inline double gamma_up(int k) { return detail::gamma_up(k); }
// Proven enclosure [lo, hi] of lambda_max(F_k) of one block at the certificate's point, and the
// scale (largest entry, at least 1) its reported value is compared at.
struct Enclosure {
  double lo = -kInf, hi = kInf, scale = 1.0;
};
using Enclosures = std::vector<std::pair<std::string, Enclosure>>;

// The checks, by the file that defines them.
// verify_lmi.cpp

void check_lmi_M(const Decision& d, const LmiParams& params, Checks& out, Enclosures& enc);

void check_lmi_P(const Decision& d, Checks& out, Enclosures& enc);

// S - eps I > 0 (eq. (30)). Only the diagonal is computed: one subtraction, which rounds by at
// most u |s - eps| <= u (|s| + |eps|) (exact under gradual underflow), plus at most u |eps| for
// reading a fixed eps from its decimal text: u (|s| + 2 |eps|) in all.
void check_shifted(const std::string& name, const std::string& block, const std::string& matrix,
                   const MatrixXd& S, double eps, Checks& out, Enclosures& enc);

void check_gamma(const Decision& d, Checks& out, Enclosures& enc);

// The hard bounds min - eps_i <= 0 and eps_i - max <= 0 of the free multipliers: 1 x 1 blocks
// of one subtraction each.
void bound_enclosures(const Decision& d, const LmiParams& params, Enclosures& enc);

// The problem's claim is about |x|_2 <= radius (feasp's ball): a point outside it proves
// nothing about that ball, and would let a feasible and an infeasible certificate of the same
// problem both verify.
void check_radius(const Decision& d, const LmiParams& params, Checks& out);

// The reported lambda_max of every block against the proven enclosures, and feasp's t.
void check_reported_feasible(const Certificate& cert, const LmiParams& params,
                             const Enclosures& enc, Checks& out);

// The certificate's top-level objective is outside the digest: it must agree with the embedded
// problem's lmi.objective, which decides how t is checked (a relabelled certificate would
// otherwise choose a check it passes).
void note_unproven(const Certificate& cert, const LmiParams& params, Checks& out);
// verify_dual.cpp

// What a dual proof says about feasp's t: for |x|_2 <= R with F_k(x) <= t I on the relaxed
// blocks and F_k(x) <= 0 on the hard ones, c0 - R |r|_2 <= sum_k <Z_k, F_k(x)>
// <= t sum_relaxed tr(Z_k), so t* >= (c0 - R |r|_2) / sum_relaxed tr(Z_k). The recorded t
// is feasp's value at a point of that ball, an upper bound on t*: below the bound it is false.
void check_reported_infeasible(const Certificate& cert, const LmiParams& params,
                               const DualProof& p, Checks& out);

std::optional<DualProof> check_dual(const Certificate& cert, const LmiParams& params, Checks& out);
// verify_form.cpp

// The form label and the domain the certificate claims must be the digest-protected embedded
// problem's: a relabelled form would be checked as the wrong LMI, an enlarged box would claim
// a domain the LMI data was not derived over.
bool check_form(const Certificate& cert, const LmiParams& params, Checks& out);

// The LMI data the certificate claims to have been solved with must be at least what the
// embedded problem gives (the LMI only gets harder as M1, M2 grow, since eps3, eps4 > 0, and as
// delta grows, since eps7, eps8 > 0), and the proof then uses the recorded data.
bool check_lmi_data(const Certificate& cert, const LmiParams& params, Checks& out);

// What a valid certificate of this form proves, in one line (and no more than that).
void note_claim(const Certificate& cert, const LmiParams& params, bool off_nominal_replay, Checks& out);
// verify_replay.cpp

// `recorded` is the certificate's replay as written, so that a field the typed summary does not
// know is still compared (and named) rather than dropped.
void check_replay(const Certificate& cert, const json& recorded_json, const Problem& problem, bool required,
                  Checks& out);

}  // namespace helisynth::verify_detail
