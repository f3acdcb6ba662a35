// LMI (31) in affine form: the blocks, the variable layout, the polytopic vertices (the second
// route and the decision vector are lmi_point.cpp).
#include "helisynth/lmi.hpp"

#include "proof/directed_rounding.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace helisynth {

std::vector<SymEntry> canonical_entries(std::vector<SymEntry> F) {
  std::sort(F.begin(), F.end(),
            [](const SymEntry& a, const SymEntry& c) { return a.row != c.row ? a.row < c.row : a.col < c.col; });
  std::vector<SymEntry> out;
  for (const auto& e : F) {
    if (!out.empty() && out.back().row == e.row && out.back().col == e.col) {
      out.back().value += e.value;
    } else {
      out.push_back(e);
    }
  }
  out.erase(std::remove_if(out.begin(), out.end(), [](const SymEntry& e) { return e.value == 0.0; }), out.end());
  return out;
}
namespace {

// Accumulates coefficient matrices block by block. `place` writes an entry of block
// (br, bc) and, off the diagonal, its mirror, so every F stays symmetric by construction.
class BlockWriter {
 public:
  BlockWriter(AffineBlock& block, int n) : block_(block), n_(n) {}

  void place(int var, int br, int bc, int i, int j, double v) {
    const int r = br * n_ + i;
    const int c = bc * n_ + j;
    auto& F = block_.F[static_cast<std::size_t>(var)];
    F.push_back({r, c, v});
    if (r != c) F.push_back({c, r, v});
  }
  void place_constant(int br, int bc, int i, int j, double v) {
    const int r = br * n_ + i;
    const int c = bc * n_ + j;
    block_.F0(r, c) += v;
    if (r != c) block_.F0(c, r) += v;
  }
  // coeff * eps * I on block (b, b): a variable when eps is free, a constant otherwise.
  void eps_identity(const VariableLayout& L, const LmiParams& p, int eps_index, int b, double coeff) {
    for (int i = 0; i < n_; ++i) {
      if (L.eps[eps_index] >= 0) {
        place(L.eps[eps_index], b, b, i, i, coeff);
      } else {
        place_constant(b, b, i, i, coeff * p.epsilon[eps_index].value);
      }
    }
  }

  // Full n x n variable V (row-major at `offset`) as block (br, bc) term coeff*V, or
  // coeff*V^T when `transposed`.
  void full(int offset, int br, int bc, double coeff, bool transposed) {
    for (int k = 0; k < n_; ++k)
      for (int l = 0; l < n_; ++l) {
        const int var = offset + k * n_ + l;
        if (transposed) {
          place(var, br, bc, l, k, coeff);
        } else {
          place(var, br, bc, k, l, coeff);
        }
      }
  }
  // coeff*sym(V) = coeff*(V + V^T) on the diagonal block b.
  void full_sym(int offset, int b, double coeff) {
    for (int k = 0; k < n_; ++k)
      for (int l = 0; l < n_; ++l) place(offset + k * n_ + l, b, b, k, l, k == l ? 2 * coeff : coeff);
  }
  // Symmetric variable S (upper triangle at `offset`) as block (br, bc) term coeff*S.
  void symmetric(int offset, int br, int bc, double coeff) {
    int var = offset;
    for (int i = 0; i < n_; ++i)
      for (int j = i; j < n_; ++j, ++var) {
        place(var, br, bc, i, j, coeff);
        if (i != j && br != bc) place(var, br, bc, j, i, coeff);
      }
  }

 private:
  AffineBlock& block_;
  int n_;
};

AffineBlock make_block(std::string name, int size, bool relaxed, int nvars) {
  AffineBlock b;
  b.name = std::move(name);
  b.size = size;
  b.relaxed = relaxed;
  b.F0 = Eigen::MatrixXd::Zero(size, size);
  b.F.resize(static_cast<std::size_t>(nvars));
  return b;
}

// Sorts each coefficient list, merges repeated (row, col) entries and drops zeros.
void compress(AffineBlock& b) {
  for (auto& F : b.F) F = canonical_entries(std::move(F));
}

}  // namespace

// Block k (1-based, MODEL.md numbering) of M as a 0-based block position: blocks 6 and 8 are
// absent with the polytopic rate bound, so the later blocks move up.
int m_block_position(const LmiParams& p, int k) {
  if (p.rate_bound != RateBound::Polytopic) return k - 1;
  if (k == 6 || k == 8) throw std::logic_error("block " + std::to_string(k) + " is absent with the polytopic bound");
  return k - 1 - (k > 6 ? 1 : 0) - (k > 8 ? 1 : 0);
}

