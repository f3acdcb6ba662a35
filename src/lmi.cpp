// LMI (31) in affine form, and the direct block assembly used as a second route.
#include "helisynth/lmi.hpp"

#include <algorithm>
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

// Block (row, col) of the 10 x 10 (12 x 12) layout, 1-based as in MODEL.md.
constexpr int B(int k) { return k - 1; }

// The sound form's additions (MODEL.md 4b): the Young bounds of 2 x1til^T P1 Delta x2til and
// 2 x2til^T P2^T Delta x2til.
void add_attitude_blocks(BlockWriter& w, const LmiParams& p, const VariableLayout& L) {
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
  const double two_alpha = 2.0 * p.decay_rate;
  w.symmetric(L.P1, B(1), B(1), two_alpha);
  w.full(L.P2, B(1), B(2), two_alpha, false);
  w.symmetric(L.P3, B(2), B(2), two_alpha);
}

AffineBlock build_M(const LmiParams& p, const VariableLayout& L) {
  const int n = L.n;
  AffineBlock blk = make_block("M", m_block_count(p) * n, true, L.count);
  BlockWriter w(blk, n);
  // (1,1) Pi11 = -sym(X) + (eps3 + eps4) M1 I + gamma I
  w.full_sym(L.X, B(1), -1.0);
  w.eps_identity(L, p, 2, B(1), p.M1);
  w.eps_identity(L, p, 3, B(1), p.M1);
  for (int i = 0; i < n; ++i) w.place(L.gamma, B(1), B(1), i, i, 1.0);
  // (1,2) P1 - Y
  w.symmetric(L.P1, B(1), B(2), 1.0);
  w.full(L.Y, B(1), B(2), -1.0, false);
  // (1,3) X^T, (1,4) P2, (1,5) Y (corrected) or Y^T (as printed), (1,6) P2
  w.full(L.X, B(1), B(3), 1.0, true);
  w.full(L.P2, B(1), B(4), 1.0, false);
  w.full(L.Y, B(1), B(5), 1.0, p.layout == LmiLayout::AsPrinted);
  w.full(L.P2, B(1), B(6), 1.0, false);
  // (2,2) Pi22 = sym(P2) + (eps3 + eps4) M2 I + gamma I
  w.full_sym(L.P2, B(2), 1.0);
  w.eps_identity(L, p, 2, B(2), p.M2);
  w.eps_identity(L, p, 3, B(2), p.M2);
  for (int i = 0; i < n; ++i) w.place(L.gamma, B(2), B(2), i, i, 1.0);
  // (2,7) P2^T, (2,8) P3, (2,9) I, (2,10) I
  w.full(L.P2, B(2), B(7), 1.0, true);
  w.symmetric(L.P3, B(2), B(8), 1.0);
  for (int i = 0; i < n; ++i) {
    w.place_constant(B(2), B(9), i, i, 1.0);
    w.place_constant(B(2), B(10), i, i, 1.0);
  }
  // Diagonal multipliers: (3,3) -eps5, (4,4) -eps6, (5,5) -eps6, (6,6) -eps3, (7,7) -eps5,
  // (8,8) -eps4, (9,9) -eps1, (10,10) -eps2.
  const int diag_eps[8][2] = {{3, 5}, {4, 6}, {5, 6}, {6, 3}, {7, 5}, {8, 4}, {9, 1}, {10, 2}};
  for (const auto& d : diag_eps) w.eps_identity(L, p, d[1] - 1, B(d[0]), -1.0);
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

int m_block_count(const LmiParams& params) { return params.form == LmiForm::Sound ? 12 : 10; }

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
    if (params.epsilon[static_cast<std::size_t>(i)].free) {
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

  lmi.blocks.push_back(build_M(params, L));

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

// Writes the upper-triangle block table of (31) into a 10n x 10n (sound form: 12n x 12n) matrix
// through `put`, which receives (block row, block col, n x n terms); the caller mirrors it.
template <class Put>
void for_each_block_of_M(const Decision& d, const LmiParams& p, Put put) {
  const int n = static_cast<int>(d.P1.rows());
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(n, n);
  const auto& e = d.epsilon;
  const Eigen::MatrixXd Y15 = p.layout == LmiLayout::AsPrinted ? Eigen::MatrixXd(d.Y.transpose()) : d.Y;
  using Terms = std::vector<Eigen::MatrixXd>;
  // Each term is passed separately so the magnitude route can sum |term|.
  Terms pi11{-d.X, -d.X.transpose(), (e[2] * p.M1) * I, (e[3] * p.M1) * I, d.gamma * I};
  Terms b12{d.P1, -d.Y};
  Terms pi22{d.P2, d.P2.transpose(), (e[2] * p.M2) * I, (e[3] * p.M2) * I, d.gamma * I};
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
  put(1, 6, Terms{d.P2});
  put(2, 2, pi22);
  put(2, 7, Terms{d.P2.transpose()});
  put(2, 8, Terms{d.P3});
  put(2, 9, Terms{I});
  put(2, 10, Terms{I});
  put(3, 3, Terms{-e[4] * I});
  put(4, 4, Terms{-e[5] * I});
  put(5, 5, Terms{-e[5] * I});
  put(6, 6, Terms{-e[2] * I});
  put(7, 7, Terms{-e[4] * I});
  put(8, 8, Terms{-e[3] * I});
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
Eigen::MatrixXd assemble(const Decision& d, const LmiParams& p) {
  const int n = static_cast<int>(d.P1.rows());
  const int m = m_block_count(p) * n;
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(m, m);
  for_each_block_of_M(d, p, [&](int br, int bc, const std::vector<Eigen::MatrixXd>& terms) {
    Eigen::MatrixXd sum = Eigen::MatrixXd::Zero(n, n);
    for (const auto& t : terms) {
      if (kMagnitude) {
        sum += t.cwiseAbs();
      } else {
        sum += t;
      }
    }
    M.block((br - 1) * n, (bc - 1) * n, n, n) = sum;
    if (br != bc) M.block((bc - 1) * n, (br - 1) * n, n, n) = sum.transpose();
  });
  return M;
}

}  // namespace

Eigen::MatrixXd assemble_M(const Decision& d, const LmiParams& params) { return assemble<false>(d, params); }

Eigen::MatrixXd assemble_M_magnitude(const Decision& d, const LmiParams& params) {
  return assemble<true>(d, params);
}

Gains extract_gains(const Decision& d) {
  Gains g;
  g.L1 = d.P1.fullPivLu().solve(d.X);
  g.L2 = d.P3.fullPivLu().solve(Eigen::MatrixXd(d.Y.transpose()));
  return g;
}

}  // namespace helisynth
