#pragma once
// Internal: observer (6) and the output-feedback controller (12), (20) of MODEL.md sections 3
// and 5, as one 16-state ODE right-hand side (plant x, x1hat, x2hat).
#include "helisynth/closed_loop.hpp"
#include "loop/f1_products.hpp"
#include "loop/plant.hpp"

namespace helisynth::loop {

using LoopState = Eigen::Matrix<double, 16, 1>;  // plant x (8), x1hat (4), x2hat (4)

/// The airframe the plant integrates: spec.plant, or spec.airframe where spec.plant was left
/// default-constructed (a spec built by hand rather than by make_closed_loop_spec).
inline const Airframe& simulated_plant(const ClosedLoopSpec& spec) {
  const bool unset = spec.plant.mass == 0.0 && spec.plant.inertia.isZero(0.0);
  return unset ? spec.airframe : spec.plant;
}

/// The virtual control (12) and its derivatives by hand (the hot path), with the
/// barrier term the controller (20) reuses, f1^T Theta1 e1.
struct HandControl {
  double alpha[4];
  BlockDiagonal dalpha_dx1;
  double dalpha_dt[4];
  double f1t_theta1_e1[4];
  VirtualControl virtual_control() const;
};
void virtual_control_hand(const Vec4& kb1, double k1, double eps1, Law law, const double* x1,
                          const ReferenceSample& ref, const Trig& tr, HandControl& out);
/// The same by forward-mode AutoDiff: the independent route the hand derivation is tested on.
VirtualControl virtual_control_ad(const Vec4& kb1, double k1, double eps1, Law law,
                                  const Vec4& x1, const ReferenceSample& ref);

/// One channel of reference_at: xd_i, xd_i', xd_i'' at time t into entry i of `r`.
void reference_channel(const ReferenceChannel& c, double t, int i, ReferenceSample& r, Arithmetic arithmetic);

/// reference_at(scenario, t), with the channels of frequency 0 evaluated once: their argument
/// 0 t + phase is the same double for every t >= 0, so their values are those at t = 0 bit for bit.
class Reference {
 public:
  Reference(const Scenario& scenario, Arithmetic arithmetic);
  void at(double t, ReferenceSample& r) const;

 private:
  const Scenario& scenario_;
  Arithmetic arithmetic_;
  ReferenceSample constant_;
  int varying_[4] = {0, 0, 0, 0};  // the channels of non-zero frequency, in order
  int varying_count_ = 0;
};

/// One evaluation of the closed loop at (t, s): what the controller computes and the time
/// derivative of the 16-state ODE.
struct Eval {
  ReferenceSample ref;
  Vec4 e1, e2;
  Vec4 u;  // (u1, tau_x, tau_y, tau_z)
  double Tm = 0.0;
  double tilt = 1.0;  // cos(phi) cos(theta) of the measured x1, for the monitor's domain check
  Vec4 f2hat;         // f2(x2hat), which the monitor's Lipschitz ratio reads
  LoopState dsdt;
};

/// The right-hand side and nothing else: the controller sees y = x1 and the observer state
/// only; the plant part of s (x2) is read solely to integrate the plant.
class ClosedLoop {
 public:
  ClosedLoop(const ClosedLoopSpec& spec, Law law, Arithmetic arithmetic = Arithmetic::Portable);

  void alpha(const double* x1, const ReferenceSample& ref, const Trig& tr, HandControl& out) const;
  void eval(double t, const LoopState& s, Eval& ev) const {
    eval(reference_at(spec_.scenario, t, arithmetic_), s, ev);
  }
  /// Without `derivative` ev.dsdt is left as it was: a check or a sample needs the controller's
  /// output, not the ODE's right-hand side.
  void eval(const ReferenceSample& ref, const LoopState& s, Eval& ev, bool derivative = true) const;

  /// The start of the run: plant x(0) and the observer start of the scenario.
  LoopState initial_state() const;

  Law law() const { return law_; }
  Arithmetic arithmetic() const { return arithmetic_; }
  const ClosedLoopSpec& spec() const { return spec_; }

 private:
  const ClosedLoopSpec& spec_;
  const Airframe& plant_;  // simulated_plant(spec_)
  Law law_;
  Arithmetic arithmetic_;
  Vec4 kb2sq_;
};

}  // namespace helisynth::loop