namespace {

// The sound form's additions (MODEL.md 4b): the Young bounds of 2 x1til^T P1 Delta x2til and
// 2 x2til^T P2^T Delta x2til.
void add_attitude_blocks(BlockWriter& w, const LmiParams& p, const VariableLayout& L) {
  const auto B = [&p](int k) { return m_block_position(p, k); };
  const double delta_sq = p.delta * p.delta;
  w.eps_identity(L, p, 6, B(2), delta_sq);  // Pi22 += (eps7 + eps8) delta^2 I
  w.eps_identity(L, p, 7, B(2), delta_sq);
  w.symmetric(L.P1, B(1), B(11), 1.0);       // (1,11) P1
  w.full(L.P2, B(2), B(12), 1.0, true);      // (2,12) P2^T
  w.eps_identity(L, p, 6, B(11), -1.0);      // (11,11) -eps7 I
  w.eps_identity(L, p, 7, B(12), -1.0);      // (12,12) -eps8 I
}

// lmi.decay_rate: 2 alpha P added to the quadratic form of V3' (its blocks (1,1), (1,2), (2,2)).
void add_decay_terms(BlockWriter& w, const LmiParams& p, const VariableLayout& L) {
  const auto B = [&p](int k) { return m_block_position(p, k); };
  const double two_alpha = 2.0 * p.decay_rate;
  w.symmetric(L.P1, B(1), B(1), two_alpha);
  w.full(L.P2, B(1), B(2), two_alpha, false);
  w.symmetric(L.P3, B(2), B(2), two_alpha);
}

// The polytopic terms of MODEL.md 4c for one vertex: P2 D in block (1,2), sym(P3 D) in (2,2).
void add_vertex_terms(BlockWriter& w, const LmiParams& p, const VariableLayout& L, const Eigen::Matrix4d& D) {
  const auto B = [&p](int k) { return m_block_position(p, k); };
  const int n = L.n;
  const auto p3 = [&](int i, int k) {  // index of P3[min, max] in the upper triangle
    const int a = std::min(i, k), b = std::max(i, k);
    return L.P3 + a * n - a * (a - 1) / 2 + (b - a);
  };
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < n; ++k)
      for (int j = 0; j < n; ++j) {
        const double dkj = D(k, j);
        if (dkj == 0.0) continue;
        w.place(L.P2 + i * n + k, B(1), B(2), i, j, dkj);  // (P2 D)_ij
        // (P3 D)_ij at (i, j), mirrored to (j, i): sym(P3 D) = P3 D + (P3 D)^T.
        w.place(p3(i, k), B(2), B(2), i, j, i == j ? 2.0 * dkj : dkj);
      }
}

AffineBlock build_M(const LmiParams& p, const VariableLayout& L, const RateVertex* vertex) {
  const int n = L.n;
  const bool norm = p.rate_bound == RateBound::Norm;
  const auto B = [&p](int k) { return m_block_position(p, k); };
  AffineBlock blk = make_block(vertex != nullptr ? vertex->name : "M", m_block_count(p) * n, true, L.count);
  BlockWriter w(blk, n);
  // (1,1) Pi11 = -sym(X) + (eps3 + eps4) M1 I + gamma I
  w.full_sym(L.X, B(1), -1.0);
  if (norm) {
    w.eps_identity(L, p, 2, B(1), p.M1);
    w.eps_identity(L, p, 3, B(1), p.M1);
  }
  for (int i = 0; i < n; ++i) w.place(L.gamma, B(1), B(1), i, i, 1.0);
  // (1,2) P1 - Y
  w.symmetric(L.P1, B(1), B(2), 1.0);
  w.full(L.Y, B(1), B(2), -1.0, false);
  // (1,3) X^T, (1,4) P2, (1,5) Y (corrected) or Y^T (as printed), (1,6) P2
  w.full(L.X, B(1), B(3), 1.0, true);
  w.full(L.P2, B(1), B(4), 1.0, false);
  w.full(L.Y, B(1), B(5), 1.0, p.layout == LmiLayout::AsPrinted);
  if (norm) w.full(L.P2, B(1), B(6), 1.0, false);
  // (2,2) Pi22 = sym(P2) + (eps3 + eps4) M2 I + gamma I
  w.full_sym(L.P2, B(2), 1.0);
  if (norm) {
    w.eps_identity(L, p, 2, B(2), p.M2);
    w.eps_identity(L, p, 3, B(2), p.M2);
  }
  for (int i = 0; i < n; ++i) w.place(L.gamma, B(2), B(2), i, i, 1.0);
  // (2,7) P2^T, (2,8) P3, (2,9) I, (2,10) I
  w.full(L.P2, B(2), B(7), 1.0, true);
  if (norm) w.symmetric(L.P3, B(2), B(8), 1.0);
  for (int i = 0; i < n; ++i) {
    w.place_constant(B(2), B(9), i, i, 1.0);
    w.place_constant(B(2), B(10), i, i, 1.0);
  }
  // Diagonal multipliers: (3,3) -eps5, (4,4) -eps6, (5,5) -eps6, (6,6) -eps3, (7,7) -eps5,
  // (8,8) -eps4, (9,9) -eps1, (10,10) -eps2.
  const int diag_eps[8][2] = {{3, 5}, {4, 6}, {5, 6}, {6, 3}, {7, 5}, {8, 4}, {9, 1}, {10, 2}};
  for (const auto& d : diag_eps) {
    if (!norm && (d[0] == 6 || d[0] == 8)) continue;
    w.eps_identity(L, p, d[1] - 1, B(d[0]), -1.0);
  }
  if (vertex != nullptr) add_vertex_terms(w, p, L, vertex->D);
  if (p.form == LmiForm::Sound) add_attitude_blocks(w, p, L);
  if (p.decay_rate != 0.0) add_decay_terms(w, p, L);
  compress(blk);
  return blk;
}

}  // namespace

