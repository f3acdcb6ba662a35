// The decision vector of LMI (31) as matrices and back, the gains L1 = P1^-1 X, L2 = P3^-1 Y^T,
// and the second route: the block matrix M (and |M| for the rounding bounds) assembled from the
// decision matrices directly, independently of the affine builder of lmi.cpp.
#include "helisynth/lmi.hpp"
#include "proof/directed_rounding.hpp"
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace helisynth {

Decision unpack(const Lmi& lmi, const Eigen::VectorXd& x) {
  const VariableLayout& L = lmi.variables;
  const int n = L.n;
  Decision d;
  auto sym = [&](int off) {
    Eigen::MatrixXd S(n, n);
    for (int i = 0; i < n; ++i)
      for (int j = i; j < n; ++j) S(i, j) = S(j, i) = x[off++];
    return S;
  };
  auto full = [&](int off) {
    Eigen::MatrixXd F(n, n);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) F(i, j) = x[off + i * n + j];
    return F;
  };
  d.P1 = sym(L.P1);
  d.P2 = full(L.P2);
  d.P3 = sym(L.P3);
  d.X = full(L.X);
  d.Y = full(L.Y);
  d.gamma = x[L.gamma];
  for (std::size_t i = 0; i < static_cast<std::size_t>(kMaxEpsilon); ++i) {
    d.epsilon[i] = L.eps[i] >= 0 ? x[L.eps[i]] : lmi.params.epsilon[i].value;
    // An unused multiplier of the form (eps3, eps4 with the polytopic bound) has no value:
    // NaN, which the JSON writers print as null and which no block reads.
    if (i < static_cast<std::size_t>(epsilon_count(lmi.params)) && !epsilon_used(lmi.params, static_cast<int>(i)))
      d.epsilon[i] = std::numeric_limits<double>::quiet_NaN();
  }
  return d;
}

Eigen::VectorXd pack(const Lmi& lmi, const Decision& d) {
  const VariableLayout& L = lmi.variables;
  const int n = L.n;
  Eigen::VectorXd x(L.count);
  auto sym = [&](int off, const Eigen::MatrixXd& S) {
    for (int i = 0; i < n; ++i)
      for (int j = i; j < n; ++j) x[off++] = S(i, j);
  };
  auto full = [&](int off, const Eigen::MatrixXd& F) {
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) x[off + i * n + j] = F(i, j);
  };
  sym(L.P1, d.P1);
  full(L.P2, d.P2);
  sym(L.P3, d.P3);
  full(L.X, d.X);
  full(L.Y, d.Y);
  x[L.gamma] = d.gamma;
  for (std::size_t i = 0; i < static_cast<std::size_t>(kMaxEpsilon); ++i)
    if (L.eps[i] >= 0) x[L.eps[i]] = d.epsilon[i];
  return x;
}

