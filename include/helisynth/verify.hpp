#pragma once
// The verifier: re-proves a certificate from its numbers and the embedded problem only.
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include "helisynth/problem.hpp"

namespace helisynth {

/// Result of a rigorous definiteness proof (MODEL.md section 7).
struct DefinitenessProof {
  bool proven = false;
  double lower_bound = 0.0;  // proven lower bound on lambda_min (valid only if proven)
  double upper_bound = 0.0;  // proven upper bound on lambda_min (Rayleigh quotient; if proven)
  double shift = 0.0;        // the c used in Cholesky of A - cI
  std::string detail;
};

/// Proves lambda_min(A_true) >= lower_bound > 0 for a symmetric A_true with
/// |A_true - A|_ij <= entry_error(i,j) (entrywise bound on how A was formed), accounting for
/// the rounding of the shift and of Cholesky (Higham Thm 10.3).
DefinitenessProof prove_positive_definite(const Eigen::MatrixXd& A,
                                          const Eigen::MatrixXd& entry_error);

struct Lmi;

/// Result of a rigorous infeasibility proof from a dual point (MODEL.md section 7).
struct DualProof {
  bool proven = false;
  double objective_lower = 0.0;    // proven lower bound on sum_k <Z_k, F_k0>
  double residual_l1_upper = 0.0;  // proven upper bound on |r|_1, r_i = sum_k <Z_k, F_ki>
  double residual_l2_upper = 0.0;  // proven upper bound on |r|_2
  double radius = 0.0;  // no x with |x|_2 <= radius makes every F_k(x) negative definite
  double relaxed_trace_upper = 0.0;  // upper bound on sum of tr(Z_k) over the relaxed blocks
  std::string detail;
};

/// Z[k] (exactly symmetric, size of lmi.blocks[k]) must be exactly zero or proven positive
/// definite. Proven iff every Z_k passes and objective_lower > 0; radius is infinite when
/// every residual is exactly zero. `F0_error` (empty: F_k0 exact) bounds entrywise how far the
/// stored F_k0 may be from the true one; `coefficient_rtol` bounds the relative error of every
/// stored coefficient entry of F_ki. Both enter the bounds (MODEL.md section 7).
DualProof prove_infeasible(const Lmi& lmi, const std::vector<Eigen::MatrixXd>& Z,
                           const std::vector<Eigen::MatrixXd>& F0_error = {},
                           double coefficient_rtol = 0.0);

struct Check {
  std::string name;
  bool passed = false;
  std::string detail;
};

struct Verdict {
  bool valid = false;
  std::string status;  // certificate's claimed status
  std::vector<Check> checks;
};

/// The loosest gain tolerance verify accepts: P1^-1 X and P3^-1 Y^T are recomputed to about
/// 1e-15 relative, so anything looser only lets wrong gains through (--gain-rtol above it is
/// exit 2; a VerifyOptions with it fails the 'gains' check).
inline constexpr double kMaxGainRtol = 1e-6;

struct VerifyOptions {
  bool replay = true;
  // A feasible certificate passes only if its closed loop was replayed (the embedded problem
  // has a controller and a scenario); an infeasible one, which has no gains, fails.
  bool require_replay = false;
  std::optional<nlohmann::json> problem;  // --problem: must match the embedded one
  double gain_rtol = 1e-8;                // relative tolerance on L1, L2, in (0, kMaxGainRtol]
};

/// Never throws for a certificate that is wrong; throws InputError only when it cannot be
/// read at all (nested deeper than kMaxNestingDepth, missing keys, wrong types).
Verdict verify_certificate(const nlohmann::json& certificate, const VerifyOptions& options);

nlohmann::json to_json(const Verdict& v);

}  // namespace helisynth