void AffineBlock::evaluate_into(const Eigen::VectorXd& x, Eigen::MatrixXd& out) const {
  out = F0;
  for (std::size_t i = 0; i < F.size(); ++i) {
    const double xi = x[static_cast<Eigen::Index>(i)];
    for (const auto& e : F[i]) out(e.row, e.col) += xi * e.value;
  }
}

Eigen::MatrixXd AffineBlock::evaluate(const Eigen::VectorXd& x) const {
  Eigen::MatrixXd S;
  evaluate_into(x, S);
  return S;
}

int m_block_count(const LmiParams& params) {
  return (params.form == LmiForm::Sound ? 12 : 10) - (params.rate_bound == RateBound::Polytopic ? 2 : 0);
}

std::vector<RateVertex> rate_vertices(const LmiParams& params) {
  std::vector<RateVertex> out;
  if (params.rate_bound != RateBound::Polytopic) return out;
  if (!params.rate_box) throw std::logic_error("rate_vertices: the polytopic bound needs a rate box");
  const Eigen::Vector3d& box = *params.rate_box;
  const Eigen::Vector3d& a = params.rate_coefficients;
  const Eigen::Vector3d& ea = params.rate_coefficient_error;
  // Row i of D is a_i times two rates: row p (q, r), row q (p, r), row r (p, q). Entry
  // (row, col) of D (4 x 4, altitude row and column 0) and the rate that multiplies a_row.
  // Row p: D(1,2) = a1 r, D(1,3) = a1 q; row q: D(2,1) = a2 r, D(2,3) = a2 p; row r:
  // D(3,1) = a3 q, D(3,2) = a3 p. The six signed rates are in sign order (q, r, p, r, p, q).
  const int rate_of[6] = {1, 2, 0, 2, 0, 1};    // which box component each sign applies to
  const int row_of[6] = {0, 0, 1, 1, 2, 2};     // which a_i (row p, q, r)
  const int entry[6][2] = {{1, 3}, {1, 2}, {2, 3}, {2, 1}, {3, 2}, {3, 1}};  // where a_i * rate goes
  for (int bits = 0; bits < 64; ++bits) {
    RateVertex v;
    v.name = "M[";
    v.D.setZero();
    v.D_error.setZero();
    for (int k = 0; k < 6; ++k) {
      const bool minus = ((bits >> (5 - k)) & 1) != 0;  // '+' first, the first sign outermost
      v.name += minus ? '-' : '+';
      const double rate = minus ? -box(rate_of[k]) : box(rate_of[k]);
      v.rates[static_cast<std::size_t>(k)] = rate;
      const int i = row_of[k];
      v.D(entry[k][0], entry[k][1]) = a(i) * rate;
      // |fl(fl(a) fl(r)) - a r| <= 2u (1 + u) |fl(a)| |fl(r)| + (1 + u) e_a |fl(r)| for the rate
      // as written in decimal (one rounding of reading it, one of the product); 2.01u and 1.01
      // cover the (1 + u) factors, upward rounding the evaluation.
      using namespace detail;
      v.D_error(entry[k][0], entry[k][1]) = mul_up(
          add_up(mul_up(2.01 * kUnitRoundoff, std::fabs(a(i))), mul_up(1.01, ea(i))), std::fabs(rate));
    }
    v.name += "]";
    out.push_back(std::move(v));
  }
  return out;
}

