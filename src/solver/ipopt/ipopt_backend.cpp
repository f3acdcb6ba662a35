// The Newton engine: Ipopt minimising one centring objective (unconstrained, exact
// Hessian). Only the files of this folder include Ipopt.
#include <IpIpoptApplication.hpp>
#include <IpSolveStatistics.hpp>
#include <IpoptConfig.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <atomic>
#include <cstring>
#include <ctime>
#include <string>

#include "solver/barrier.hpp"
#include "solver/ipopt/engine_options.hpp"
#include "solver/ipopt/ipopt_clock.hpp"
#include "solver/ipopt/unconstrained_nlp.hpp"
#include "solver/newton_engine.hpp"

namespace helisynth::detail {
namespace {

// Ipopt 3.11 times every task of every iteration with getrusage(2) (its CpuTime() and
// SysTime(), about 90 calls per Newton iteration), and has no option to turn that off (3.14's
// `timing_statistics` came for this reason). A getrusage is a system call, ~1.4 us on the
// virtual machines we measure on: half the time of a small solve (docs/PERFORMANCE.md).
// While a thread is inside an Ipopt call (IpoptClockScope), its getrusage(RUSAGE_SELF) is
// answered from the vDSO's CLOCK_MONOTONIC instead: ru_utime = elapsed seconds, every other
// field 0. Ipopt reads those values only for its timing statistics and its max_cpu_time test
// (default 1e6 s, never set by helisynth), so no iterate or verdict depends on them; every
// other caller, and every thread outside an Ipopt call, gets the real system call.
thread_local bool t_inside_ipopt = false;
std::atomic<long long> g_clock_reads{0};
std::atomic<bool> g_cheap_clock{true};

class IpoptClockScope {
 public:
  IpoptClockScope() { t_inside_ipopt = g_cheap_clock.load(std::memory_order_relaxed); }
  ~IpoptClockScope() { t_inside_ipopt = false; }
  IpoptClockScope(const IpoptClockScope&) = delete;
  IpoptClockScope& operator=(const IpoptClockScope&) = delete;
};

// Unconstrained NLP  min_z phi(z)  for one barrier weight. phi is +inf outside the domain
// {S_k(z) > 0}; Ipopt is told so through an evaluation error, which makes its line search
// cut the step back. The start point z0 is strictly inside. With no constraints and no
// bounds Ipopt's own barrier is inactive and each iteration is a (line-searched,
// inertia-checked) Newton step on phi.
class CentringNlp : public UnconstrainedNlp {
 public:
  explicit CentringNlp(int dimension) : UnconstrainedNlp(dimension) {}

  /// The objective and start point of the next (Re)OptimizeTNLP call.
  void reset(BarrierFunction& f, const Eigen::VectorXd& z0) {
    f_ = &f;
    set_point(z0);
    valid_ = false;
  }

  bool eval_f(Ipopt::Index, const Ipopt::Number* x, bool new_x, Ipopt::Number& obj) override {
    if (!refresh(x, new_x)) return false;
    obj = f_->value();
    return true;
  }

  bool eval_grad_f(Ipopt::Index n, const Ipopt::Number* x, bool new_x, Ipopt::Number* grad) override {
    if (!refresh(x, new_x)) return false;
    const Eigen::VectorXd& g = f_->gradient();
    for (Ipopt::Index i = 0; i < n; ++i) grad[i] = g[i];
    return true;
  }

 private:
  bool hessian_lower(const Ipopt::Number* x, bool new_x, Ipopt::Number obj_factor, Ipopt::Number* values) override {
    if (!refresh(x, new_x)) return false;
    const Eigen::MatrixXd& H = f_->hessian();  // symmetric, both triangles stored
    Ipopt::Index k = 0;
    for (Ipopt::Index i = 0; i < dimension(); ++i) {  // row i of the lower triangle = column i's head
      const double* column = H.col(i).data();
      for (Ipopt::Index j = 0; j <= i; ++j, ++k) values[k] = obj_factor * column[j];
    }
    return true;
  }

  // Ipopt's new_x says whether x changed since the last call; an evaluation error leaves
  // the function object without a valid point, so track validity ourselves.
  bool refresh(const Ipopt::Number* x, bool new_x) {
    if (new_x || !valid_) valid_ = f_->evaluate(x);
    return valid_;
  }

