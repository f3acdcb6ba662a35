// The log-det barrier centring objective: value, gradient tr(S^-1 F_i) and Hessian
// tr(S^-1 F_i S^-1 F_j) from the sparse coefficient matrices.
#include "solver/barrier.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace helisynth::detail {
namespace {

// The matrix variables of LMI (31) in x (lmi.hpp's VariableLayout), in the order they are stored;
// none when the layout is not that one.
std::vector<MatrixGroup> matrix_groups(const VariableLayout& L) {
  const int n = L.n;
  if (n < 1) return {};
  const int sym = n * (n + 1) / 2;
  const std::vector<MatrixGroup> g = {
      {L.P1, sym, true}, {L.P2, n * n, false}, {L.P3, sym, true}, {L.X, n * n, false}, {L.Y, n * n, false}};
  int next = 0;
  for (const auto& v : g) {
    if (v.offset != next) return {};
    next += v.count;
  }
  if (next > L.count) return {};
  return g;
}

// Position (i, j) in V of the r-th variable of a matrix variable.
std::pair<int, int> entry_of(const MatrixGroup& g, int n, int r) {
  if (!g.symmetric) return {r / n, r % n};
  int i = 0;
  while (r >= n - i) {  // row i of the upper triangle holds n - i variables
    r -= n - i;
    ++i;
  }
  return {i, i + r};
}

}  // namespace

bool BarrierFunction::detect_terms(const AffineBlock& b, const MatrixGroup& g, std::vector<KronTerm>& terms) const {
  const int n = lmi_.variables.n;
  if (b.size % n != 0) return false;
  terms.clear();
  // Probe V[0,0] of a symmetric V (dV = E_00: c at (an, bn) and its mirror, 2c when a = b)
  // or V[0,1] of a full one (dV = E_01: c at (an, bn + 1), the mirror at (bn + 1, an)). At
  // n = 1 a full V is probed like a symmetric one: then the terms (a, b) and (b, a) coincide.
  const bool diagonal_probe = g.symmetric || n == 1;
  const int probe = g.offset + (diagonal_probe ? 0 : 1);
  for (const auto& e : b.F[static_cast<std::size_t>(probe)]) {
    const int a = e.row / n;
    const int c = e.col / n;
    if (diagonal_probe) {
      if (e.row % n != 0 || e.col % n != 0) return false;
      if (a > c) continue;
      terms.push_back({a == c ? 0.5 * e.value : e.value, a, c});
    } else if (e.row % n == 0 && e.col % n == 1) {
      terms.push_back({e.value, a, c});
    } else if (!(e.row % n == 1 && e.col % n == 0)) {
      return false;
    }
  }
  // Every variable of V must have exactly the coefficient matrix the terms predict.
  for (int r = 0; r < g.count; ++r) {
    const auto [i, j] = entry_of(g, n, r);
    std::vector<SymEntry> expected;
    for (const auto& t : terms) {
      const int ai = t.a * n + i, bj = t.b * n + j, aj = t.a * n + j, bi = t.b * n + i;
      expected.push_back({ai, bj, t.c});
      expected.push_back({bj, ai, t.c});
      if (g.symmetric && i != j) {  // dV = E_ij + E_ji
        expected.push_back({aj, bi, t.c});
        expected.push_back({bi, aj, t.c});
      }
    }
    expected = canonical_entries(std::move(expected));
    std::vector<SymEntry> actual = canonical_entries(b.F[static_cast<std::size_t>(g.offset + r)]);
    if (expected.size() != actual.size()) return false;
    for (std::size_t q = 0; q < actual.size(); ++q) {
      const SymEntry& x = expected[q];
      const SymEntry& y = actual[q];
      const double tol = 8.0 * std::numeric_limits<double>::epsilon() * std::max(std::abs(x.value), std::abs(y.value));
      if (x.row != y.row || x.col != y.col || std::abs(x.value - y.value) > tol) return false;
    }
  }
  return !terms.empty();
}