int Lmi::total_size() const {
  int m = 0;
  for (const auto& b : blocks) m += b.size;
  return m;
}

VariableLayout make_layout(const LmiParams& params) {
  VariableLayout L;
  const int n = params.channels;
  const int sym = n * (n + 1) / 2;
  L.n = n;
  L.P1 = 0;
  L.P2 = L.P1 + sym;
  L.P3 = L.P2 + n * n;
  L.X = L.P3 + sym;
  L.Y = L.X + n * n;
  L.gamma = L.Y + n * n;
  L.count = L.gamma + 1;
  auto add_sym = [&](const char* name) {
    for (int i = 0; i < n; ++i)
      for (int j = i; j < n; ++j) L.names.push_back(std::string(name) + "[" + std::to_string(i) + "," + std::to_string(j) + "]");
  };
  auto add_full = [&](const char* name) {
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) L.names.push_back(std::string(name) + "[" + std::to_string(i) + "," + std::to_string(j) + "]");
  };
  add_sym("P1");
  add_full("P2");
  add_sym("P3");
  add_full("X");
  add_full("Y");
  L.names.push_back("gamma");
  for (int i = 0; i < epsilon_count(params); ++i) {
    if (epsilon_used(params, i) && params.epsilon[static_cast<std::size_t>(i)].free) {
      L.eps[static_cast<std::size_t>(i)] = L.count++;
      L.names.push_back("eps" + std::to_string(i + 1));
    }
  }
  return L;
}

Lmi build_lmi(const LmiParams& params) {
  Lmi lmi;
  lmi.params = params;
  lmi.variables = make_layout(params);
  const VariableLayout& L = lmi.variables;
  const int n = L.n;

  if (params.rate_bound == RateBound::Polytopic) {
    for (const RateVertex& v : rate_vertices(params)) lmi.blocks.push_back(build_M(params, L, &v));
  } else {
    lmi.blocks.push_back(build_M(params, L, nullptr));
  }

  // Theorem 1: [[P1, P2], [P2^T, P3]] > 0, written -P < 0.
  AffineBlock P = make_block("P", 2 * n, true, L.count);
  {
    BlockWriter w(P, n);
    w.symmetric(L.P1, 0, 0, -1.0);
    w.full(L.P2, 0, 1, -1.0, false);
    w.symmetric(L.P3, 1, 1, -1.0);
  }
  // (30): P1 > eps5 I and P3 > eps6 I, written eps I - P < 0.
  AffineBlock P1b = make_block("P1-eps5", n, true, L.count);
  {
    BlockWriter w(P1b, n);
    w.symmetric(L.P1, 0, 0, -1.0);
    w.eps_identity(L, params, 4, 0, 1.0);
  }
  AffineBlock P3b = make_block("P3-eps6", n, true, L.count);
  {
    BlockWriter w(P3b, n);
    w.symmetric(L.P3, 0, 0, -1.0);
    w.eps_identity(L, params, 5, 0, 1.0);
  }
  AffineBlock G = make_block("gamma", 1, true, L.count);
  G.F[static_cast<std::size_t>(L.gamma)].push_back({0, 0, -1.0});
  for (auto* b : {&P, &P1b, &P3b, &G}) {
    compress(*b);
    lmi.blocks.push_back(std::move(*b));
  }

  // Hard bounds of free multipliers: min - eps <= 0 and eps - max <= 0, never relaxed by t.
  for (int i = 0; i < kMaxEpsilon; ++i) {
    const int var = L.eps[static_cast<std::size_t>(i)];
    if (var < 0) continue;
    const EpsilonSpec& e = params.epsilon[static_cast<std::size_t>(i)];
    AffineBlock lo = make_block("eps" + std::to_string(i + 1) + "-min", 1, false, L.count);
    lo.F0(0, 0) = e.min;
    lo.F[static_cast<std::size_t>(var)].push_back({0, 0, -1.0});
    AffineBlock hi = make_block("eps" + std::to_string(i + 1) + "-max", 1, false, L.count);
    hi.F0(0, 0) = -e.max;
    hi.F[static_cast<std::size_t>(var)].push_back({0, 0, 1.0});
    lmi.blocks.push_back(std::move(lo));
    lmi.blocks.push_back(std::move(hi));
  }
  return lmi;
}

}  // namespace helisynth
