#pragma once
// Internal: coordinate directions along which feasp's program never becomes harder, and the
// start point that puts them where the barrier wants them.
//
// A variable x_j whose coefficient matrices F_kj are all negative semidefinite (or all
// positive semidefinite) relaxes every block as it grows (falls): e_j (-e_j) is a recession
// direction of { F_k(x) <= t I }, t does not depend on it, and the log-det barrier decreases
// along it without bound, so only feasp's radius |x|_2 <= R stops it. The polytopic rate
// bound has one (MODEL.md 4c): P3[0,0], the altitude entry, enters only P > 0 and P3 > eps6 I
// (D_v has a zero altitude row and column, and blocks (2,8) and (8,8) are dropped), so every
// centre of the path has P3[0,0] near R / sqrt(2) (the two log terms against the radius term:
// feasp's "f-radius saturation 70.7%"). From the generic start P3[0,0] = eps6 + 1 Newton's
// method on the whole barrier only doubles it per iteration (the Newton step of -2 log x is
// x), about 28 iterations for R = 1e9; a one-dimensional search puts it there at once.
#include <vector>

#include <Eigen/Dense>

#include "helisynth/lmi.hpp"

namespace helisynth::detail {

struct RecessionCoordinate {
  int index;  // j in x
  int sign;   // +1: growing x_j relaxes every block; -1: falling x_j does
};

/// The coordinates of x that are recession directions of every block (empty for the norm
/// rate bound's LMIs, where each variable enters some block indefinitely).
std::vector<RecessionCoordinate> recession_coordinates(const Lmi& lmi);

/// Moves each recession coordinate of the phase-1 point z = (x, t) to the minimiser of the
/// barrier -sum_k w_k log det(t I - F_k(x)) - log(1 - |x|_w^2 / R^2) along that coordinate
/// (the others held), one coordinate after another. The point stays strictly inside every
/// block and the radius; the blocks a coordinate does not enter, and t, are untouched.
void place_recession_coordinates(const Lmi& lmi, const std::vector<RecessionCoordinate>& coords, Eigen::VectorXd& z);

}  // namespace helisynth::detail
