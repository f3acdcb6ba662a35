#pragma once
// Internal, Ipopt engine only: the shape of every NLP the engine hands Ipopt (ipopt_backend.cpp's
// centring objective, and bench/ipopt_floor.cpp's free one): min_z f(z) in n variables with no
// bounds, no constraints and a dense Hessian, from a given start point.
#include <IpTNLP.hpp>

#include <Eigen/Core>

namespace helisynth::detail {

class UnconstrainedNlp : public Ipopt::TNLP {
 public:
  explicit UnconstrainedNlp(int dimension) : n_(dimension), point_(Eigen::VectorXd::Zero(dimension)) {}
  int dimension() const { return n_; }
  /// The start of the next (Re)OptimizeTNLP call; after it, the point Ipopt returned.
  void set_point(const Eigen::VectorXd& z) { point_ = z; }
  const Eigen::VectorXd& point() const { return point_; }

  bool get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac_g, Ipopt::Index& nnz_h_lag,
                    IndexStyleEnum& index_style) final {
    n = n_;
    m = 0;
    nnz_jac_g = 0;
    nnz_h_lag = n * (n + 1) / 2;
    index_style = C_STYLE;
    return true;
  }

  bool get_bounds_info(Ipopt::Index n, Ipopt::Number* x_l, Ipopt::Number* x_u, Ipopt::Index, Ipopt::Number*,
                       Ipopt::Number*) final {
    for (Ipopt::Index i = 0; i < n; ++i) {
      x_l[i] = -2e19;  // below nlp_lower_bound_inf: no bound
      x_u[i] = 2e19;
    }
    return true;
  }

  bool get_starting_point(Ipopt::Index n, bool init_x, Ipopt::Number* x, bool, Ipopt::Number*, Ipopt::Number*,
                          Ipopt::Index, bool, Ipopt::Number*) final {
    if (!init_x) return false;
    for (Ipopt::Index i = 0; i < n; ++i) x[i] = point_[i];
    return true;
  }

  bool eval_g(Ipopt::Index, const Ipopt::Number*, bool, Ipopt::Index, Ipopt::Number*) final { return true; }

  bool eval_jac_g(Ipopt::Index, const Ipopt::Number*, bool, Ipopt::Index, Ipopt::Index, Ipopt::Index*,
                  Ipopt::Index*, Ipopt::Number*) final {
    return true;
  }

  bool eval_h(Ipopt::Index n, const Ipopt::Number* x, bool new_x, Ipopt::Number obj_factor, Ipopt::Index,
              const Ipopt::Number*, bool, Ipopt::Index, Ipopt::Index* iRow, Ipopt::Index* jCol,
              Ipopt::Number* values) final {
    if (values != nullptr) return hessian_lower(x, new_x, obj_factor, values);
    Ipopt::Index k = 0;  // the structure: the dense lower triangle, row by row
    for (Ipopt::Index i = 0; i < n; ++i)
      for (Ipopt::Index j = 0; j <= i; ++j, ++k) {
        iRow[k] = i;
        jCol[k] = j;
      }
    return true;
  }

  void finalize_solution(Ipopt::SolverReturn, Ipopt::Index n, const Ipopt::Number* x, const Ipopt::Number*,
                         const Ipopt::Number*, Ipopt::Index, const Ipopt::Number*, const Ipopt::Number*,
                         Ipopt::Number, const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) final {
    point_ = Eigen::Map<const Eigen::VectorXd>(x, n);
  }

 protected:
  /// obj_factor times the lower triangle of f's Hessian at x, row by row (n(n+1)/2 values);
  /// false when x is outside f's domain.
  virtual bool hessian_lower(const Ipopt::Number* x, bool new_x, Ipopt::Number obj_factor, Ipopt::Number* values) = 0;

 private:
  int n_;
  Eigen::VectorXd point_;
};

}  // namespace helisynth::detail
