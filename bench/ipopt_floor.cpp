// The least a process can do that uses Ipopt as a Newton engine the way helisynth's barrier
// path does (issue 18: is a paper synth process 50x faster than the CVXOPT reference process
// reachable at all?). bench/startup.py runs it in the same loop as the synth and the Python
// process:
//
//     ipopt_floor CALLS ITERATIONS DIMENSION
//
// starts, registers Ipopt's options (IpoptApplicationFactory), sets them with NewtonEngine's own
// set_engine_options (default settings: print level 0, exact Hessian, no scaling, the dense
// LDL^T of dense_linear_solver.hpp in MA27's slot), runs Initialize(""), then CALLS (Re)OptimizeTNLP calls that take ITERATIONS
// Newton iterations in all (spread evenly, at least one each), and exits. Nothing is read or
// written. The objective is the cheapest there is, f(z) = |z - a_k|^2 / 2 in DIMENSION
// variables with a new a_k per call, and Ipopt is given twice its Hessian: each full Newton
// step (accepted by the line search: f decreases) halves the gradient, so a call runs until
// its max_iter (its iterations' count; a call of one iteration converges instead). Ipopt's
// getrusage calls are answered with zeros (cheaper than helisynth's clock). So every cost here
// is a lower bound on the same item in a synth process, whose path makes 9 Ipopt calls and 25
// Newton iterations on the 7-variable phase-1 system of the paper's LMI (its n = 1 reduction:
// 6 variables and t).
#include <IpIpoptApplication.hpp>
#include <IpSolveStatistics.hpp>
#include <sys/resource.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "solver/ipopt/engine_options.hpp"
#include "solver/ipopt/unconstrained_nlp.hpp"

namespace {

class Quadratic : public helisynth::detail::UnconstrainedNlp {
 public:
  explicit Quadratic(int n) : UnconstrainedNlp(n), a_(Eigen::VectorXd::Zero(n)) {}
  void set_hessian_scale(double h) { hessian_scale_ = h; }
  void shift(double s) { a_ = s * Eigen::VectorXd::LinSpaced(a_.size(), 1.0, static_cast<double>(a_.size())); }
  bool eval_f(Ipopt::Index n, const Ipopt::Number* x, bool, Ipopt::Number& obj) override {
    obj = 0.5 * (Eigen::Map<const Eigen::VectorXd>(x, n) - a_).squaredNorm();
    return true;
  }
  bool eval_grad_f(Ipopt::Index n, const Ipopt::Number* x, bool, Ipopt::Number* g) override {
    Eigen::Map<Eigen::VectorXd>(g, n) = Eigen::Map<const Eigen::VectorXd>(x, n) - a_;
    return true;
  }

 private:
  bool hessian_lower(const Ipopt::Number*, bool, Ipopt::Number obj_factor, Ipopt::Number* values) override {
    Ipopt::Index k = 0;
    for (Ipopt::Index i = 0; i < dimension(); ++i)
      for (Ipopt::Index j = 0; j <= i; ++j, ++k) values[k] = i == j ? hessian_scale_ * obj_factor : 0.0;
    return true;
  }

  Eigen::VectorXd a_;
  double hessian_scale_ = 1.0;
};

}  // namespace

// Ipopt's timing reads (about 90 getrusage calls per iteration) cost nothing here.
extern "C" int getrusage(__rusage_who_t, struct rusage* usage) noexcept {
  std::memset(usage, 0, sizeof *usage);
  return 0;
}

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: ipopt_floor CALLS ITERATIONS DIMENSION\n");
    return 2;
  }
  const int calls = std::atoi(argv[1]);
  const int total = std::atoi(argv[2]);
  const int dimension = std::atoi(argv[3]);
  if (calls < 0 || total < calls || dimension < 1) {
    std::fprintf(stderr, "ipopt_floor: 0 <= CALLS <= ITERATIONS and DIMENSION >= 1\n");
    return 2;
  }
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  auto& opt = *app->Options();
  helisynth::detail::set_engine_options(opt, helisynth::NewtonEngineSettings{});  // as every NewtonEngine
  if (app->Initialize(std::string()) != Ipopt::Solve_Succeeded) return 1;
  Ipopt::SmartPtr<Quadratic> nlp = new Quadratic(dimension);
  const Ipopt::SmartPtr<Ipopt::TNLP> tnlp(GetRawPtr(nlp));
  int iterations = 0;
  opt.SetNumericValue("tol", 1e-10);
  opt.SetNumericValue("dual_inf_tol", 1e-10);
  opt.SetIntegerValue("acceptable_iter", 0);  // no early 'acceptable' stop
  for (int k = 0; k < calls; ++k) {
    const int these = total / calls + (k < total % calls ? 1 : 0);
    nlp->set_hessian_scale(these == 1 ? 1.0 : 2.0);
    opt.SetIntegerValue("max_iter", these);
    nlp->shift(1.0 / (k + 1));
    const Ipopt::ApplicationReturnStatus status = k == 0 ? app->OptimizeTNLP(tnlp) : app->ReOptimizeTNLP(tnlp);
    if (status != Ipopt::Solve_Succeeded && status != Ipopt::Maximum_Iterations_Exceeded) return 1;
    iterations += app->Statistics()->IterationCount();
  }
  std::printf("%d\n", iterations);
  return 0;
}
