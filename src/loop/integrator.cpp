// Integrators of the closed loop on Boost.Odeint: runge_kutta_dopri5 under a controlled stepper
// with dense output (the default), and runge_kutta4 at a fixed step with a step-doubling error
// estimate. Constraint and domain checks run on every accepted step and on every sample of the
// dense output; a failure is located on the dense output by bisection, so the reported time
// does not depend on where the steps or samples fell.
#include "loop/integrator.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>

#include <boost/numeric/odeint.hpp>
#include <boost/numeric/odeint/external/eigen/eigen.hpp>

#include "formats/format.hpp"
#include "loop/portable_math.hpp"

namespace helisynth::loop {
namespace {

namespace odeint = boost::numeric::odeint;

constexpr double kInf = std::numeric_limits<double>::infinity();

std::string fmt(double v) { return detail::num6(v); }

// Largest |err_i| / (atol + rtol max(|y0_i|, |y1_i|)); a non-finite error (a stage left the
// domain of the right-hand side) counts as infinitely large, so the step is rejected.
double scaled_error(const LoopState& err, const LoopState& y0, const LoopState& y1, double rtol,
                    double atol) {
  const LoopState scale = (y0.cwiseAbs().cwiseMax(y1.cwiseAbs()) * rtol).array() + atol;
  const double e = err.cwiseAbs().cwiseQuotient(scale).maxCoeff();
  return std::isfinite(e) ? e : kInf;
}

// Odeint's error checker with the bookkeeping the summary reports: rejected steps and the
// largest accepted error estimate. Odeint treats a NaN error as acceptable (its test is
// `err > 1`), which this checker closes by reporting non-finite errors as infinite.
struct ErrorRecord {
  long rejected = 0;
  double max_accepted = 0.0;
};

class RecordingErrorChecker {
 public:
  using value_type = double;
  using algebra_type = odeint::vector_space_algebra;
  using operations_type = odeint::default_operations;

  RecordingErrorChecker(double rtol, double atol, ErrorRecord* record)
      : rtol_(rtol), atol_(atol), record_(record) {}

  template <class State, class Deriv, class Err, class Time>
  double error(algebra_type&, const State& x_old, const Deriv&, Err& x_err, Time) const {
    const double e = scaled_error(x_err, x_old, x_old, rtol_, atol_);
    if (e > 1.0) {
      ++record_->rejected;
    } else {
      record_->max_accepted = std::max(record_->max_accepted, e);
    }
    return e;
  }

 private:
  double rtol_, atol_;
  ErrorRecord* record_;
};

// Odeint's default_step_adjuster (Boost 1.74) with its two pow calls, err^(-1/(order - 1)) and
// err^(-1/order), taken in the replay's arithmetic: inverse_root (loop/portable_math.hpp) or
// std::pow as Odeint calls it. No largest step (Odeint's max_dt = 0).
class StepAdjuster {
 public:
  using time_type = double;
  using value_type = double;

  explicit StepAdjuster(Arithmetic arithmetic = Arithmetic::Portable) : portable_(arithmetic == Arithmetic::Portable) {}

  double decrease_step(double dt, double error, int error_order) const {
    return dt * std::max(0.9 * root(error, error_order - 1), 0.2);
  }
  double increase_step(double dt, double error, int stepper_order) const {
    if (error < 0.5) {
      // 5^-order: Odeint's pow(5, -order), correctly rounded either way.
      double five_power = 1.0;
      for (int i = 0; i < stepper_order; ++i) five_power *= 5.0;
      error = std::max(portable_ ? 1.0 / five_power : std::pow(5.0, -static_cast<double>(stepper_order)), error);
      dt *= 0.9 * root(error, stepper_order);
    }
    return dt;
  }
  bool check_step_size_limit(double) const { return true; }
  double get_max_dt() const { return 0.0; }

 private:
  // error^(-1/k)
  double root(double error, int k) const {
    return portable_ ? inverse_root(error, k) : std::pow(error, -1.0 / k);
  }
  bool portable_;
};

// The system as Odeint sees it. It keeps two evaluations: the last one Odeint asked for (at
// the end of an accepted dopri5 step that is the FSAL stage, evaluated at exactly the point the
// step-end check needs) and the last one the checks asked for (samples, bisection), so that
// checking the samples inside a step does not evict the step end. The reference xd(t) is kept
// for the last time asked: dopri5's last two stages share their time.
class System {
 public:
  explicit System(const ClosedLoop& loop) : loop_(loop), reference_(loop.spec().scenario, loop.arithmetic()) {}
  void operator()(const LoopState& s, LoopState& dsdt, double t) {
    evaluate(t, s, stage_, true);
    dsdt = stage_.ev.dsdt;
  }
  /// The evaluation at (t, s) for the checks and samples: without its dsdt (which they do not
  /// read) unless it is Odeint's own.
  const Eval& at(double t, const LoopState& s) {
    if (stage_.holds(t, s)) return stage_.ev;
    if (!point_.holds(t, s)) evaluate(t, s, point_, false);
    return point_.ev;
  }

