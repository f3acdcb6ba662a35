// simulate(): resolves the closed loop of a problem and runs it with the chosen integrator.
#include <cmath>
#include <string>

#include "formats/format.hpp"
#include "helisynth/error.hpp"
#include "helisynth/json.hpp"
#include "loop/integrator.hpp"

namespace helisynth {
namespace {

using loop::Vec4;

std::string fmt(double v) { return detail::num6(v); }

void require_matrix(const Eigen::MatrixXd& M, const std::string& path) {
  if (M.rows() != 4 || M.cols() != 4) {
    throw InputError(path, "must be 4x4, got " + std::to_string(M.rows()) + "x" +
                               std::to_string(M.cols()));
  }
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 4; ++j) {
      if (!std::isfinite(M(i, j))) {
        throw InputError(path + "/" + std::to_string(i) + "/" + std::to_string(j),
                         "must be finite");
      }
    }
  }
}

void require_positive(double v, const std::string& path) {
  if (!(std::isfinite(v) && v > 0.0)) {
    throw InputError(path, "must be a finite number > 0, got " + fmt(v));
  }
}

void require_limits(const ActuatorLimits& limits) {
  if (!(std::isfinite(limits.thrust_min) && std::isfinite(limits.thrust_max) &&
        limits.thrust_min < limits.thrust_max)) {
    throw InputError("/airframe/limits/thrust", "must be finite with min < max, got [" +
                                                    fmt(limits.thrust_min) + ", " + fmt(limits.thrust_max) + "]");
  }
  for (int i = 0; i < 3; ++i) require_positive(limits.torque(i), "/airframe/limits/torque/" + std::to_string(i));
}

void require_tolerance(double v, const char* name) {
  if (!(std::isfinite(v) && v > 0.0 && v < 1.0)) {
    throw InputError("", std::string("--") + name + " must be a number in (0, 1), got " + fmt(v));
  }
}

}  // namespace

const char* to_string(FailureKind kind) { return enum_name(kind); }
const char* to_string(Integrator integrator) { return enum_name(integrator); }

namespace loop {

namespace {

// Entry i of r from the sine and cosine of channel c's argument.
void fill_channel(const ReferenceChannel& c, int i, double s, double co, ReferenceSample& r) {
  r.xd(i) = c.offset + c.amplitude * s;
  r.xd_dot(i) = c.amplitude * c.frequency * co;
  r.xd_ddot(i) = -c.amplitude * c.frequency * c.frequency * s;
}

}  // namespace

void reference_channel(const ReferenceChannel& c, double t, int i, ReferenceSample& r, Arithmetic arithmetic) {
  const double arg = c.frequency * t + c.phase;
  double s, co;
  sin_cos(arg, s, co, arithmetic);
  fill_channel(c, i, s, co, r);
}

Reference::Reference(const Scenario& scenario, Arithmetic arithmetic)
    : scenario_(scenario), arithmetic_(arithmetic), constant_(reference_at(scenario, 0.0, arithmetic)) {
  for (int i = 0; i < 4; ++i) {
    if (scenario.reference[static_cast<std::size_t>(i)].frequency != 0.0) varying_[varying_count_++] = i;
  }
}

// The varying channels' sines two at a time (sin_cos2 gives sin_cos's bits, so the values are
// reference_at's).
void Reference::at(double t, ReferenceSample& r) const {
  r = constant_;
  int k = 0;
  for (; k + 1 < varying_count_; k += 2) {
    const ReferenceChannel& a = scenario_.reference[static_cast<std::size_t>(varying_[k])];
    const ReferenceChannel& b = scenario_.reference[static_cast<std::size_t>(varying_[k + 1])];
    double s[2], co[2];
    sin_cos2(a.frequency * t + a.phase, b.frequency * t + b.phase, s, co, arithmetic_);
    fill_channel(a, varying_[k], s[0], co[0], r);
    fill_channel(b, varying_[k + 1], s[1], co[1], r);
  }
  for (; k < varying_count_; ++k) {
    reference_channel(scenario_.reference[static_cast<std::size_t>(varying_[k])], t, varying_[k], r, arithmetic_);
  }
}

}  // namespace loop

ReferenceSample reference_at(const Scenario& scenario, double t, Arithmetic arithmetic) {
  ReferenceSample r;
  for (int i = 0; i < 4; ++i) {
    loop::reference_channel(scenario.reference[static_cast<std::size_t>(i)], t, i, r, arithmetic);
  }
  return r;
}

