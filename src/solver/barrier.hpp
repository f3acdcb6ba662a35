#pragma once
// Internal: the centring objective of the path-following method (the engine that minimises
// it is behind newton_engine.hpp).
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Dense>

#include "helisynth/lmi.hpp"
#include "helisynth/solve.hpp"

namespace helisynth::detail {

enum class BarrierMode {
  Feasibility,  // z = (x, t): relaxed blocks t I - F_k(x) > 0, objective t
  MaxDecay,     // z = x: relaxed blocks -margin I - F_k(x) > 0, objective -gamma
  Centre,       // z = x: relaxed blocks -margin I - F_k(x) > 0, no linear objective
};

// Kronecker structure. A matrix variable V (n x n: P1, P2, P3, X, Y) enters block k as
//   F_k(dV) = sum_t c_t (E_{a_t} dV E_{b_t}^T + E_{b_t} dV^T E_{a_t}^T),
// E_a = e_a (x) I_n the a-th n-row slice of the block, so the Hessian of two matrix variables
// is a sum of Kronecker products of n x n sub-blocks of S_k^-1 (barrier.cpp). The terms are
// read off the sparse F_i and every F_i of the variable is checked against them; a block
// where that fails is assembled entry by entry from the row sets instead.
struct KronTerm {
  double c;
  int a;
  int b;
};
struct MatrixGroup {
  int offset;  // first variable of V in x
  int count;   // n^2 (full) or n(n+1)/2 (symmetric: upper triangle row by row)
  bool symmetric;
};

/// How the Hessian is assembled: Kronecker products where the structure allows (Automatic
/// does so for n >= 4, where it is as fast or faster: docs/PERFORMANCE.md), or entry by entry from the
/// row sets of the F_i (the general route). Both give the same matrix up to rounding.
enum class HessianRoute { Automatic, Kronecker, Entries };

/// phi(z) = c^T z + mu * ( -sum_k w_k log det S_k(z) - log(1 - x^T D x / R^2) ), with S_k = t I - F_k(x)
/// (Feasibility, relaxed), -margin I - F_k(x) (other modes, relaxed), -F_k(x) (hard bounds),
/// w_k = lmi.block_weight[k] and D = diag(lmi.norm_weight) (ones for an ordinary Lmi).
/// This is mu times the textbook centring objective c^T z/mu + barrier: the same Newton
/// steps, but a gradient of order one whose x-part is exactly the dual residual
/// sum_k <Z_k, F_ki> (+ the radius term) with Z_k = mu w_k S_k^-1.
class BarrierFunction {
 public:
  BarrierFunction(const Lmi& lmi, BarrierMode mode, double mu, double margin, double radius,
                  HessianRoute route = HessianRoute::Automatic);

  int dimension() const { return nz_; }
  /// c of phi = c^T z + mu * barrier: e_t (Feasibility), -e_gamma (MaxDecay), 0 (Centre).
  const Eigen::VectorXd& linear_objective() const { return c_; }
  double mu() const { return mu_; }
  BarrierMode mode() const { return mode_; }

  /// False when z is outside the domain (some S_k not positive definite, |x| >= R).
  bool evaluate(const double* z);
  /// Valid after a successful evaluate(z) of the same z.
  double value() const { return value_; }
  const Eigen::VectorXd& gradient();
  const Eigen::MatrixXd& hessian();
  /// S_k^-1 of every block at the last evaluated z.
  std::vector<Eigen::MatrixXd> inverses() const;
  /// Until the next evaluate(): gradient() and hessian() use the symmetric G_k in place of
  /// S_k^-1, i.e. c + mu sum_k w_k tr(G_k F_ki) and mu sum_k w_k tr(G_k F_ki G_k F_kj) (with
  /// the t entries as for S_k^-1). With G_k = Z_k this is the dual residual, with the
  /// Nesterov-Todd scaling points it is the primal-dual Schur matrix (primal_dual.cpp).
  void set_inverses(std::vector<Eigen::MatrixXd> G);
  /// Number of blocks whose Hessian is assembled from Kronecker products (the others go
  /// entry by entry); for tests.
  int kronecker_blocks() const;
  /// Number of log terms counted with multiplicity (and block weight): the duality gap is
  /// this times mu.
  double barrier_degree() const;
  /// Weight of block k in the barrier (1 unless the Lmi is a reduction).
  double block_weight(std::size_t k) const { return block_weight_[k]; }

 private:
  void ensure_inverses();

  const Lmi& lmi_;
  BarrierMode mode_;
  double mu_;
  double margin_;
  double radius_;
  int nx_;
  int nz_;
  Eigen::VectorXd c_;
  Eigen::VectorXd z_;
  double value_ = 0.0;
  // The radius term is kept as -log(1 - |q|^2), q_i = sqrt(w_i) x_i / R (a constant 2 log R
  // dropped): R^2 over- or underflows for R near the ends of the double range, q does not.
  double slack_ = 0.0;     // 1 - |q|^2
  Eigen::VectorXd norm_weight_;  // w_i (all ones unless the Lmi is a reduction)
  std::vector<double> block_weight_;
  Eigen::VectorXd q_;
  std::vector<Eigen::LLT<Eigen::MatrixXd>> chol_;
  std::vector<Eigen::MatrixXd> W_;   // S_k^-1
  std::vector<Eigen::MatrixXd> S_;   // S_k at the last evaluated z
  bool have_inverses_ = false;
  bool have_gradient_ = false;
  bool have_hessian_ = false;
  Eigen::VectorXd grad_;
  Eigen::MatrixXd hess_;
  // Per block, the variables with a non-empty coefficient matrix (for the sparse Hessian).
  std::vector<std::vector<int>> active_;

  // Per block: Kronecker terms of the matrix variables (KronTerm), or the row-set route.
  struct BlockPlan {
    bool kronecker = false;
    std::vector<std::pair<int, std::vector<KronTerm>>> groups;  // (index into groups_, terms)
    std::vector<int> loose;  // active variables outside the matrix variables (gamma, eps)
  };
  bool detect_terms(const AffineBlock& b, const MatrixGroup& g, std::vector<KronTerm>& terms) const;
  void add_kronecker_block(std::size_t k, double muk);
  void add_row_set_block(std::size_t k, double muk);
  std::vector<MatrixGroup> groups_;
  std::vector<BlockPlan> plan_;
  // Work space of the Kronecker assembly.
  Eigen::MatrixXd A1_, B1_, A2_, B2_, R1_, R2_, Hfull_;
  // For the Hessian, per block and active variable: the rows F_i touches, the row slot of
  // each entry of F_i, and a buffer for those rows of F_i S^-1.
  struct RowSet {
    std::vector<int> index;
    std::vector<Eigen::Index> slot;
    Eigen::MatrixXd values;
  };
  std::vector<std::vector<RowSet>> rows_;
};

}  // namespace helisynth::detail