  /// The reference at t is already known (a sample's, from SampleReference).
  void know_reference(double t, const ReferenceSample& ref) {
    ref_ = ref;
    ref_t_ = t;
    has_ref_ = true;
  }

 private:
  struct Slot {
    Eval ev;
    double t = 0.0;
    LoopState s;
    bool valid = false;
    bool holds(double t_, const LoopState& s_) const { return valid && t == t_ && s == s_; }
  };
  void evaluate(double t, const LoopState& s, Slot& slot, bool derivative) {
    if (!(has_ref_ && ref_t_ == t)) {
      reference_.at(t, ref_);
      ref_t_ = t;
      has_ref_ = true;
    }
    loop_.eval(ref_, s, slot.ev, derivative);
    slot.t = t;
    slot.s = s;
    slot.valid = true;
  }

  const ClosedLoop& loop_;
  const Reference reference_;
  Slot stage_, point_;
  ReferenceSample ref_;
  double ref_t_ = 0.0;
  bool has_ref_ = false;
};

// Sample times k * step, k = 0, 1, ..., and the horizon itself.
class SampleGrid {
 public:
  SampleGrid(double step, double horizon) : step_(step), horizon_(horizon) {}
  bool done() const { return done_; }
  long index() const { return k_; }
  double next() const {
    const double t = static_cast<double>(k_) * step_;
    return t < horizon_ * (1 - 1e-12) ? t : horizon_;
  }
  void advance() {
    if (next() >= horizon_) done_ = true;
    ++k_;
  }

