// The n = 1 reduction of LMI (31) and the lift of primal and dual points (reduce.hpp).
#include "solver/reduce.hpp"

namespace helisynth::detail {
namespace {

bool same_entries(const std::vector<SymEntry>& a, const std::vector<SymEntry>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t e = 0; e < a.size(); ++e)
    if (a[e].row != b[e].row || a[e].col != b[e].col || a[e].value != b[e].value) return false;
  return true;
}

// A block of `full` is lifted (F1 (x) I_n) when it is n times its reduced counterpart.
bool lifted(const AffineBlock& full, const AffineBlock& reduced, int n) {
  return n >= 2 && full.size == n * reduced.size;
}

}  // namespace

bool is_reducible(const Lmi& lmi) {
  if (lmi.variables.n < 2 || !lmi.block_weight.empty() || !lmi.norm_weight.empty()) return false;
  if (lmi.params.channels != lmi.variables.n) return false;
  // D_v of the polytopic bound couples the channels: no symmetry reduction (MODEL.md 4c).
  if (lmi.params.rate_bound == RateBound::Polytopic) return false;
  const Lmi ref = build_lmi(lmi.params);
  if (ref.variables.count != lmi.variables.count || ref.blocks.size() != lmi.blocks.size()) return false;
  for (std::size_t k = 0; k < ref.blocks.size(); ++k) {
    const AffineBlock& a = ref.blocks[k];
    const AffineBlock& b = lmi.blocks[k];
    if (a.name != b.name || a.size != b.size || a.relaxed != b.relaxed || a.F.size() != b.F.size()) return false;
    if (a.F0 != b.F0) return false;
    for (std::size_t i = 0; i < a.F.size(); ++i)
      if (!same_entries(a.F[i], b.F[i])) return false;
  }
  return true;
}

Lmi reduce_lmi(const Lmi& full) {
  LmiParams p = full.params;
  p.channels = 1;
  Lmi r = build_lmi(p);
  const int n = full.variables.n;
  r.block_weight.resize(r.blocks.size());
  for (std::size_t k = 0; k < r.blocks.size(); ++k)
    r.block_weight[k] = lifted(full.blocks[k], r.blocks[k], n) ? n : 1.0;
  // P1, P2, P3, X, Y occupy the indices before gamma; each stands for n diagonal entries.
  r.norm_weight.assign(static_cast<std::size_t>(r.variables.count), 1.0);
  for (int i = 0; i < r.variables.gamma; ++i) r.norm_weight[static_cast<std::size_t>(i)] = n;
  return r;
}

Eigen::VectorXd lift_primal(const Lmi& full, const Lmi& reduced, const Eigen::VectorXd& x1) {
  const Decision d1 = unpack(reduced, x1);
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(full.variables.n, full.variables.n);
  Decision d;
  d.P1 = d1.P1(0, 0) * I;
  d.P2 = d1.P2(0, 0) * I;
  d.P3 = d1.P3(0, 0) * I;
  d.X = d1.X(0, 0) * I;
  d.Y = d1.Y(0, 0) * I;
  d.gamma = d1.gamma;
  d.epsilon = d1.epsilon;
  return pack(full, d);
}

Eigen::VectorXd reduce_point(const Lmi& full, const Lmi& reduced, const Eigen::VectorXd& x) {
  const Decision d = unpack(full, x);
  const double n = full.variables.n;
  auto mean = [&](const Eigen::MatrixXd& V) { return Eigen::MatrixXd::Constant(1, 1, V.trace() / n); };
  Decision d1;
  d1.P1 = mean(d.P1);
  d1.P2 = mean(d.P2);
  d1.P3 = mean(d.P3);
  d1.X = mean(d.X);
  d1.Y = mean(d.Y);
  d1.gamma = d.gamma;
  d1.epsilon = d.epsilon;
  return pack(reduced, d1);
}

std::vector<DualBlock> lift_dual(const Lmi& full, const Lmi& reduced, const std::vector<DualBlock>& Z1) {
  std::vector<DualBlock> out;
  if (Z1.size() != full.blocks.size()) return out;
  const int n = full.variables.n;
  for (std::size_t k = 0; k < full.blocks.size(); ++k) {
    if (!lifted(full.blocks[k], reduced.blocks[k], n)) {
      out.push_back({full.blocks[k].name, Z1[k].Z});
      continue;
    }
    const Eigen::MatrixXd& z = Z1[k].Z;
    const Eigen::Index m = z.rows();
    Eigen::MatrixXd Z = Eigen::MatrixXd::Zero(m * n, m * n);
    // Row index br * n + i of the full block, as the builder lays blocks out.
    for (Eigen::Index br = 0; br < m; ++br)
      for (Eigen::Index bc = 0; bc < m; ++bc)
        for (int i = 0; i < n; ++i) Z(br * n + i, bc * n + i) = z(br, bc) / n;
    out.push_back({full.blocks[k].name, std::move(Z)});
  }
  return out;
}

}  // namespace helisynth::detail
