#pragma once
// LMI (31) of MODEL.md section 4 in affine form  F_k(x) = F_k0 + sum_i x_i F_ki <= 0.
//
// Blocks, all in "negative (semi)definite" form:
//   "M" or the 64 "M[s1..s6]" of the polytopic rate bound (MODEL.md 4c: blocks 6, 8 and the
//                (eps3 + eps4) M terms dropped, P2 D_v in (1,2), sym(P3 D_v) in (2,2))
//                M(x) of (31), 10n x 10n (paper form) or 12n x 12n (sound form, MODEL.md 4b:
//                blocks (1,11) P1, (2,12) P2^T, (11,11) -eps7 I, (12,12) -eps8 I, and
//                (eps7 + eps8) delta^2 I in Pi22); lmi.decay_rate alpha adds 2 alpha P1,
//                2 alpha P2, 2 alpha P3 to blocks (1,1), (1,2), (2,2)   relaxed by feasp's t
//   "P"          -[[P1, P2], [P2^T, P3]], 2n x 2n            relaxed
//   "P1-eps5"    eps5 I - P1, n x n                           relaxed
//   "P3-eps6"    eps6 I - P3, n x n                           relaxed
//   "gamma"      -gamma, 1 x 1                                relaxed
//   "eps<i>-min" min_i - eps_i, 1 x 1   (free eps only)       hard bound, not relaxed
//   "eps<i>-max" eps_i - max_i, 1 x 1   (free eps only)       hard bound, not relaxed
//
// Layout correction: MODEL.md and the paper print block (1,5) as Y^T. Its Schur term is then
// eps6^-1 Y^T Y = eps6^-1 P3 L2 L2^T P3, which does not bound the Young term eps6 L2^T L2 of
// -sym(P2 L2) <= eps6^-1 P2 P2^T + eps6 L2^T L2 (the paper prints L2 L2^T there). With
// L2 = P3^-1 Y^T and P3 > eps6 I, eps6 L2^T L2 = eps6 Y P3^-2 Y^T < eps6^-1 Y Y^T, which is the
// Schur term of block (1,5) = Y. LmiLayout::Corrected (default) uses Y; AsPrinted uses Y^T.
#include <array>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "helisynth/problem.hpp"

namespace helisynth {

/// One entry of a coefficient matrix, stored for both triangles: a symmetric off-diagonal
/// pair appears twice, (r,c,v) and (c,r,v).
struct SymEntry {
  int row;
  int col;
  double value;
};

/// A coefficient list in canonical form: sorted by (row, col), repeated entries summed,
/// exact zeros dropped (what build_lmi stores, and what the barrier compares against).
std::vector<SymEntry> canonical_entries(std::vector<SymEntry> F);

struct AffineBlock {
  std::string name;
  int size = 0;
  bool relaxed = true;  // part of feasp's t-relaxation  F_k(x) <= t I
  Eigen::MatrixXd F0;   // constant term (dense, size x size)
  std::vector<std::vector<SymEntry>> F;  // F[i]: coefficient matrix of x_i (empty if absent)

  /// F0 + sum_i x_i F_i, dense.
  Eigen::MatrixXd evaluate(const Eigen::VectorXd& x) const;
  /// The same into `out` (resized if needed), for callers that reuse a buffer.
  void evaluate_into(const Eigen::VectorXd& x, Eigen::MatrixXd& out) const;
};

/// Where each matrix variable lives in the decision vector x.
/// P1, P3 symmetric: upper triangle row by row (i <= j). P2, X, Y full: row-major.
/// Then gamma, then each free eps_i in order i = 1..8 (8 for the sound form).
struct VariableLayout {
  int n = 0;
  int P1 = 0, P2 = 0, P3 = 0, X = 0, Y = 0, gamma = 0;
  std::array<int, kMaxEpsilon> eps{{-1, -1, -1, -1, -1, -1, -1, -1}};  // index of eps_{i+1}, -1 when fixed
  int count = 0;
  std::vector<std::string> names;  // "P1[0,1]", "gamma", "eps3", ...
};

/// The decision variables as matrices; epsilon holds the values used (fixed or solved), the
/// first epsilon_count(params) of them (the rest are 1 and enter no block).
struct Decision {
  Eigen::MatrixXd P1, P2, P3, X, Y;
  double gamma = 0.0;
  std::array<double, kMaxEpsilon> epsilon{{1, 1, 1, 1, 1, 1, 1, 1}};
};

struct Lmi {
  LmiParams params;
  VariableLayout variables;
  std::vector<AffineBlock> blocks;
  // Weights of a symmetry-reduced system (src/reduce.hpp), empty for an ordinary one (all
  // ones): block k counts block_weight[k] times in the log-det barrier, and feasp's radius
  // constraint reads sum_i norm_weight[i] x_i^2 <= radius^2. The affine data is unweighted.
  std::vector<double> block_weight;
  std::vector<double> norm_weight;
  int total_size() const;  // sum of block sizes
};

VariableLayout make_layout(const LmiParams& params);
Lmi build_lmi(const LmiParams& params);

Decision unpack(const Lmi& lmi, const Eigen::VectorXd& x);
Eigen::VectorXd pack(const Lmi& lmi, const Decision& d);

/// Number of n x n block rows of M: 10 (paper form) or 12 (sound form); 2 fewer with the
/// polytopic rate bound (blocks 6 and 8 absent).
int m_block_count(const LmiParams& params);

/// 0-based position of block k (MODEL.md numbering, 1-based) in M: k - 1, or with the
/// polytopic bound the position after blocks 6 and 8 are dropped (std::logic_error for those).
int m_block_position(const LmiParams& params, int k);

/// One vertex of the polytopic bound (MODEL.md 4c): the product of one vertex of each row
/// polytope of D over the rate box.
struct RateVertex {
  std::string name;             // "M[s1s2s3s4s5s6]", the signs of (q, r) of row p, (p, r) of
                                // row q, (p, q) of row r
  std::array<double, 6> rates;  // the six signed rate values, in the same order
  Eigen::Matrix4d D;            // fl(a_i * rate) (altitude row and column 0)
  Eigen::Matrix4d D_error;      // proven entrywise bound on |D - D_exact| for the airframe and
                                // rate box as written in decimal
};

/// The 64 vertices of the polytopic bound ('+' before '-', the first sign outermost, as in
/// scripts/reference_lmi.py); empty with the norm bound.
std::vector<RateVertex> rate_vertices(const LmiParams& params);

/// M(x) of (31) assembled directly from the block table of MODEL.md (a second route to the
/// affine builder, used by the verifier and the tests). With the polytopic bound, the vertex
/// block of `vertex` (required then).
Eigen::MatrixXd assemble_M(const Decision& d, const LmiParams& params, const RateVertex* vertex = nullptr);

/// Entrywise sum of the magnitudes of the terms that make up each entry of assemble_M
/// (e.g. 2|X_ii| + eps3 M1 + eps4 M1 + gamma on the Pi11 diagonal): the scale of the rounding
/// error of forming M in floating point, for the rigorous checks.
Eigen::MatrixXd assemble_M_magnitude(const Decision& d, const LmiParams& params,
                                     const RateVertex* vertex = nullptr);

/// L1 = P1^-1 X, L2 = P3^-1 Y^T (Theorem 1).
Gains extract_gains(const Decision& d);

}  // namespace helisynth