 private:
  double step_, horizon_;
  long k_ = 0;
  bool done_ = false;
};

// The table of `spec.sample_reference` when it was made for this scenario.
const SampleReference* usable_table(const ClosedLoop& loop) {
  const SampleReference* table = loop.spec().sample_reference.get();
  return table && table->matches(loop.spec().scenario) && table->arithmetic == loop.arithmetic() ? table : nullptr;
}

// Tells `system` the reference at sample time ts when the table has it: ts is the grid's
// next time exactly (not a step end just before it).
void know_sample_reference(System& system, const SampleReference* table, const SampleGrid& grid,
                           double ts) {
  const auto k = static_cast<std::size_t>(grid.index());
  if (table && k < table->at.size() && ts == grid.next()) system.know_reference(ts, table->at[k]);
}

// Checks one point; on a failure, bisects on `state_at` between the last point that passed,
// t_ok, and t, so that the failure is reported where it first happens (to 1e-12 s relative).
template <class StateAt>
bool check_located(Monitor& monitor, System& system, double t_ok, double t, const LoopState& s,
                   const StateAt& state_at) {
  const Eval& ev = system.at(t, s);
  const std::optional<Failure> issue = monitor.inspect(t, s, ev, false);
  if (!issue) return monitor.check(t, s, ev, issue);
  double lo = t_ok, hi = t;
  LoopState x;
  for (int i = 0; i < 60 && hi - lo > 1e-12 * std::max(1.0, hi); ++i) {
    const double mid = 0.5 * (lo + hi);
    state_at(mid, x);
    if (monitor.inspect(mid, x, system.at(mid, x), false)) {
      hi = mid;
    } else {
      lo = mid;
    }
  }
  if (hi == t) return monitor.check(t, s, system.at(t, s), false);
  state_at(hi, x);
  return monitor.check(hi, x, system.at(hi, x), false);
}

void record_settings(const SimulationSettings& settings, double step, SimulationSummary& summary) {
  summary.integration.method = settings.integrator;
  summary.integration.rtol = settings.rtol;
  summary.integration.atol = settings.atol;
  summary.integration.step = step;
  summary.integration.arithmetic = settings.arithmetic;
}

}  // namespace

void run_dopri5(const ClosedLoop& loop, const SimulationSettings& settings, Monitor& monitor,
                SimulationSummary& summary, const SampleSink& on_sample) {
  using Stepper = odeint::runge_kutta_dopri5<LoopState, double, LoopState, double,
                                             odeint::vector_space_algebra>;
  using Controlled = odeint::controlled_runge_kutta<Stepper, RecordingErrorChecker, StepAdjuster>;
  using Dense = odeint::dense_output_runge_kutta<Controlled>;

  record_settings(settings, 0.0, summary);
  const Scenario& sc = loop.spec().scenario;
  const double t_end = sc.horizon;
  System system(loop);
  ErrorRecord errors;
  const LoopState s0 = loop.initial_state();
  SampleGrid grid(sc.step, t_end);
  const SampleReference* table = usable_table(loop);
  know_sample_reference(system, table, grid, 0.0);
  const Eval& ev0 = system.at(0.0, s0);
  const bool ok0 = monitor.check(0.0, s0, ev0, true);
  if (on_sample) on_sample(0.0, s0, ev0);
  ++summary.samples;
  grid.advance();
  if (!ok0 || t_end <= 0.0) return;

// Odeint's steppers are built by value and copy their work buffers before the first step
// fills them; GCC sees the copy of uninitialised (and never read) storage.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
  Dense dense(Controlled(RecordingErrorChecker(settings.rtol, settings.atol, &errors), StepAdjuster(settings.arithmetic)));
#pragma GCC diagnostic pop
  // First trial step (Hairer, Norsett & Wanner I.II.4 in its simplest form): the controller
  // corrects it within a few rejections.
  const LoopState scale0 = (s0.cwiseAbs() * settings.rtol).array() + settings.atol;
  LoopState dsdt0;
  system(s0, dsdt0, 0.0);
  const double f0 = dsdt0.cwiseAbs().cwiseQuotient(scale0).maxCoeff();
  double dt0 = std::isfinite(f0) && f0 > 0 ? std::min(0.01 / f0, t_end) : std::min(1e-6, t_end);
  dense.initialize(s0, 0.0, std::max(dt0, 1e-12));

  double t_ok = 0.0;
  const auto state_at = [&dense](double t, LoopState& x) { dense.calc_state(t, x); };
  // Times within this of the horizon are the horizon (t + (t_end - t) may miss it by an ulp).
  const double t_tol = 1e-12 * std::max(1.0, t_end);
  try {
    while (t_end - dense.current_time() > t_tol) {
      if (summary.integration.steps >= settings.max_steps) {
        monitor.give_up(dense.current_time(),
                        "integration stopped after " + std::to_string(settings.max_steps) +
                            " steps at t = " + fmt(dense.current_time()) +
                            " (the step limit); the run gives no verdict");
        break;
      }
      const double t = dense.current_time();
      if (dense.current_time_step() < 1e-14 * std::max(1.0, t)) {
        monitor.give_up(t, "integration step size underflow (" + fmt(dense.current_time_step()) +
                               ") at t = " + fmt(t) + "; the run gives no verdict");
        break;
      }
      // The last step ends exactly at the horizon: nothing past it is evaluated or checked.
      if (t + dense.current_time_step() > t_end) {
        dense.initialize(LoopState(dense.current_state()), t, t_end - t);
      }
      const std::pair<double, double> interval = dense.do_step(std::ref(system));
      ++summary.integration.steps;
      const double t_new = interval.second;
      bool ok = true;
      while (ok && !grid.done() && grid.next() <= t_new + t_tol) {
        const double ts = std::min(grid.next(), t_new);
        know_sample_reference(system, table, grid, ts);
        LoopState x;
        if (ts == t_new) {
          x = dense.current_state();
        } else {
          dense.calc_state(ts, x);
        }
        ok = check_located(monitor, system, t_ok, ts, x, state_at);
        if (on_sample) on_sample(ts, x, system.at(ts, x));
        ++summary.samples;
        grid.advance();
        if (ok) t_ok = ts;
      }
      if (ok && t_new > t_ok) {
        ok = check_located(monitor, system, t_ok, t_new, dense.current_state(), state_at);
        t_ok = t_new;
      }
      if (!ok) break;
    }
  } catch (const odeint::step_adjustment_error&) {
    monitor.give_up(dense.current_time(), "no acceptable integration step at t = " +
                                              fmt(dense.current_time()) +
                                              " (500 rejections); the run gives no verdict");
  }
  summary.integration.rejected_steps = errors.rejected;
  summary.integration.max_error_estimate = errors.max_accepted;
}

void run_rk4(const ClosedLoop& loop, const SimulationSettings& settings, Monitor& monitor,
             SimulationSummary& summary, const SampleSink& on_sample) {
  using Stepper =
      odeint::runge_kutta4<LoopState, double, LoopState, double, odeint::vector_space_algebra>;
  const Scenario& sc = loop.spec().scenario;
  const double h = settings.step > 0.0 ? settings.step : sc.step;
  record_settings(settings, h, summary);
  const double t_end = sc.horizon;
  const long n = std::max(0L, static_cast<long>(std::ceil(t_end / h - 1e-9)));
  System system(loop);
  Stepper full, half;
  LoopState s = loop.initial_state();
  double t = 0.0;
  const Eval& ev0 = system.at(t, s);
  const bool ok0 = monitor.check(t, s, ev0, true);
  if (on_sample) on_sample(t, s, ev0);
  ++summary.samples;
  if (!ok0) return;
  for (long k = 0; k < n; ++k) {
    if (summary.integration.steps >= settings.max_steps) {
      monitor.give_up(t, "integration stopped after " + std::to_string(settings.max_steps) +
                             " steps (the step limit); the run gives no verdict");
      return;
    }
    const double t_next = (k + 1 == n) ? t_end : static_cast<double>(k + 1) * h;
    const double dt = t_next - t;
    LoopState y_full, y_half;
    full.do_step(std::ref(system), s, t, y_full, dt);
    half.do_step(std::ref(system), s, t, y_half, 0.5 * dt);
    half.do_step(std::ref(system), y_half, t + 0.5 * dt, 0.5 * dt);
    // Richardson: y_full's local error is about (16/15) (y_half - y_full) for a 4th-order method.
    const double estimate =
        scaled_error((16.0 / 15.0) * (y_half - y_full), s, y_full, settings.rtol, settings.atol);
    summary.integration.max_error_estimate = std::max(summary.integration.max_error_estimate, estimate);
    if (!(estimate <= 1.0)) {
      monitor.give_up(t, "integration error estimate " + detail::sci3(estimate) +
                             " exceeds tolerance 1 (in units of atol + rtol |y|, rtol " +
                             fmt(settings.rtol) + ", atol " + fmt(settings.atol) + ") at t = " +
                             fmt(t) + " (rk4 step " + fmt(h) + ", step doubling); use a smaller step");
      return;
    }
    const double t_prev = t;
    const LoopState s_prev = s;
    s = y_full;
    t = t_next;
    ++summary.integration.steps;
    // Between the two points, RK4 has no dense output of its own: the crossing is located on
    // the straight line between them, which is as good as the step the user chose.
    const auto state_at = [&](double tm, LoopState& x) {
      const double w = (tm - t_prev) / (t - t_prev);
      x = (1.0 - w) * s_prev + w * s;
    };
    const bool ok = check_located(monitor, system, t_prev, t, s, state_at);
    if (on_sample) on_sample(t, s, system.at(t, s));
    ++summary.samples;
    if (!ok) return;
  }
}

}  // namespace helisynth::loop

