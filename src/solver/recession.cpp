// Recession coordinates of feasp's program and their place on the central path (recession.hpp).
#include "solver/recession.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

namespace helisynth::detail {
namespace {

// +1 when F (both triangles stored) is negative semidefinite, -1 when positive semidefinite,
// 0 when indefinite (or zero). Only the rows F touches can carry eigenvalues other than 0.
int semidefinite_sign(const std::vector<SymEntry>& F) {
  std::vector<int> rows;
  for (const auto& e : F) rows.push_back(e.row);
  std::sort(rows.begin(), rows.end());
  rows.erase(std::unique(rows.begin(), rows.end()), rows.end());
  const auto at = [&rows](int r) { return std::lower_bound(rows.begin(), rows.end(), r) - rows.begin(); };
  const Eigen::Index m = static_cast<Eigen::Index>(rows.size());
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(m, m);
  for (const auto& e : F) A(at(e.row), at(e.col)) += e.value;
  if (m == 0) return 0;
  const Eigen::VectorXd ev = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(A, Eigen::EigenvaluesOnly).eigenvalues();
  if (ev.maxCoeff() <= 0.0) return +1;
  if (ev.minCoeff() >= 0.0) return -1;
  return 0;
}

// The barrier along coordinate j: its derivative in x_j at z with x_j = s, or NaN outside the
// domain. Only the blocks that x_j enters and the radius term depend on s.
class CoordinateBarrier {
 public:
  CoordinateBarrier(const Lmi& lmi, int j, const Eigen::VectorXd& z) : lmi_(lmi), j_(j), x_(z.head(lmi.variables.count)) {
    t_ = z[z.size() - 1];
    for (std::size_t k = 0; k < lmi.blocks.size(); ++k)
      if (!lmi.blocks[k].F[static_cast<std::size_t>(j)].empty()) blocks_.push_back(k);
    w_ = lmi.norm_weight.empty() ? Eigen::VectorXd::Ones(x_.size())
                                 : Eigen::Map<const Eigen::VectorXd>(lmi.norm_weight.data(), x_.size()).eval();
    const double R = lmi.params.radius;
    rest_ = 0.0;  // |q|^2 of the other coordinates, q_i = sqrt(w_i) x_i / R
    for (Eigen::Index i = 0; i < x_.size(); ++i)
      if (i != j) rest_ += w_[i] * (x_[i] / R) * (x_[i] / R);
  }

  double derivative(double s) {
    const double R = lmi_.params.radius;
    const double qj = std::sqrt(w_[j_]) * s / R;
    const double slack = 1.0 - rest_ - qj * qj;
    if (!(slack > 0.0)) return std::numeric_limits<double>::quiet_NaN();
    x_[j_] = s;
    double d = 2.0 * (std::sqrt(w_[j_]) / R) * qj / slack;  // d/ds -log(slack)
    for (std::size_t k : blocks_) {
      const AffineBlock& b = lmi_.blocks[k];
      b.evaluate_into(x_, S_);
      S_ = -S_;
      if (b.relaxed) S_.diagonal().array() += t_;
      const Eigen::LLT<Eigen::MatrixXd> llt(S_);
      if (llt.info() != Eigen::Success) return std::numeric_limits<double>::quiet_NaN();
      W_ = llt.solve(Eigen::MatrixXd::Identity(b.size, b.size));
      double tr = 0.0;  // d/ds -log det S = tr(S^-1 F_kj)
      for (const auto& e : b.F[static_cast<std::size_t>(j_)]) tr += W_(e.col, e.row) * e.value;
      const double weight = lmi_.block_weight.empty() ? 1.0 : lmi_.block_weight[k];
      d += weight * tr;
    }
    return std::isfinite(d) ? d : std::numeric_limits<double>::quiet_NaN();
  }

  // The largest |s| the radius allows.
  double radius_limit() const { return lmi_.params.radius * std::sqrt(std::max(0.0, 1.0 - rest_)) / std::sqrt(w_[j_]); }

 private:
  const Lmi& lmi_;
  int j_;
  Eigen::VectorXd x_;
  double t_ = 0.0;
  std::vector<std::size_t> blocks_;
  Eigen::VectorXd w_;
  double rest_ = 0.0;
  Eigen::MatrixXd S_, W_;
};

// The minimiser of the convex barrier along x_j = s0 + sign * d, d >= 0: doubling d until the
// derivative turns non-negative or the domain ends, then bisection (geometric while the
// bracket spans more than a factor 4). Returns the last d known to lower the barrier.
double line_minimum(CoordinateBarrier& f, double s0, int sign) {
  const auto slope = [&](double d) { return sign * f.derivative(s0 + sign * d); };
  if (!(slope(0.0) < 0.0)) return 0.0;
  const double limit = f.radius_limit() + std::fabs(s0);  // d beyond this leaves the radius
  double lo = 0.0;
  double hi = std::max(1.0, std::fabs(s0));
  for (int k = 0; k < 2100; ++k) {  // ends within ~2100 doublings of the double range
    if (hi >= limit) {
      hi = limit;
      break;
    }
    const double g = slope(hi);
    if (!(g < 0.0)) break;
    lo = hi;
    hi *= 2.0;
  }
  for (int k = 0; k < 200 && hi - lo > 1e-9 * hi; ++k) {
    const double mid = lo > 0.0 && hi > 4.0 * lo ? std::sqrt(lo * hi) : 0.5 * (lo + hi);
    if (!(mid > lo && mid < hi)) break;
    if (slope(mid) < 0.0) {
      lo = mid;
    } else {
      hi = mid;
    }
  }
  return lo;
}

}  // namespace

std::vector<RecessionCoordinate> recession_coordinates(const Lmi& lmi) {
  std::vector<RecessionCoordinate> out;
  for (int j = 0; j < lmi.variables.count; ++j) {
    int sign = 0;
    bool consistent = true;
    for (const AffineBlock& b : lmi.blocks) {
      const auto& F = b.F[static_cast<std::size_t>(j)];
      if (F.empty()) continue;
      const int s = semidefinite_sign(F);
      if (s == 0 || (sign != 0 && s != sign)) {
        consistent = false;
        break;
      }
      sign = s;
    }
    if (consistent && sign != 0) out.push_back({j, sign});
  }
  return out;
}

void place_recession_coordinates(const Lmi& lmi, const std::vector<RecessionCoordinate>& coords, Eigen::VectorXd& z) {
  for (const RecessionCoordinate& c : coords) {
    CoordinateBarrier f(lmi, c.index, z);
    const double s0 = z[c.index];
    const double d = line_minimum(f, s0, c.sign);
    z[c.index] = s0 + c.sign * d;
  }
}

}  // namespace helisynth::detail