ClosedLoopSpec make_closed_loop_spec(const Problem& problem, const Eigen::MatrixXd& L1,
                                     const Eigen::MatrixXd& L2, double eps1, double eps2) {
  if (!problem.controller) throw InputError("/controller", "missing: the closed loop needs it");
  if (!problem.scenario) throw InputError("/scenario", "missing: the closed loop needs it");
  if (problem.lmi.channels != 4) {
    throw InputError("/lmi/channels", "the helicopter closed loop has 4 channels, got " +
                                          std::to_string(problem.lmi.channels));
  }
  require_matrix(L1, "/gains/L1");
  require_matrix(L2, "/gains/L2");
  require_positive(eps1, "/lmi/epsilon/0");
  require_positive(eps2, "/lmi/epsilon/1");
  require_positive(problem.airframe.mass, "/airframe/mass");
  if (!std::isfinite(problem.airframe.gravity)) {
    throw InputError("/airframe/gravity", "must be finite");
  }
  for (int i = 0; i < 3; ++i) {
    require_positive(problem.airframe.inertia(i), "/airframe/inertia/" + std::to_string(i));
  }
  const ControllerParams& c = *problem.controller;
  require_positive(c.k1, "/controller/k1");
  require_positive(c.k2, "/controller/k2");
  for (int i = 0; i < 4; ++i) {
    require_positive(c.kb1(i), "/controller/kb1/" + std::to_string(i));
    require_positive(c.kb2(i), "/controller/kb2/" + std::to_string(i));
  }
  const Scenario& sc = *problem.scenario;
  require_positive(sc.step, "/scenario/step");
  if (!(std::isfinite(sc.horizon) && sc.horizon >= 0.0)) {
    throw InputError("/scenario/horizon", "must be a finite number >= 0, got " + fmt(sc.horizon));
  }
  if (!sc.initial_state.allFinite()) {
    throw InputError("/scenario/initial_state", "must be finite");
  }

  ClosedLoopSpec spec;
  spec.airframe = problem.airframe;
  spec.plant = problem.airframe;
  if (sc.plant) {  // checked by simulate()
    spec.plant.mass = sc.plant->mass;
    spec.plant.inertia = sc.plant->inertia;
  }
  spec.disturbance = sc.disturbance;
  spec.limits = problem.airframe.limits;
  spec.controller = c;
  spec.scenario = sc;
  spec.L1 = L1;
  spec.L2 = L2;
  spec.eps1 = eps1;
  spec.eps2 = eps2;
  spec.M1 = problem.lmi.M1;
  spec.M2 = problem.lmi.M2;
  spec.rate_box = problem.lmi.rate_box;
  spec.attitude_box = problem.lmi.attitude_box;
  return spec;
}

bool off_nominal(const ClosedLoopSpec& spec) {
  const Airframe& plant = loop::simulated_plant(spec);
  return plant.mass != spec.airframe.mass || plant.inertia != spec.airframe.inertia ||
         plant.gravity != spec.airframe.gravity || spec.disturbance.force != 0.0 ||
         !spec.disturbance.torque.isZero(0.0);
}

bool off_nominal(const Problem& problem) {
  if (!problem.scenario) return false;
  const Scenario& sc = *problem.scenario;
  const bool other_plant = sc.plant && (sc.plant->mass != problem.airframe.mass ||
                                        sc.plant->inertia != problem.airframe.inertia);
  return other_plant || sc.disturbance.force != 0.0 || !sc.disturbance.torque.isZero(0.0);
}

const char* empirical_note() {
  return "off nominal (scenario.plant differs from airframe, or scenario.disturbance is non-zero): "
         "this replay is empirical, outside what the certificate proves";
}

SimulationSummary simulate(const ClosedLoopSpec& spec, const SimulationSettings& settings,
                           const std::function<void(const Sample&)>& on_sample) {
  if (!(std::isfinite(spec.scenario.step) && spec.scenario.step > 0.0)) {
    throw InputError("/scenario/step", "must be a finite number > 0");
  }
  require_tolerance(settings.rtol, "rtol");
  require_tolerance(settings.atol, "atol");
  if (!(std::isfinite(settings.step) && settings.step >= 0.0)) {
    throw InputError("", "--step must be a finite number > 0, got " + fmt(settings.step));
  }
  if (settings.max_steps < 1) throw InputError("", "--max-steps must be at least 1");
  const Airframe& plant = loop::simulated_plant(spec);
  require_positive(plant.mass, "/scenario/plant/mass");
  for (int i = 0; i < 3; ++i) require_positive(plant.inertia(i), "/scenario/plant/inertia/" + std::to_string(i));
  if (!(std::isfinite(spec.disturbance.force) && spec.disturbance.torque.allFinite())) {
    throw InputError("/scenario/disturbance", "must be finite");
  }
  if (spec.limits) require_limits(*spec.limits);
  SimulationSummary summary;
  summary.empirical = off_nominal(spec);
  if (spec.limits) summary.max_actuator_ratio = ActuatorRatio{};
  const loop::ClosedLoop cl(spec, settings.law, settings.arithmetic);
  loop::Monitor monitor(cl, summary);
  loop::SampleSink sink;
  if (on_sample) {
    sink = [&on_sample](double t, const loop::LoopState& s, const loop::Eval& ev) {
      Sample smp;
      smp.t = t;
      smp.x1 = s.segment<4>(0);
      smp.x2 = s.segment<4>(4);
      smp.x1hat = s.segment<4>(8);
      smp.x2hat = s.segment<4>(12);
      smp.xd = ev.ref.xd;
      smp.e1 = ev.e1;
      smp.e2 = ev.e2;
      smp.u = ev.u;
      smp.Tm = ev.Tm;
      on_sample(smp);
    };
  }
  if (settings.integrator == Integrator::Rk4) {
    loop::run_rk4(cl, settings, monitor, summary, sink);
  } else {
    loop::run_dopri5(cl, settings, monitor, summary, sink);
  }
  monitor.finish();
  return summary;
}

}  // namespace helisynth