int BarrierFunction::kronecker_blocks() const {
  int count = 0;
  for (const auto& p : plan_) count += p.kronecker && !p.groups.empty() ? 1 : 0;
  return count;
}

BarrierFunction::BarrierFunction(const Lmi& lmi, BarrierMode mode, double mu, double margin, double radius,
                                 HessianRoute route)
    : lmi_(lmi),
      mode_(mode),
      mu_(mu),
      margin_(margin),
      radius_(radius),
      nx_(lmi.variables.count),
      nz_(lmi.variables.count + (mode == BarrierMode::Feasibility ? 1 : 0)) {
  norm_weight_ = Eigen::VectorXd::Ones(nx_);
  if (!lmi.norm_weight.empty()) norm_weight_ = Eigen::Map<const Eigen::VectorXd>(lmi.norm_weight.data(), nx_);
  block_weight_ = lmi.block_weight.empty() ? std::vector<double>(lmi.blocks.size(), 1.0) : lmi.block_weight;
  c_ = Eigen::VectorXd::Zero(nz_);
  if (mode == BarrierMode::Feasibility) c_[nx_] = 1.0;
  if (mode == BarrierMode::MaxDecay) c_[lmi.variables.gamma] = -1.0;
  chol_.resize(lmi.blocks.size());
  W_.resize(lmi.blocks.size());
  S_.resize(lmi.blocks.size());
  for (std::size_t k = 0; k < lmi.blocks.size(); ++k) S_[k].resize(lmi.blocks[k].size, lmi.blocks[k].size);
  active_.resize(lmi.blocks.size());
  for (std::size_t k = 0; k < lmi.blocks.size(); ++k)
    for (int i = 0; i < nx_; ++i)
      if (!lmi.blocks[k].F[static_cast<std::size_t>(i)].empty()) active_[k].push_back(i);
  // Measured (BM_BarrierDerivatives): at n = 1 the entry route takes 4 us against 10 us; at
  // n = 4 the two are even (78 / 81 us); from n = 8 on the Kronecker route wins (n = 16: 2.5x,
  // n = 32: 4.6x).
  constexpr int kKroneckerFromN = 4;
  if (route == HessianRoute::Kronecker || (route == HessianRoute::Automatic && lmi.variables.n >= kKroneckerFromN))
    groups_ = matrix_groups(lmi.variables);
  plan_.resize(lmi.blocks.size());
  for (std::size_t k = 0; k < lmi.blocks.size(); ++k) {
    BlockPlan& plan = plan_[k];
    plan.kronecker = !groups_.empty();
    std::vector<bool> in_group(static_cast<std::size_t>(nx_), false);
    for (std::size_t g = 0; g < groups_.size() && plan.kronecker; ++g) {
      const MatrixGroup& G = groups_[g];
      bool active = false;
      for (int i = G.offset; i < G.offset + G.count; ++i) {
        in_group[static_cast<std::size_t>(i)] = true;
        active = active || !lmi.blocks[k].F[static_cast<std::size_t>(i)].empty();
      }
      if (!active) continue;
      std::vector<KronTerm> terms;
      if (detect_terms(lmi.blocks[k], G, terms)) {
        plan.groups.emplace_back(static_cast<int>(g), std::move(terms));
      } else {
        plan.kronecker = false;
      }
    }
    for (int i : active_[k])
      if (!in_group[static_cast<std::size_t>(i)]) plan.loose.push_back(i);
  }
  // The rows each F_i touches depend only on the sparsity: fix them (and the buffers) once.
  rows_.resize(lmi.blocks.size());
  for (std::size_t k = 0; k < lmi.blocks.size(); ++k) {
    if (plan_[k].kronecker) continue;
    for (int i : active_[k]) {
      RowSet R;
      for (const auto& e : lmi.blocks[k].F[static_cast<std::size_t>(i)]) {  // sorted by row
        if (R.index.empty() || R.index.back() != e.row) R.index.push_back(e.row);
        R.slot.push_back(static_cast<Eigen::Index>(R.index.size()) - 1);
      }
      R.values.resize(static_cast<Eigen::Index>(R.index.size()), lmi.blocks[k].size);
      rows_[k].push_back(std::move(R));
    }
  }
}

