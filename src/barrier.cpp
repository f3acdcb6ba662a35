// The log-det barrier centring objective: value, gradient tr(S^-1 F_i) and Hessian
// tr(S^-1 F_i S^-1 F_j) from the sparse coefficient matrices.
#include "barrier.hpp"

#include <cmath>

namespace helisynth::detail {

BarrierFunction::BarrierFunction(const Lmi& lmi, BarrierMode mode, double mu, double margin, double radius)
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
  // The rows each F_i touches depend only on the sparsity: fix them (and the buffers) once.
  rows_.resize(lmi.blocks.size());
  for (std::size_t k = 0; k < lmi.blocks.size(); ++k) {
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

const Eigen::MatrixXd& BarrierFunction::hessian() {
  if (have_hessian_) return hess_;
  ensure_inverses();
  hess_ = Eigen::MatrixXd::Zero(nz_, nz_);
  for (std::size_t k = 0; k < lmi_.blocks.size(); ++k) {
    const AffineBlock& b = lmi_.blocks[k];
    const Eigen::MatrixXd& W = W_[k];
    const double muk = mu_ * block_weight_[k];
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
    if (mode_ == BarrierMode::Feasibility && b.relaxed) {
      // d/dt tr(W F_i) = -tr(W^2 F_i);  d/dt [-tr W] = tr(W^2) = |W|_F^2. Only the entries
      // of W^2 that F_i touches are formed, as column dot products (W symmetric).
      for (int i : act) {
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
  hess_.topLeftCorner(nx_, nx_).noalias() += (4.0 * mu_ / (slack_ * slack_)) * aq * aq.transpose();
  // Only the lower triangle was accumulated; mirror it.
  hess_.triangularView<Eigen::StrictlyUpper>() = hess_.transpose();
  have_hessian_ = true;
  return hess_;
}

}  // namespace helisynth::detail