namespace {

// Writes the upper-triangle block table of (31) through `put`, which receives (block row, block
// col in MODEL.md numbering, n x n terms); the caller places and mirrors it. With the polytopic
// bound blocks 6 and 8 and the (eps3 + eps4) M terms are absent and `D` (the vertex matrix)
// adds P2 D to block (1,2) and P3 D + (P3 D)^T to (2,2); kMagnitude passes |P2| |D| and
// |P3| |D| for those, the magnitudes of the products' terms.
template <bool kMagnitude, class Put>
void for_each_block_of_M(const Decision& d, const LmiParams& p, const Eigen::MatrixXd* D, Put put) {
  const int n = static_cast<int>(d.P1.rows());
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(n, n);
  const auto& e = d.epsilon;
  const bool norm = p.rate_bound == RateBound::Norm;
  const Eigen::MatrixXd Y15 = p.layout == LmiLayout::AsPrinted ? Eigen::MatrixXd(d.Y.transpose()) : d.Y;
  using Terms = std::vector<Eigen::MatrixXd>;
  // Each term is passed separately so the magnitude route can sum |term|.
  Terms pi11{-d.X, -d.X.transpose(), d.gamma * I};
  Terms b12{d.P1, -d.Y};
  Terms pi22{d.P2, d.P2.transpose(), d.gamma * I};
  if (norm) {
    pi11.push_back((e[2] * p.M1) * I);
    pi11.push_back((e[3] * p.M1) * I);
    pi22.push_back((e[2] * p.M2) * I);
    pi22.push_back((e[3] * p.M2) * I);
  } else {
    if (D == nullptr) throw std::logic_error("assemble_M: the polytopic bound needs a vertex matrix");
    const Eigen::MatrixXd P2D = kMagnitude ? Eigen::MatrixXd(d.P2.cwiseAbs() * D->cwiseAbs()) : Eigen::MatrixXd(d.P2 * *D);
    const Eigen::MatrixXd P3D = kMagnitude ? Eigen::MatrixXd(d.P3.cwiseAbs() * D->cwiseAbs()) : Eigen::MatrixXd(d.P3 * *D);
    b12.push_back(P2D);
    pi22.push_back(P3D);
    pi22.push_back(P3D.transpose());
  }
  const bool sound = p.form == LmiForm::Sound;
  if (sound) {
    const double delta_sq = p.delta * p.delta;
    pi22.push_back((e[6] * delta_sq) * I);
    pi22.push_back((e[7] * delta_sq) * I);
  }
  if (p.decay_rate != 0.0) {
    const double two_alpha = 2.0 * p.decay_rate;
    pi11.push_back(two_alpha * d.P1);
    b12.push_back(two_alpha * d.P2);
    pi22.push_back(two_alpha * d.P3);
  }
  put(1, 1, pi11);
  put(1, 2, b12);
  put(1, 3, Terms{d.X.transpose()});
  put(1, 4, Terms{d.P2});
  put(1, 5, Terms{Y15});
  if (norm) put(1, 6, Terms{d.P2});
  put(2, 2, pi22);
  put(2, 7, Terms{d.P2.transpose()});
  if (norm) put(2, 8, Terms{d.P3});
  put(2, 9, Terms{I});
  put(2, 10, Terms{I});
  put(3, 3, Terms{-e[4] * I});
  put(4, 4, Terms{-e[5] * I});
  put(5, 5, Terms{-e[5] * I});
  if (norm) put(6, 6, Terms{-e[2] * I});
  put(7, 7, Terms{-e[4] * I});
  if (norm) put(8, 8, Terms{-e[3] * I});
  put(9, 9, Terms{-e[0] * I});
  put(10, 10, Terms{-e[1] * I});
  if (sound) {
    put(1, 11, Terms{d.P1});
    put(2, 12, Terms{d.P2.transpose()});
    put(11, 11, Terms{-e[6] * I});
    put(12, 12, Terms{-e[7] * I});
  }
}

template <bool kMagnitude>
Eigen::MatrixXd assemble(const Decision& d, const LmiParams& p, const RateVertex* vertex) {
  const int n = static_cast<int>(d.P1.rows());
  const int m = m_block_count(p) * n;
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(m, m);
  Eigen::MatrixXd D;
  if (vertex != nullptr) {
    if (n != 4) throw std::logic_error("assemble_M: a vertex matrix needs n = 4");
    D = vertex->D;
  }
  for_each_block_of_M<kMagnitude>(d, p, vertex != nullptr ? &D : nullptr,
                                  [&](int br, int bc, const std::vector<Eigen::MatrixXd>& terms) {
    Eigen::MatrixXd sum = Eigen::MatrixXd::Zero(n, n);
    for (const auto& t : terms) {
      if (kMagnitude) {
        sum += t.cwiseAbs();
      } else {
        sum += t;
      }
    }
    const int r = m_block_position(p, br), c = m_block_position(p, bc);
    M.block(r * n, c * n, n, n) = sum;
    if (br != bc) M.block(c * n, r * n, n, n) = sum.transpose();
  });
  return M;
}

}  // namespace

Eigen::MatrixXd assemble_M(const Decision& d, const LmiParams& params, const RateVertex* vertex) {
  return assemble<false>(d, params, vertex);
}

Eigen::MatrixXd assemble_M_magnitude(const Decision& d, const LmiParams& params, const RateVertex* vertex) {
  return assemble<true>(d, params, vertex);
}

Gains extract_gains(const Decision& d) {
  Gains g;
  g.L1 = d.P1.fullPivLu().solve(d.X);
  g.L2 = d.P3.fullPivLu().solve(Eigen::MatrixXd(d.Y.transpose()));
  return g;
}

}  // namespace helisynth
