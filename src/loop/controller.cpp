// Observer (6) and the output-feedback backstepping controller (12), (20) in the [decision]
// form of MODEL.md section 5; the exact derivatives of alpha by hand and by AutoDiff.
#include "loop/controller.hpp"

#include <unsupported/Eigen/AutoDiff>

namespace helisynth {
namespace loop {
namespace {

// Derivative directions of the AutoDiff scalars (the reference route, virtual_control_ad):
// 0..3 are d/dx1_i; 4 is d/dt with x1 frozen (xd moving with xd', xd' with xd''), so one
// pass yields both d alpha/d x1 and the reference part of alphadot.
using Deriv = Eigen::Matrix<double, 5, 1>;
using AD = Eigen::AutoDiffScalar<Deriv>;

AD seeded(double value, int direction) { return AD(value, Deriv::Unit(direction)); }

AD with_time_rate(double value, double rate) {
  Deriv d = Deriv::Zero();
  d(4) = rate;
  return AD(value, d);
}

// A sine/cosine pair of an AutoDiff angle with one transcendental call each.
void sin_cos(const AD& x, AD& s, AD& c) {
  const double sv = std::sin(x.value());
  const double cv = std::cos(x.value());
  s = AD(sv, cv * x.derivatives());
  c = AD(cv, -sv * x.derivatives());
}

// The barrier weight of one channel, w = Theta1_ii e1_i, and dw/de1_i.
struct Weight {
  double w, dw;
};
Weight barrier_weight(Law law, double kb, double e) {
  if (law == Law::Quadratic) return {e, 1.0};
  const double gap = kb * kb - e * e;
  return {e / gap, (kb * kb + e * e) / (gap * gap)};
}

}  // namespace

// Virtual control (12): alpha = f1^-1 (-k1 e1 + xd') - (eps1/2) f1^T Theta1 e1, with
// Theta1 = diag(1/(kb1^2 - e1^2)) (blf) or I (quadratic baseline), and its derivatives by
// hand (the hot path; tests check it against virtual_control_autodiff to 1e-12):
//   d alpha/d x1 = -k1 f1^-1 - (eps1/2) f1^T diag(w')
//                  + [d f1^-1/d x1] r - (eps1/2) [d f1^T/d x1] w,
//   (d alpha/d xd) xd' + (d alpha/d xd') xd'' = f1^-1 (k1 xd' + xd'') + (eps1/2) f1^T (w' .* xd'),
// with r = -k1 e1 + xd', w = Theta1 e1; only phi and theta enter f1.
VirtualControl virtual_control_hand(const Vec4& kb1, double k1, double eps1, Law law,
                                    const Vec4& x1, const ReferenceSample& ref, const Trig& tr) {
  const double c = 0.5 * eps1;
  const Vec4 e1 = x1 - ref.xd;
  const Vec4 r = -k1 * e1 + ref.xd_dot;
  Vec4 w, dw;
  for (int i = 0; i < 4; ++i) {
    const Weight b = barrier_weight(law, kb1(i), e1(i));
    w(i) = b.w;
    dw(i) = b.dw;
  }
  const double sp = tr.sphi, cp = tr.cphi, st = tr.stheta, ct = tr.ctheta;
  const double tt = st / ct, sec = 1.0 / ct;
  const Mat4& F = tr.F;
  const Mat4 Finv = f1_inverse_of(sp, cp, st, ct);

  // Partial derivatives of the H and H^-1 blocks (rows: phi, theta, psi; cols: p, q, r).
  Eigen::Matrix3d dH_dphi, dH_dtheta, dHinv_dphi, dHinv_dtheta;
  dH_dphi << 0, cp * tt, -sp * tt,  //
      0, -sp, -cp,                  //
      0, cp * sec, -sp * sec;
  dH_dtheta << 0, sp * sec * sec, cp * sec * sec,  //
      0, 0, 0,                                     //
      0, sp * tt * sec, cp * tt * sec;
  dHinv_dphi << 0, 0, 0,  //
      0, -sp, cp * ct,    //
      0, -cp, -sp * ct;
  dHinv_dtheta << 0, 0, -ct,  //
      0, 0, -sp * st,         //
      0, 0, -cp * st;

  VirtualControl vc;
  vc.alpha = Finv * r - c * (F.transpose() * w);
  vc.dalpha_dx1 = -k1 * Finv - c * (F.transpose() * dw.asDiagonal());
  vc.dalpha_dx1.block<3, 1>(1, 1) +=
      dHinv_dphi * r.tail<3>() - c * (dH_dphi.transpose() * w.tail<3>());
  vc.dalpha_dx1.block<3, 1>(1, 2) +=
      dHinv_dtheta * r.tail<3>() - c * (dH_dtheta.transpose() * w.tail<3>());
  vc.dalpha_dt = Finv * (k1 * ref.xd_dot + ref.xd_ddot) +
                 c * (F.transpose() * dw.cwiseProduct(ref.xd_dot));
  return vc;
}

// The same virtual control (12) differentiated by forward-mode AutoDiff: the independent
// route the hand derivation is tested against.
VirtualControl virtual_control_ad(const Vec4& kb1, double k1, double eps1, Law law,
                                  const Vec4& x1, const ReferenceSample& ref) {
  Eigen::Matrix<AD, 4, 1> x1a, e1, rate;
  for (int i = 0; i < 4; ++i) {
    x1a(i) = seeded(x1(i), i);
    e1(i) = x1a(i) - with_time_rate(ref.xd(i), ref.xd_dot(i));
    rate(i) = -k1 * e1(i) + with_time_rate(ref.xd_dot(i), ref.xd_ddot(i));
  }
  AD sphi, cphi, stheta, ctheta;
  sin_cos(x1a(1), sphi, cphi);
  sin_cos(x1a(2), stheta, ctheta);
  const Eigen::Matrix<AD, 4, 4> F = f1_of(sphi, cphi, stheta, ctheta);
  const Eigen::Matrix<AD, 4, 4> Finv = f1_inverse_of(sphi, cphi, stheta, ctheta);

  Eigen::Matrix<AD, 4, 1> w1;  // Theta1 e1
  for (int i = 0; i < 4; ++i) {
    w1(i) = law == Law::Blf ? e1(i) / (kb1(i) * kb1(i) - e1(i) * e1(i)) : e1(i);
  }
  const Eigen::Matrix<AD, 4, 1> alpha = Finv * rate - (0.5 * eps1) * (F.transpose() * w1);

  VirtualControl vc;
  for (int i = 0; i < 4; ++i) {
    vc.alpha(i) = alpha(i).value();
    vc.dalpha_dx1.row(i) = alpha(i).derivatives().head<4>().transpose();
    vc.dalpha_dt(i) = alpha(i).derivatives()(4);
  }
  return vc;
}

ClosedLoop::ClosedLoop(const ClosedLoopSpec& spec, Law law)
    : spec_(spec), plant_(simulated_plant(spec)), law_(law) {
  kb1sq_ = spec.controller.kb1.cwiseAbs2();
  kb2sq_ = spec.controller.kb2.cwiseAbs2();
}

VirtualControl ClosedLoop::alpha(const Vec4& x1, const ReferenceSample& ref, const Trig& tr) const {
  return virtual_control_hand(spec_.controller.kb1, spec_.controller.k1, spec_.eps1, law_, x1, ref,
                              tr);
}

void ClosedLoop::eval(const ReferenceSample& ref, const LoopState& s, Eval& ev, bool derivative) const {
  const Vec4 x1 = s.segment<4>(0);
  const Vec4 x1hat = s.segment<4>(8);
  const Vec4 x2hat = s.segment<4>(12);
  const Vec3& J = spec_.airframe.inertia;
  const double m = spec_.airframe.mass;
  const double k2 = spec_.controller.k2;

  ev.ref = ref;
  const Trig tr(x1);
  const Mat4& F = tr.F;

  const VirtualControl vc = alpha(x1, ev.ref, tr);
  ev.e1 = x1 - ev.ref.xd;
  ev.e2 = x2hat - vc.alpha;

  // Theta1 e1, Theta3 e2 and Theta3^-1 (diagonal weights of the barrier terms).
  Vec4 th1e1, th3e2, th3inv;
  if (law_ == Law::Blf) {
    th1e1 = ev.e1.cwiseQuotient(kb1sq_ - ev.e1.cwiseAbs2());
    th3inv = kb2sq_ - ev.e2.cwiseAbs2();
    th3e2 = ev.e2.cwiseQuotient(th3inv);
  } else {
    th1e1 = ev.e1;
    th3inv.setOnes();
    th3e2 = ev.e2;
  }

  // Section 5 [decision]: A = (d alpha/d x1) f1, alphadot along the observer's x2hat.
  const Mat4 A = vc.dalpha_dx1 * F;
  const Vec4 alphadot = A * x2hat + vc.dalpha_dt;
  const Vec4 tau_a = -k2 * ev.e2 - (0.5 * spec_.eps2) * (A * (A.transpose() * th3e2));  // (20)
  const Vec4 x1til = x1 - x1hat;
  const Vec4 f2hat = f2(J, x2hat);
  const Vec4 jbar_u = -f2hat - spec_.L2 * x1til + alphadot -
                      th3inv.cwiseProduct(F.transpose() * th1e1) + tau_a;

  // u = Jbar^-1 (...), Jbar = blockdiag(1/m, J^-1); Tm from u1 of eq. (5).
  ev.u(0) = m * jbar_u(0);
  ev.u.tail<3>() = J.cwiseProduct(jbar_u.tail<3>());
  ev.tilt = tr.cphi * tr.ctheta;
  ev.Tm = (ev.u(0) + m * spec_.airframe.gravity) / ev.tilt;
  if (!derivative) return;

  // The plant's phi, theta are the measured ones (y = x1), so their sines are shared. The
  // plant is the simulated airframe (scenario.plant) under the scenario's disturbance; the
  // controller above used the nominal one.
  ev.dsdt.head<8>() =
      plant_rhs(plant_, s.head<8>(), tr, ev.Tm, ev.u.tail<3>(), spec_.disturbance);
  ev.dsdt.segment<4>(8) = F * x2hat + spec_.L1 * x1til;           // (6), first row
  ev.dsdt.segment<4>(12) = f2hat + jbar_u + spec_.L2 * x1til;     // (6), second row
}

LoopState ClosedLoop::initial_state() const {
  const Scenario& sc = spec_.scenario;
  LoopState s;
  s.head<8>() = sc.initial_state;
  const Vec4 x1 = sc.initial_state.head<4>();
  switch (sc.observer_init) {
    case ObserverInit::Zero:
      s.segment<4>(8) = x1;
      s.segment<4>(12).setZero();
      break;
    case ObserverInit::Alpha:
      s.segment<4>(8) = x1;
      s.segment<4>(12) = alpha(x1, reference_at(sc, 0.0), Trig(x1)).alpha;
      break;
    case ObserverInit::Explicit:
      s.segment<4>(8) = sc.x1hat0;
      s.segment<4>(12) = sc.x2hat0;
      break;
  }
  return s;
}

}  // namespace loop

VirtualControl virtual_control(const ClosedLoopSpec& spec, Law law, const Eigen::Vector4d& x1,
                               const ReferenceSample& ref) {
  return loop::virtual_control_hand(spec.controller.kb1, spec.controller.k1, spec.eps1, law, x1,
                                    ref, loop::Trig(x1));
}

VirtualControl virtual_control_autodiff(const ClosedLoopSpec& spec, Law law,
                                        const Eigen::Vector4d& x1, const ReferenceSample& ref) {
  return loop::virtual_control_ad(spec.controller.kb1, spec.controller.k1, spec.eps1, law, x1, ref);
}

}  // namespace helisynth