  BarrierFunction* f_ = nullptr;
  bool valid_ = false;
};

}  // namespace

std::string newton_engine_name(const NewtonEngineSettings& settings) {
  return std::string("Ipopt ") + IPOPT_VERSION + (settings.linear_solver == LinearSolver::Dense ? ", dense LDL^T" : ", MUMPS");
}

struct NewtonEngine::Backend {
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app;
  bool ready = false;
  // The NLP of the last call: ReOptimizeTNLP reuses Ipopt's algorithm objects, MUMPS instance
  // and symbolic analysis for the same TNLP object, which centring steps of one path share
  // (same dimension and dense Hessian structure); options are re-read on every call.
  Ipopt::SmartPtr<CentringNlp> nlp;
};

NewtonEngine::NewtonEngine(const NewtonEngineSettings& settings) : backend_(std::make_unique<Backend>()) {
  // Initialize() parses options and sets up the journals, which costs more than a centring
  // step of a small LMI: do it once per solve. The per-call tolerances are set in minimise();
  // OptimizeTNLP reads the options anew on every call.
  backend_->app = IpoptApplicationFactory();
  backend_->app->RethrowNonIpoptException(false);
  set_engine_options(*backend_->app->Options(), settings);
  // Initialize() without an argument reads ./ipopt.opt from the current folder, so a stray
  // file there would change the solver (and a verdict) behind the user's back. "" skips it.
  backend_->ready = backend_->app->Initialize(std::string()) == Ipopt::Solve_Succeeded;
}

NewtonEngine::~NewtonEngine() = default;

NewtonOutcome NewtonEngine::minimise(BarrierFunction& f, const Eigen::VectorXd& z0, const NewtonLimits& s) {
  NewtonOutcome out;
  out.z = z0;
  if (!backend_->ready) {
    out.stop = NewtonStop::EngineFailure;
    out.message = "Ipopt failed to initialise";
    return out;
  }
  // Ipopt's iteration 0 stops at once when the start is already centred: with no
  // constraints, bounds or scaling its test is |grad phi(z0)|_inf <= tol (and <= dual_inf_tol,
  // set equal below), it returns z0 untouched, and the call costs its whole set-up (~1/3 of a
  // Newton iteration of a small LMI). The same test here gives the same outcome without it.
  if (f.evaluate(z0.data()) && f.gradient().lpNorm<Eigen::Infinity>() <= s.tol) {
    out.stop = NewtonStop::Centred;
    out.message = "centred";
    return out;
  }
  Ipopt::IpoptApplication* app = GetRawPtr(backend_->app);
  auto& opt = *app->Options();
  opt.SetNumericValue("tol", s.tol);
  opt.SetNumericValue("dual_inf_tol", s.tol);
  opt.SetNumericValue("acceptable_tol", s.acceptable_tol);
  opt.SetNumericValue("acceptable_dual_inf_tol", s.acceptable_tol);
  opt.SetIntegerValue("max_iter", s.max_iterations);
  opt.SetIntegerValue("acceptable_iter", s.acceptable_iter);
  Ipopt::SmartPtr<CentringNlp>& nlp = backend_->nlp;
  const bool again = IsValid(nlp) && nlp->dimension() == f.dimension();
  if (!again) nlp = new CentringNlp(f.dimension());
  nlp->reset(f, z0);
  const Ipopt::SmartPtr<Ipopt::TNLP> tnlp(GetRawPtr(nlp));
  Ipopt::ApplicationReturnStatus status;
  {
    IpoptClockScope clock;
    status = again ? app->ReOptimizeTNLP(tnlp) : app->OptimizeTNLP(tnlp);
  }
  out.z = nlp->point();
  Ipopt::SmartPtr<Ipopt::SolveStatistics> stats = app->Statistics();
  if (IsValid(stats)) out.iterations = stats->IterationCount();
  // The one place Ipopt's return codes map to ours. An acceptable point counts as centred:
  // the caller measures the Newton decrement itself before trusting it.
  switch (status) {
    case Ipopt::Solve_Succeeded:
      out.stop = NewtonStop::Centred;
      out.message = "centred";
      break;
    case Ipopt::Solved_To_Acceptable_Level:
      out.stop = NewtonStop::Acceptable;
      out.message = "centred to Ipopt's acceptable level";
      break;
    case Ipopt::Search_Direction_Becomes_Too_Small:
      out.stop = NewtonStop::TinyStep;
      out.message = "Newton step below rounding level";
      break;
    case Ipopt::Maximum_Iterations_Exceeded:
      out.stop = NewtonStop::IterationLimit;
      out.message = "Ipopt iteration limit reached";
      break;
    case Ipopt::Diverging_Iterates:
      out.stop = NewtonStop::Diverging;
      out.message = "iterates diverging (unbounded objective)";
      break;
    case Ipopt::Error_In_Step_Computation:
      out.stop = NewtonStop::StepFailure;
      out.message = "Ipopt could not compute a step";
      break;
    case Ipopt::Restoration_Failed:
      out.stop = NewtonStop::LineSearchFailure;
      out.message = "Ipopt line search failed";
      break;
    case Ipopt::Invalid_Number_Detected:
      out.stop = NewtonStop::NonFinite;
      out.message = "non-finite derivative";
      break;
    default:
      out.stop = NewtonStop::EngineFailure;
      out.message = "Ipopt stopped with status " + std::to_string(static_cast<int>(status));
      break;
  }
  return out;
}

long long ipopt_clock_reads() { return g_clock_reads.load(std::memory_order_relaxed); }

void set_ipopt_cheap_clock(bool enabled) { g_cheap_clock.store(enabled, std::memory_order_relaxed); }

}  // namespace helisynth::detail

// The executable's definition comes first in the dynamic linker's search order, so libipopt's
// calls land here (the linker exports it because libipopt.so references it;
// `IpoptClock.SolveReadsTheCheapClockAndIteratesDoNotDependOnIt` fails if a build ever stops
// doing so).
extern "C" int getrusage(__rusage_who_t who, struct rusage* usage) noexcept {
  if (!helisynth::detail::t_inside_ipopt || who != RUSAGE_SELF || usage == nullptr)
    return static_cast<int>(syscall(SYS_getrusage, who, usage));
  timespec now{};
  clock_gettime(CLOCK_MONOTONIC, &now);
  std::memset(usage, 0, sizeof *usage);
  usage->ru_utime.tv_sec = now.tv_sec;
  usage->ru_utime.tv_usec = static_cast<suseconds_t>(now.tv_nsec / 1000);
  helisynth::detail::g_clock_reads.fetch_add(1, std::memory_order_relaxed);
  return 0;
}