double BarrierFunction::barrier_degree() const {
  double m = 1.0;  // the radius term
  for (std::size_t k = 0; k < lmi_.blocks.size(); ++k) m += block_weight_[k] * lmi_.blocks[k].size;
  return m;
}

bool BarrierFunction::evaluate(const double* z) {
  z_ = Eigen::Map<const Eigen::VectorXd>(z, nz_);
  have_inverses_ = have_gradient_ = have_hessian_ = false;
  const Eigen::VectorXd x = z_.head(nx_);
  if (!x.allFinite() || !std::isfinite(z_[nz_ - 1])) return false;
  q_ = norm_weight_.cwiseSqrt().cwiseProduct(x / radius_);
  slack_ = 1.0 - q_.squaredNorm();
  if (!(slack_ > 0.0)) return false;
  double logdet = 0.0;
  for (std::size_t k = 0; k < lmi_.blocks.size(); ++k) {
    const AffineBlock& b = lmi_.blocks[k];
    Eigen::MatrixXd& S = S_[k];
    b.evaluate_into(x, S);
    S = -S;
    if (b.relaxed) {
      const double shift = mode_ == BarrierMode::Feasibility ? z_[nx_] : -margin_;
      S.diagonal().array() += shift;
    }
    chol_[k].compute(S);
    if (chol_[k].info() != Eigen::Success) return false;
    const auto& Lm = chol_[k].matrixLLT();
    for (int i = 0; i < b.size; ++i) {
      const double d = Lm(i, i);
      if (!(d > 0.0) || !std::isfinite(d)) return false;
      logdet += 2.0 * block_weight_[k] * std::log(d);
    }
  }
  value_ = c_.dot(z_) + mu_ * (-logdet - std::log(slack_));
  return std::isfinite(value_);
}

void BarrierFunction::ensure_inverses() {
  if (have_inverses_) return;
  for (std::size_t k = 0; k < lmi_.blocks.size(); ++k) {
    const int m = lmi_.blocks[k].size;
    Eigen::MatrixXd& W = W_[k];
    W.setIdentity(m, m);
    chol_[k].solveInPlace(W);
    // Exactly symmetric, so that W(q, p) and W(p, q) are interchangeable below.
    for (int j = 0; j < m; ++j)
      for (int i = j + 1; i < m; ++i) W(i, j) = W(j, i) = 0.5 * (W(i, j) + W(j, i));
  }
  have_inverses_ = true;
}

void BarrierFunction::set_inverses(std::vector<Eigen::MatrixXd> G) {
  for (auto& W : G) W = (0.5 * (W + W.transpose())).eval();  // exactly symmetric, as ensure_inverses keeps them
  W_ = std::move(G);
  have_inverses_ = true;
  have_gradient_ = have_hessian_ = false;
}

std::vector<Eigen::MatrixXd> BarrierFunction::inverses() const {
  std::vector<Eigen::MatrixXd> out;
  for (std::size_t k = 0; k < lmi_.blocks.size(); ++k) {
    const int m = lmi_.blocks[k].size;
    out.push_back(chol_[k].solve(Eigen::MatrixXd::Identity(m, m)));
  }
  return out;
}

const Eigen::VectorXd& BarrierFunction::gradient() {
  if (have_gradient_) return grad_;
  ensure_inverses();
  grad_ = Eigen::VectorXd::Zero(nz_);
  // d/dx_i [-log det S] = tr(S^-1 F_i), since dS/dx_i = -F_i.
  for (std::size_t k = 0; k < lmi_.blocks.size(); ++k) {
    const AffineBlock& b = lmi_.blocks[k];
    const Eigen::MatrixXd& W = W_[k];
    const double muk = mu_ * block_weight_[k];
    for (int i : active_[k]) {
      double tr = 0.0;
      for (const auto& e : b.F[static_cast<std::size_t>(i)]) tr += W(e.col, e.row) * e.value;
      grad_[i] += muk * tr;
    }
    // d/dt [-log det S] = -tr(S^-1), since dS/dt = I.
    if (mode_ == BarrierMode::Feasibility && b.relaxed) grad_[nx_] -= muk * W.trace();
  }
  // d/dx_i [-log(1 - |q|^2)] = 2 a_i q_i / s with a_i = sqrt(w_i) / R.
  const Eigen::VectorXd a = norm_weight_.cwiseSqrt() / radius_;
  grad_.head(nx_) += (2.0 * mu_ / slack_) * a.cwiseProduct(q_);
  grad_ += c_;
  have_gradient_ = true;
  return grad_;
}

