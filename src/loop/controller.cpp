// Observer (6) and the output-feedback backstepping controller (12), (20) in the [decision]
// form of MODEL.md section 5; the exact derivatives of alpha by hand and by AutoDiff.
#include "loop/controller.hpp"

#include "loop/f1_products.hpp"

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
// with r = -k1 e1 + xd', w = Theta1 e1; only phi and theta enter f1, so d alpha/d x1 is
// blockdiag(1, 3 x 3) and its entries are written out (loop/f1_products.hpp says in what order).
VirtualControl HandControl::virtual_control() const {
  VirtualControl vc;
  vc.alpha = Eigen::Map<const Vec4>(alpha);
  vc.dalpha_dx1 = dalpha_dx1.matrix();
  vc.dalpha_dt = Eigen::Map<const Vec4>(dalpha_dt);
  return vc;
}

void virtual_control_hand(const Vec4& kb1, double k1, double eps1, Law law, const double* x1,
                          const ReferenceSample& ref, const Trig& tr, HandControl& out) {
  const double c = 0.5 * eps1;
  double r[4], w[4], dw[4];
  for (int i = 0; i < 4; ++i) {
    const double e1 = x1[i] - ref.xd(i);
    r[i] = -k1 * e1 + ref.xd_dot(i);
    const Weight b = barrier_weight(law, kb1(i), e1);
    w[i] = b.w;
    dw[i] = b.dw;
  }
  const double sp = tr.sphi, cp = tr.cphi, st = tr.stheta, ct = tr.ctheta;
  const double tt = tr.ttheta, sec = tr.sec;

  f1_transpose_times(tr, w, out.f1t_theta1_e1);
  f1_inverse_times(tr, r, out.alpha);
  for (int i = 0; i < 4; ++i) out.alpha[i] -= c * out.f1t_theta1_e1[i];

  // -k1 f1^-1 - (eps1/2) f1^T diag(w'), entry by entry (f1^T(i, j) = f1(j, i)); D[i][j] is
  // entry (1 + i, 1 + j).
  BlockDiagonal& d = out.dalpha_dx1;
  d.b00 = -k1 - c * dw[0];
  d.B[0][0] = -k1 - c * dw[1];
  d.B[0][1] = -ct * r[3];  // f1^-1 and f1^T have zeros there: only the theta term below
  d.B[0][2] = -k1 * -st;
  d.B[1][0] = -(c * (tr.h12 * dw[1]));
  d.B[1][1] = -k1 * cp - c * (cp * dw[2]);
  d.B[1][2] = -k1 * (sp * ct) - c * (tr.h32 * dw[3]);
  d.B[2][0] = -(c * (tr.h13 * dw[1]));
  d.B[2][1] = -k1 * -sp - c * (-sp * dw[2]);
  d.B[2][2] = -k1 * (cp * ct) - c * (tr.h33 * dw[3]);
  // + [d f1^-1/d phi] r - (eps1/2) [d H/d phi]^T w (column phi; its first row is zero) and the
  // same in theta (column theta), the partial derivatives of H and H^-1 written out.
  d.B[1][0] += (-sp * r[2] + (cp * ct) * r[3]) -
               c * (((cp * tt) * w[1] + -sp * w[2]) + (cp * sec) * w[3]);
  d.B[2][0] += (-cp * r[2] + (-sp * ct) * r[3]) -
               c * (((-sp * tt) * w[1] + -cp * w[2]) + (-sp * sec) * w[3]);
  d.B[1][1] += (-sp * st) * r[3] - c * ((sp * sec * sec) * w[1] + (sp * tt * sec) * w[3]);
  d.B[2][1] += (-cp * st) * r[3] - c * ((cp * sec * sec) * w[1] + (cp * tt * sec) * w[3]);

  double q[4], z[4], fq[4], fz[4];
  for (int i = 0; i < 4; ++i) {
    q[i] = k1 * ref.xd_dot(i) + ref.xd_ddot(i);
    z[i] = dw[i] * ref.xd_dot(i);
  }
  f1_inverse_times(tr, q, fq);
  f1_transpose_times(tr, z, fz);
  for (int i = 0; i < 4; ++i) out.dalpha_dt[i] = fq[i] + c * fz[i];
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

ClosedLoop::ClosedLoop(const ClosedLoopSpec& spec, Law law, Arithmetic arithmetic)
    : spec_(spec), plant_(simulated_plant(spec)), law_(law), arithmetic_(arithmetic) {
  kb2sq_ = spec.controller.kb2.cwiseAbs2();
}

void ClosedLoop::alpha(const double* x1, const ReferenceSample& ref, const Trig& tr,
                       HandControl& out) const {
  virtual_control_hand(spec_.controller.kb1, spec_.controller.k1, spec_.eps1, law_, x1, ref, tr, out);
}

// Plain doubles throughout (loop/f1_products.hpp says why); ev's vectors are written once.
void ClosedLoop::eval(const ReferenceSample& ref, const LoopState& s, Eval& ev, bool derivative) const {
  const double* x1 = s.data();
  const double* x1hat = s.data() + 8;
  const double* x2hat = s.data() + 12;
  const Vec3& J = spec_.airframe.inertia;
  const double m = spec_.airframe.mass;
  const double k2 = spec_.controller.k2;

  for (int i = 0; i < 4; ++i) {  // one value at a time: Reference::at just wrote them so
    ev.ref.xd(i) = ref.xd(i);
    ev.ref.xd_dot(i) = ref.xd_dot(i);
    ev.ref.xd_ddot(i) = ref.xd_ddot(i);
  }
  const Trig tr(x1[1], x1[2], arithmetic_);
  HandControl hc;
  alpha(x1, ref, tr, hc);

  // Theta3 e2 and Theta3^-1 (diagonal weights of the barrier terms; Theta1 e1 is the virtual
  // control's).
  double e1[4], e2[4], th3e2[4], th3inv[4], x1til[4];
  for (int i = 0; i < 4; ++i) {
    e1[i] = x1[i] - ref.xd(i);
    e2[i] = x2hat[i] - hc.alpha[i];
    th3inv[i] = law_ == Law::Blf ? kb2sq_(i) - e2[i] * e2[i] : 1.0;
    th3e2[i] = law_ == Law::Blf ? e2[i] / th3inv[i] : e2[i];
    x1til[i] = x1[i] - x1hat[i];
  }

  // Section 5 [decision]: A = (d alpha/d x1) f1, alphadot along the observer's x2hat; A is
  // blockdiag(1, 3 x 3) like d alpha/d x1.
  const BlockDiagonal A = hc.dalpha_dx1.times_f1(tr);
  double a_x2hat[4], at_th3e2[4], a_at_th3e2[4], l2_x1til[4], f2hat[4];
  A.times(x2hat, a_x2hat);
  A.transpose_times(th3e2, at_th3e2);
  A.times(at_th3e2, a_at_th3e2);
  mat4_times(spec_.L2, x1til, l2_x1til);
  f2(J, x2hat, f2hat);
  const double c2 = 0.5 * spec_.eps2;
  double jbar_u[4];
  for (int i = 0; i < 4; ++i) {
    const double alphadot = a_x2hat[i] + hc.dalpha_dt[i];
    const double tau_a = -k2 * e2[i] - c2 * a_at_th3e2[i];  // (20)
    jbar_u[i] = (((-f2hat[i] - l2_x1til[i]) + alphadot) - th3inv[i] * hc.f1t_theta1_e1[i]) + tau_a;
  }
  store4(ev.e1, e1);
  store4(ev.e2, e2);
  store4(ev.f2hat, f2hat);

  // u = Jbar^-1 (...), Jbar = blockdiag(1/m, J^-1); Tm from u1 of eq. (5).
  double u[4];
  u[0] = m * jbar_u[0];
  for (int i = 0; i < 3; ++i) u[1 + i] = J(i) * jbar_u[1 + i];
  store4(ev.u, u);
  ev.tilt = tr.cphi * tr.ctheta;
  ev.Tm = (u[0] + m * spec_.airframe.gravity) / ev.tilt;
  if (!derivative) return;

  // The plant's phi, theta are the measured ones (y = x1), so their sines are shared. The
  // plant is the simulated airframe (scenario.plant) under the scenario's disturbance; the
  // controller above used the nominal one.
  double* ds = ev.dsdt.data();
  plant_rhs(plant_, s.data(), tr, ev.Tm, u + 1, spec_.disturbance, ds);
  double f1_x2hat[4], l1_x1til[4];
  f1_times(tr, x2hat, f1_x2hat);
  mat4_times(spec_.L1, x1til, l1_x1til);
  double x1hat_dot[4], x2hat_dot[4];
  for (int i = 0; i < 4; ++i) {
    x1hat_dot[i] = f1_x2hat[i] + l1_x1til[i];             // (6), first row
    x2hat_dot[i] = (f2hat[i] + jbar_u[i]) + l2_x1til[i];  // (6), second row
  }
  for (int i = 0; i < 4; i += 2) {
    store_pair(ds + 8 + i, x1hat_dot[i], x1hat_dot[i + 1]);
    store_pair(ds + 12 + i, x2hat_dot[i], x2hat_dot[i + 1]);
  }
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
    case ObserverInit::Alpha: {
      s.segment<4>(8) = x1;
      HandControl hc;
      alpha(x1.data(), reference_at(sc, 0.0, arithmetic_), Trig(x1, arithmetic_), hc);
      s.segment<4>(12) = Eigen::Map<const Vec4>(hc.alpha);
      break;
    }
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
  loop::HandControl hc;
  loop::virtual_control_hand(spec.controller.kb1, spec.controller.k1, spec.eps1, law, x1.data(),
                             ref, loop::Trig(x1, Arithmetic::Portable), hc);
  return hc.virtual_control();
}

VirtualControl virtual_control_autodiff(const ClosedLoopSpec& spec, Law law,
                                        const Eigen::Vector4d& x1, const ReferenceSample& ref) {
  return loop::virtual_control_ad(spec.controller.kb1, spec.controller.k1, spec.eps1, law, x1, ref);
}

}  // namespace helisynth