namespace helisynth {

// Bit for bit (memcmp), so that -0 and +0, which give different signs of zero in xd, differ too.
bool SampleReference::matches(const Scenario& scenario) const {
  const auto same = [](double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; };
  for (std::size_t i = 0; i < 4; ++i) {
    const ReferenceChannel &a = reference[i], &b = scenario.reference[i];
    if (!same(a.offset, b.offset) || !same(a.amplitude, b.amplitude) ||
        !same(a.frequency, b.frequency) || !same(a.phase, b.phase)) {
      return false;
    }
  }
  return same(step, scenario.step) && same(horizon, scenario.horizon);
}

std::shared_ptr<const SampleReference> sample_reference(const Scenario& scenario, Arithmetic arithmetic) {
  constexpr double kMaxSamples = 200000;
  if (!(scenario.step > 0.0 && scenario.horizon >= 0.0 && scenario.horizon / scenario.step < kMaxSamples)) {
    return nullptr;
  }
  auto table = std::make_shared<SampleReference>();
  table->reference = scenario.reference;
  table->step = scenario.step;
  table->horizon = scenario.horizon;
  table->arithmetic = arithmetic;
  const loop::Reference reference(scenario, arithmetic);
  for (loop::SampleGrid grid(scenario.step, scenario.horizon); !grid.done(); grid.advance()) {
    reference.at(grid.next(), table->at.emplace_back());
  }
  return table;
}

}  // namespace helisynth