// tr(W F_i W F_j) for two matrix variables U (terms t) and V (terms s), W = S^-1 symmetric,
// W_xy its n x n block (x, y). With G = E_a dU E_b^T, H = E_a' dV E_b'^T and tr(W(G + G^T)W(H + H^T))
// = 2 tr(W G W H^T) + 2 tr(W G W H):
//   d^2/dU_ij dV_kl = sum_p alpha_p [ X_p(i,k) Y_p(j,l) + X'_p(i,l) Y'_p(j,k) ],
//   p = (t, s), alpha_p = 2 c_t c_s, X_p = W_{a_t a_s}, Y_p = W_{b_t b_s}, X'_p = W_{a_t b_s}, Y'_p = W_{b_t a_s},
// a sum of Kronecker products and their column-permuted twins. With B1 = [vec Y_p]_p,
// A1 = [alpha_p vec X_p]_p, B2 = [vec Y'_p]_p, A2 = [alpha_p vec X'_p]_p (n^2 x P, column-major
// vec, so rows l n .. l n + n - 1 hold column l), the Hessian column of V[k,l], written as
// the n x n matrix C_kl(j, i) = d^2/dU_ij dV_kl, is
//   C_kl = B1[l] A1[k]^T + B2[k] A2[l]^T      (X[k]: the n rows of X for column k).
// For one l and all k at once that is two products with P inner terms,
//   O1 = B1[l] A1^T  (n x n^2, O1(j, i + k n))   and   O2 = B2 A2[l]^T  (n^2 x n, O2(j + k n, i)),
// so the assembly runs as BLAS-3 products of n x P panels with no n^2 x n^2 intermediate.
// A symmetric V[k,l] moves V by E_kl + E_lk: its column is C_kl + C_lk; a symmetric U[i,j]
// row is C(j, i) + C(i, j).
void BarrierFunction::add_kronecker_block(std::size_t k, double muk) {
  const Eigen::MatrixXd& W = W_[k];
  const BlockPlan& plan = plan_[k];
  const int n = lmi_.variables.n;
  const Eigen::Index n2 = static_cast<Eigen::Index>(n) * n;
  auto sub = [&](int x, int y) { return W.block(x * n, y * n, n, n); };
  // Variable index of V[k,l] inside a matrix variable, and the entry of each variable.
  auto index_of = [n](const MatrixGroup& g, int a, int b) {
    if (!g.symmetric) return a * n + b;
    if (a > b) std::swap(a, b);
    return a * n - a * (a - 1) / 2 + (b - a);
  };
  for (std::size_t u = 0; u < plan.groups.size(); ++u) {
    const MatrixGroup& GU = groups_[static_cast<std::size_t>(plan.groups[u].first)];
    const auto& tu = plan.groups[u].second;
    std::vector<std::pair<int, int>> rows_u;
    if (GU.symmetric)
      for (int q = 0; q < GU.count; ++q) rows_u.push_back(entry_of(GU, n, q));
    for (std::size_t v = 0; v <= u; ++v) {
      const MatrixGroup& GV = groups_[static_cast<std::size_t>(plan.groups[v].first)];
      const auto& tv = plan.groups[v].second;
      const Eigen::Index P = static_cast<Eigen::Index>(tu.size() * tv.size());
      A1_.resize(n2, P);
      B1_.resize(n2, P);
      A2_.resize(n2, P);
      B2_.resize(n2, P);
      Eigen::Index p = 0;
      for (const auto& t : tu)
        for (const auto& s : tv) {
          const double alpha = 2.0 * muk * t.c * s.c;
          Eigen::Map<Eigen::MatrixXd>(A1_.col(p).data(), n, n) = alpha * sub(t.a, s.a);
          Eigen::Map<Eigen::MatrixXd>(B1_.col(p).data(), n, n) = sub(t.b, s.b);
          Eigen::Map<Eigen::MatrixXd>(A2_.col(p).data(), n, n) = alpha * sub(t.a, s.b);
          Eigen::Map<Eigen::MatrixXd>(B2_.col(p).data(), n, n) = sub(t.b, s.a);
          ++p;
        }
      auto target = hess_.block(GU.offset, GV.offset, GU.count, GV.count);
      for (int l = 0; l < n; ++l) {
        R1_.noalias() = B1_.middleRows(l * n, n) * A1_.transpose();
        R2_.noalias() = B2_ * A2_.middleRows(l * n, n).transpose();
        for (int kk = 0; kk < n; ++kk) {
          const int r = index_of(GV, kk, l);
          if (GU.symmetric) {
            Hfull_ = R1_.middleCols(kk * n, n) + R2_.middleRows(kk * n, n);  // C_kl
            for (int q = 0; q < GU.count; ++q) {
              const auto [i, j] = rows_u[static_cast<std::size_t>(q)];
              target(q, r) += i == j ? Hfull_(i, i) : Hfull_(j, i) + Hfull_(i, j);
            }
          } else {
            for (int i = 0; i < n; ++i)  // column i of C_kl is rows U[i, .] of the target
              target.col(r).segment(i * n, n) += R1_.col(kk * n + i) + R2_.col(i).segment(kk * n, n);
          }
        }
      }
    }
  }
  // Pairs with a loose variable s (gamma, eps: F_s touches few rows R_s):
  //   tr(W F_i W F_s) = sum_{(a,b) in F_i} F_i(a,b) (W F_s W)(b,a),
  //   (W F_s W)(b,a) = sum_{c in R_s} W(c,b) T(c,a),  T = (F_s W)(R_s, :),
  // a dot product of length |R_s| per entry of F_i (a dense W F_s W would cost m^2 |R_s|).
  const AffineBlock& b = lmi_.blocks[k];
  const auto& act = active_[k];
  for (int s : plan.loose) {
    const auto& Fs = b.F[static_cast<std::size_t>(s)];
    std::vector<int> rows;
    for (const auto& e : Fs) rows.push_back(e.row);
    std::sort(rows.begin(), rows.end());
    rows.erase(std::unique(rows.begin(), rows.end()), rows.end());
    const Eigen::Index nr = static_cast<Eigen::Index>(rows.size());
    A1_.resize(nr, W.cols());  // W(R_s, :) = W(:, R_s)^T
    for (Eigen::Index q = 0; q < nr; ++q) A1_.row(q) = W.col(rows[static_cast<std::size_t>(q)]).transpose();
    B1_.setZero(nr, W.cols());  // T
    for (const auto& e : Fs) {
      const auto r = std::lower_bound(rows.begin(), rows.end(), e.row) - rows.begin();
      B1_.row(r) += e.value * W.col(e.col).transpose();
    }
    for (int i : act) {
      const bool i_loose = std::binary_search(plan.loose.begin(), plan.loose.end(), i);
      if (i_loose && i > s) continue;  // that pair is done when s = i
      double h = 0.0;
      for (const auto& e : b.F[static_cast<std::size_t>(i)]) h += e.value * A1_.col(e.col).dot(B1_.col(e.row));
      hess_(std::max(i, s), std::min(i, s)) += muk * h;
    }
  }
}

