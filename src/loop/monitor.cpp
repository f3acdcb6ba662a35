// Per-point checks of a closed-loop run and the summary's maxima.
#include "loop/monitor.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "formats/format.hpp"

namespace helisynth::loop {
namespace {

const char* const kE1Channel[4] = {"h", "phi", "theta", "psi"};
const char* const kE2Channel[4] = {"v", "p", "q", "r"};
const char* const kRate[3] = {"p", "q", "r"};
const char* const kAttitude[2] = {"phi", "theta"};
const char* const kTorque[3] = {"tau_x", "tau_y", "tau_z"};
// The edge of the plant's domain, cos(phi) cos(theta) > 0: the thrust needed there is 1e6
// times the hover thrust.
constexpr double kMinTilt = 1e-6;

std::string fmt(double v) { return detail::num6(v); }
// A value and the bound it crossed: 6 significant digits, more only where the two would print alike.
std::string crossed(double value, double bound) {
  const auto [v, b] = detail::distinct(value, bound);
  return v + " > " + b;
}

// airframe.limits: the commanded thrust Tm in [min, max], |tau_i| <= torque_i. Under either law
// a violation ends the run: what the actuators cannot deliver, the plant did not receive.
std::optional<Failure> actuator_failure(double t, const Eval& ev, const ActuatorLimits& limits) {
  if (ev.Tm > limits.thrust_max) {
    return Failure{t, "thrust", FailureKind::Actuator,
                   "Tm = " + crossed(ev.Tm, limits.thrust_max) + " N (airframe.limits.thrust max)"};
  }
  if (ev.Tm < limits.thrust_min) {
    const auto [v, b] = detail::distinct(ev.Tm, limits.thrust_min);
    return Failure{t, "thrust", FailureKind::Actuator, "Tm = " + v + " < " + b + " N (airframe.limits.thrust min)"};
  }
  for (int i = 0; i < 3; ++i) {
    const double tau = std::abs(ev.u(1 + i));
    if (tau > limits.torque(i)) {
      return Failure{t, kTorque[i], FailureKind::Actuator,
                     std::string("|") + kTorque[i] + "| = " + crossed(tau, limits.torque(i)) +
                         " N m (airframe.limits.torque)"};
    }
  }
  return std::nullopt;
}

}  // namespace

// Order: the plant state, the plant's domain, e1 (which needs only x1 and xd, so an e1 on its
// bound is named as such rather than as the infinite Theta1 it causes), the observer state,
// the certified box, what the controller made of it, e2, the actuator limits.
std::optional<Failure> Monitor::inspect(double t, const LoopState& s, const Eval& ev,
                                        bool initial) const {
  const bool blf = loop_.law() == Law::Blf;
  const bool violations_are_news = blf || !first_violation_;
  const ClosedLoopSpec& spec = loop_.spec();
  const Vec4& kb1 = spec.controller.kb1;
  const Vec4& kb2 = spec.controller.kb2;
  if (!s.head<8>().allFinite()) return Failure{t, "", FailureKind::NonFinite, "non-finite plant state"};
  const double phi = s(1), theta = s(2);
  if (!(std::abs(theta) < kHalfPi)) {
    return Failure{t, "theta", FailureKind::Plant,
                   "|theta| = " + fmt(std::abs(theta)) + " >= pi/2 (H(Omega) undefined)"};
  }
  const double tilt = ev.tilt;  // cos(phi) cos(theta), computed once by the evaluation
  if (!(tilt > kMinTilt)) {
    // Tm = (u1 + m g) / (cos(phi) cos(theta)): as the tilt factor goes to 0 the solution runs
    // into a singularity that an error-controlled integrator approaches but never crosses.
    return Failure{t, std::abs(theta) >= std::abs(phi) ? "theta" : "phi", FailureKind::Plant,
                   "cos(phi) cos(theta) = " + fmt(tilt) + (tilt > 0.0 ? " <= 1e-6" : " <= 0") +
                       ": at the edge of the plant's domain (thrust cannot act upward)"};
  }
  const char* const a1 = initial ? " (Assumption 1)" : "";
  const FailureKind bound_kind = initial ? FailureKind::Assumption : FailureKind::Constraint;
  if (violations_are_news) {
    for (int i = 0; i < 4; ++i) {
      if (!(std::abs(ev.e1(i)) < kb1(i))) {
        return Failure{t, kE1Channel[i], bound_kind,
                       "|e1| = " + fmt(std::abs(ev.e1(i))) + " >= kb1 = " + fmt(kb1(i)) + a1};
      }
    }
  }
  if (!s.tail<8>().allFinite()) return Failure{t, "", FailureKind::NonFinite, "non-finite observer state"};
  if (spec.rate_box) {
    const Vec3& box = *spec.rate_box;
    for (int i = 0; i < 3; ++i) {
      const double w = std::abs(s(5 + i)), what = std::abs(s(13 + i));
      if (w > box(i) || what > box(i)) {
        const bool plant = w > box(i);
        return Failure{t, kRate[i], FailureKind::Domain,
                       std::string("left the certified domain: |") + kRate[i] + (plant ? "" : "hat") +
                           "| = " + crossed(plant ? w : what, box(i))};
      }
    }
  }
  if (spec.attitude_box) {
    // The sound form bounds |H(Omega) - I| over this box (MODEL.md 4b); the observer uses the
    // measured x1, so the plant's phi, theta are what must stay in it.
    for (int i = 0; i < 2; ++i) {
      const double a = std::abs(s(1 + i)), box = (*spec.attitude_box)(i);
      if (a > box) {
        return Failure{t, kAttitude[i], FailureKind::Domain,
                       std::string("left the certified domain: |") + kAttitude[i] + "| = " + crossed(a, box)};
      }
    }
  }
  if (!ev.e2.allFinite() || !ev.u.allFinite() || !std::isfinite(ev.Tm)) {
    return Failure{t, "", FailureKind::NonFinite, "non-finite controller output"};
  }
  if (violations_are_news) {
    for (int i = 0; i < 4; ++i) {
      if (!(std::abs(ev.e2(i)) < kb2(i))) {
        // Assumption 1 covers e2(0) only where the barrier Theta3 needs it, i.e. under blf.
        return Failure{t, kE2Channel[i], blf ? bound_kind : FailureKind::Constraint,
                       "|e2| = " + fmt(std::abs(ev.e2(i))) + " >= kb2 = " + fmt(kb2(i)) +
                           (blf ? a1 : "")};
      }
    }
  }
  if (spec.limits) return actuator_failure(t, ev, *spec.limits);
  return std::nullopt;
}

bool Monitor::check(double t, const LoopState& s, const Eval& ev, bool initial) {
  return check(t, s, ev, inspect(t, s, ev, initial));
}

bool Monitor::check(double t, const LoopState& s, const Eval& ev, const std::optional<Failure>& issue) {
  record(t, s, ev);
  if (!issue) return true;
  const bool bound = issue->kind == FailureKind::Constraint || issue->kind == FailureKind::Assumption;
  if (bound && loop_.law() == Law::Quadratic) {
    // Under the quadratic law the bounds are measured, not enforced: the run goes on.
    first_violation_ = issue;
    return true;
  }
  stop_ = issue;
  return false;
}

void Monitor::give_up(double t, const std::string& reason) {
  stop_ = Failure{t, "", FailureKind::Integration, reason};
}

// The ratios from the peaks of their numerators (actuators: thrust |Tm - c| / h with c, h the
// centre and half-width of [min, max], torque |tau_i| / limit): division by a positive bound is monotone, so
// max_t(a) / b is max_t(a / b) to the bit, at one division per run instead of one per point.
void Monitor::finish() {
  summary_.failure = stop_ ? stop_ : first_violation_;
  summary_.constraints_held = !summary_.failure;
  const ClosedLoopSpec& spec = loop_.spec();
  summary_.max_e1_ratio = peak_e1_.cwiseQuotient(spec.controller.kb1);
  summary_.max_e2_ratio = peak_e2_.cwiseQuotient(spec.controller.kb2);
  if (spec.rate_box) summary_.max_rate_ratio = peak_rate_.cwiseQuotient(*spec.rate_box);
  if (peak_attitude_) summary_.max_attitude_ratio = peak_attitude_->cwiseQuotient(*spec.attitude_box);
  if (actuator_seen_) {
    const double half = 0.5 * (spec.limits->thrust_max - spec.limits->thrust_min);
    ActuatorRatio& peak = summary_.max_actuator_ratio ? *summary_.max_actuator_ratio
                                                      : summary_.max_actuator_ratio.emplace();
    peak.thrust = peak_thrust_ / half;
    peak.torque = peak_torque_.cwiseQuotient(spec.limits->torque);
  }
}

void Monitor::record(double t, const LoopState& s, const Eval& ev) {
  const ClosedLoopSpec& spec = loop_.spec();
  summary_.t_end = t;
  if (ev.e1.allFinite()) {
    summary_.final_abs_e1 = ev.e1.cwiseAbs();
    peak_e1_ = peak_e1_.cwiseMax(summary_.final_abs_e1);
  }
  if (!s.allFinite()) return;
  const Vec4 x1til = s.segment<4>(0) - s.segment<4>(8);
  const Vec4 x2til = s.segment<4>(4) - s.segment<4>(12);
  summary_.final_abs_x2til = x2til.cwiseAbs();
  if (ev.e2.allFinite()) peak_e2_ = peak_e2_.cwiseMax(ev.e2.cwiseAbs());
  if (ev.u.allFinite()) summary_.max_abs_u = summary_.max_abs_u.cwiseMax(ev.u.cwiseAbs());
  if (spec.limits && ev.u.allFinite() && std::isfinite(ev.Tm)) {
    const double centre = 0.5 * (spec.limits->thrust_min + spec.limits->thrust_max);
    peak_thrust_ = std::max(peak_thrust_, std::abs(ev.Tm - centre));
    peak_torque_ = peak_torque_.cwiseMax(ev.u.tail<3>().cwiseAbs());
    actuator_seen_ = true;
  }
  if (spec.rate_box) {
    peak_rate_ = peak_rate_.cwiseMax(s.segment<3>(5).cwiseAbs().cwiseMax(s.segment<3>(13).cwiseAbs()));
  }
  if (spec.attitude_box) {
    const Eigen::Vector2d a = s.segment<2>(1).cwiseAbs();
    peak_attitude_ = peak_attitude_ ? peak_attitude_->cwiseMax(a) : a;
  }
  // The LMI assumes |F|^2 <= M1 |x1til|^2 + M2 |x2til|^2 with F = f2(x2) - f2(x2hat); a ratio
  // above 1 means the bound the certificate was proven under did not hold along this run.
  const double bound = spec.M1 * x1til.squaredNorm() + spec.M2 * x2til.squaredNorm();
  if (bound > 0.0) {
    double f2x[4];
    f2(spec.airframe.inertia, s.data() + 4, f2x);
    Vec4 F;
    store4(F, f2x);
    F -= ev.f2hat;  // ev is at s
    summary_.max_lipschitz_ratio = std::max(summary_.max_lipschitz_ratio, F.squaredNorm() / bound);
  }
}

}  // namespace helisynth::loop
