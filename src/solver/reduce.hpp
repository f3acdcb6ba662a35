#pragma once
// Internal: the n = 1 reduction of LMI (31) and the lift of its solution back to n channels.
//
// Symmetry. Every constant block of (31) is a multiple of I (M1, M2 and the eps are scalars),
// so for any orthogonal Q the map V -> Q^T V Q of P1, P2, P3, X, Y sends each block F_k(x) to
// (I (x) Q)^T F_k(x) (I (x) Q) (the layout "as-printed" too: (Q^T Y Q)^T = Q^T Y^T Q). The
// feasible set, t, the log-det barrier and |x|_2 are invariant, so averaging over the signed
// permutations Q (a finite group whose fixed points are the multiples of I) maps any point to
// an isotropic one, V = v I, that is no worse; the barrier's centres are unique, hence
// isotropic. On isotropic points, with the variables ordered block by block,
//     F_k(lift(x1)) = F1_k(x1) (x) I_n      (M, P, P1-eps5, P3-eps6: "lifted" blocks)
//     F_k(lift(x1)) = F1_k(x1)              (gamma, eps bounds: "scalar" blocks)
// where F1 is LMI (31) at n = 1, in which Y = Y^T so both layouts coincide. So
//     log det(t I - F_k) = n log det(t I - F1_k)   and   |lift(x1)|^2 = n |v|^2 + |s|^2
// (v: p1, p2, p3, x, y; s: gamma, free eps): the full central path is the lift of the
// central path of the n = 1 system whose lifted blocks weigh n in the barrier and whose
// matrix variables weigh n in the radius constraint. Same t, same duality gap (degree
// 1 + sum_k w_k size_k is the full degree), same centres.
//
// Dual. Let Z1_k (>= 0) be a dual point of the weighted n = 1 system: it includes the weight,
// Z1_k = mu w_k S1_k^-1, and r1_j = sum_k <Z1_k, F1_kj>, c1 = sum_k <Z1_k, F1_k0>. Lift
//     Z_k = (Z1_k (x) I_n) / n   (lifted blocks),   Z_k = Z1_k   (scalar blocks).
// Z_k >= 0 iff Z1_k >= 0. The coefficient of a full variable V[a,b] in a lifted block is
// C (x) E_ab (+ its mirror), C that of v in F1_k, and <Z1 (x) I, C (x) E_ab> = <Z1, C> delta_ab.
// Hence, exactly in real arithmetic:
//     r(V[a,b]) = 0 for a != b,   r(V[a,a]) = r1(v) / n,
//     r(s) = n * (1/n) <Z1_M, F1_M,s> + <Z1_scalar, F1_scalar,s> = r1(s) for gamma and free eps,
//     c0 = sum_lifted n (1/n) <Z1_k, F1_k0> + sum_scalar <Z1_k, F1_k0> = c1
// (constants of lifted blocks are C0 (x) I_n), so sum_i |r_i| = sum_j |r1_j| and the
// certified radius c0 / sum |r_i| is the reduced one; also sum_relaxed tr Z_k = sum tr Z1_k
// (feasp's normalisation). The verifier re-proves the lifted Z with the full 10n x 10n data.
#include <vector>

#include <Eigen/Dense>

#include "helisynth/lmi.hpp"
#include "helisynth/solve.hpp"

namespace helisynth::detail {

/// True when `lmi` is exactly build_lmi(lmi.params) (coefficients compared entry by entry)
/// with n >= 2 channels and no weights: the reduction above applies.
bool is_reducible(const Lmi& lmi);

/// The weighted n = 1 system of `full` (blocks in the same order, same names).
Lmi reduce_lmi(const Lmi& full);

/// x of `full` with every matrix variable v I_n and the scalars copied.
Eigen::VectorXd lift_primal(const Lmi& full, const Lmi& reduced, const Eigen::VectorXd& x1);

/// The isotropic part of a full-n point (v = tr V / n, scalars copied) as a point of the
/// reduction: the average over the signed permutations, so it keeps strict feasibility.
Eigen::VectorXd reduce_point(const Lmi& full, const Lmi& reduced, const Eigen::VectorXd& x);

/// Z_k = (Z1_k (x) I_n) / n for lifted blocks, Z1_k for scalar ones.
std::vector<DualBlock> lift_dual(const Lmi& full, const Lmi& reduced, const std::vector<DualBlock>& Z1);

}  // namespace helisynth::detail