void BarrierFunction::add_row_set_block(std::size_t k, double muk) {
  const AffineBlock& b = lmi_.blocks[k];
  const Eigen::MatrixXd& W = W_[k];
  const auto& act = active_[k];
  // tr(W F_i W F_j) = tr((F_i W)(F_j W)) = sum_{p in rows(F_i)} sum_{s in rows(F_j)}
  // (F_i W)(p,s) (F_j W)(s,p); F_i W is nonzero only on the few rows F_i touches.
  auto& rows = rows_[k];
  for (std::size_t a = 0; a < act.size(); ++a) {
    const auto& Fi = b.F[static_cast<std::size_t>(act[a])];
    auto& R = rows[a];
    R.values.setZero();
    for (std::size_t e = 0; e < Fi.size(); ++e)
      R.values.row(R.slot[e]) += Fi[e].value * W.col(Fi[e].col).transpose();  // W symmetric
  }
  for (std::size_t a = 0; a < act.size(); ++a) {
    const auto& Ra = rows[a];
    for (std::size_t c = 0; c <= a; ++c) {
      const auto& Rc = rows[c];
      double h = 0.0;
      for (std::size_t p = 0; p < Ra.index.size(); ++p)
        for (std::size_t q = 0; q < Rc.index.size(); ++q)
          h += Ra.values(static_cast<Eigen::Index>(p), Rc.index[q]) * Rc.values(static_cast<Eigen::Index>(q), Ra.index[p]);
      hess_(act[a], act[c]) += muk * h;
    }
  }
}

const Eigen::MatrixXd& BarrierFunction::hessian() {
  if (have_hessian_) return hess_;
  ensure_inverses();
  hess_.setZero(nz_, nz_);
  for (std::size_t k = 0; k < lmi_.blocks.size(); ++k) {
    const AffineBlock& b = lmi_.blocks[k];
    const Eigen::MatrixXd& W = W_[k];
    const double muk = mu_ * block_weight_[k];
    if (plan_[k].kronecker) {
      add_kronecker_block(k, muk);
    } else {
      add_row_set_block(k, muk);
    }
    if (mode_ == BarrierMode::Feasibility && b.relaxed) {
      // d/dt tr(W F_i) = -tr(W^2 F_i);  d/dt [-tr W] = tr(W^2) = |W|_F^2. Only the entries
      // of W^2 that F_i touches are formed, as column dot products (W symmetric).
      for (int i : active_[k]) {
        double tr = 0.0;
        for (const auto& e : b.F[static_cast<std::size_t>(i)]) tr += W.col(e.col).dot(W.col(e.row)) * e.value;
        hess_(nx_, i) -= muk * tr;
      }
      hess_(nx_, nx_) += muk * W.squaredNorm();
    }
  }
  // -log(1 - |q|^2): Hessian 2 diag(a)^2 / s + 4 (a.q)(a.q)^T / s^2.
  const Eigen::VectorXd a = norm_weight_.cwiseSqrt() / radius_;
  const Eigen::VectorXd aq = a.cwiseProduct(q_);
  hess_.topLeftCorner(nx_, nx_).diagonal() += (2.0 * mu_ / slack_) * a.cwiseAbs2();
  const double rank1 = 4.0 * mu_ / (slack_ * slack_);
  for (Eigen::Index j = 0; j < nx_; ++j)
    hess_.col(j).segment(j, nx_ - j) += (rank1 * aq[j]) * aq.segment(j, nx_ - j);
  // Only the lower triangle is needed (the diagonal blocks of matrix variables were filled in
  // full); mirror it tile by tile, since a whole transposed copy strides through memory.
  constexpr Eigen::Index kTile = 64;
  for (Eigen::Index jb = 0; jb < nz_; jb += kTile) {
    const Eigen::Index w = std::min(kTile, nz_ - jb);
    auto diagonal = hess_.block(jb, jb, w, w);
    diagonal.triangularView<Eigen::StrictlyUpper>() = diagonal.transpose();
    for (Eigen::Index ib = jb + w; ib < nz_; ib += kTile) {
      const Eigen::Index h = std::min(kTile, nz_ - ib);
      hess_.block(jb, ib, w, h) = hess_.block(ib, jb, h, w).transpose();
    }
  }
  have_hessian_ = true;
  return hess_;
}

}  // namespace helisynth::detail
