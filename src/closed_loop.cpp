// Closed loop of MODEL.md sections 1-5: plant (1), observer (6) and the output-feedback
// backstepping controller (12), (20) in the [decision] form of section 5, integrated as one
// 16-state ODE (plant x, x1hat, x2hat) by fixed-step RK4 or adaptive Dormand-Prince 5(4).
#include "helisynth/closed_loop.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include <unsupported/Eigen/AutoDiff>

#include "helisynth/error.hpp"

namespace helisynth {
namespace {

using Vec3 = Eigen::Vector3d;
using Vec4 = Eigen::Vector4d;
using Mat4 = Eigen::Matrix4d;
using PlantState = Eigen::Matrix<double, 8, 1>;
using LoopState = Eigen::Matrix<double, 16, 1>;  // plant x (8), x1hat (4), x2hat (4)

// Derivative directions of the AutoDiff scalars (the reference route, virtual_control_ad):
// 0..3 are d/dx1_i; 4 is d/dt with x1 frozen (xd moving with xd', xd' with xd''), so one
// pass yields both d alpha/d x1 and the reference part of alphadot.
using Deriv = Eigen::Matrix<double, 5, 1>;
using AD = Eigen::AutoDiffScalar<Deriv>;

constexpr double kHalfPi = 1.57079632679489661923;

const char* const kE1Channel[4] = {"h", "phi", "theta", "psi"};
const char* const kE2Channel[4] = {"v", "p", "q", "r"};

std::string fmt(double v) {
  std::ostringstream o;
  o.precision(6);
  o << v;
  return o.str();
}

// w x (J w) for the rigid-body term of (1) and of f2 in (5).
Vec3 gyroscopic(const Vec3& inertia, const Vec3& w) {
  return w.cross(inertia.cwiseProduct(w));
}

// f2(x2) = (0, -J^-1 (w x J w)), eq. (5).
Vec4 f2(const Vec3& inertia, const Vec4& x2) {
  Vec4 out;
  out(0) = 0.0;
  out.tail<3>() = -gyroscopic(inertia, x2.tail<3>()).cwiseQuotient(inertia);
  return out;
}

// f1(x1) = blockdiag(1, H(Omega)) of eq. (5), from the sines and cosines of phi, theta.
template <typename T>
Eigen::Matrix<T, 4, 4> f1_of(const T& sphi, const T& cphi, const T& stheta, const T& ctheta) {
  const T ttheta = stheta / ctheta;
  Eigen::Matrix<T, 4, 4> F;
  F << T(1), T(0), T(0), T(0),                          //
      T(0), T(1), sphi * ttheta, cphi * ttheta,        //
      T(0), T(0), cphi, -sphi,                         //
      T(0), T(0), sphi / ctheta, cphi / ctheta;
  return F;
}

// f1(x1)^-1 = blockdiag(1, H^-1): the Euler-rate to body-rate map, in closed form.
template <typename T>
Eigen::Matrix<T, 4, 4> f1_inverse_of(const T& sphi, const T& cphi, const T& stheta,
                                     const T& ctheta) {
  Eigen::Matrix<T, 4, 4> F;
  F << T(1), T(0), T(0), T(0),                          //
      T(0), T(1), T(0), -stheta,                       //
      T(0), T(0), cphi, sphi * ctheta,                 //
      T(0), T(0), -sphi, cphi * ctheta;
  return F;
}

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

// Sines and cosines of phi, theta and f1(x1): computed once per evaluation and shared by
// the controller, the observer and the plant (all see the same measured angles).
struct Trig {
  double sphi, cphi, stheta, ctheta;
  Mat4 F;
  explicit Trig(const Vec4& x1)
      : sphi(std::sin(x1(1))), cphi(std::cos(x1(1))), stheta(std::sin(x1(2))),
        ctheta(std::cos(x1(2))), F(f1_of(sphi, cphi, stheta, ctheta)) {}
};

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

// Plant (1) in its 8-state form.
PlantState plant_rhs_impl(const Airframe& airframe, const PlantState& x, const Trig& tr,
                          double Tm, const Vec3& tau) {
  const Vec3 w = x.tail<3>();
  PlantState dx;
  dx(0) = x(4);
  dx(4) = (tr.cphi * tr.ctheta * Tm - airframe.mass * airframe.gravity) / airframe.mass;
  dx.segment<3>(1) = tr.F.bottomRightCorner<3, 3>() * w;
  dx.tail<3>() = (tau - gyroscopic(airframe.inertia, w)).cwiseQuotient(airframe.inertia);
  return dx;
}

// One evaluation of the closed loop at (t, s): what the controller computes and the
// time derivative of the 16-state ODE.
struct Eval {
  ReferenceSample ref;
  Vec4 e1, e2;
  Vec4 u;  // (u1, tau_x, tau_y, tau_z)
  double Tm = 0.0;
  LoopState dsdt;
};

class ClosedLoop {
 public:
  ClosedLoop(const ClosedLoopSpec& spec, Law law) : spec_(spec), law_(law) {
    kb1sq_ = spec.controller.kb1.cwiseAbs2();
    kb2sq_ = spec.controller.kb2.cwiseAbs2();
  }

  VirtualControl alpha(const Vec4& x1, const ReferenceSample& ref, const Trig& tr) const {
    return virtual_control_hand(spec_.controller.kb1, spec_.controller.k1, spec_.eps1, law_, x1,
                                ref, tr);
  }

  // The controller sees y = x1 and the observer state only; the plant part of s (x2) is
  // read solely to integrate the plant.
  void eval(double t, const LoopState& s, Eval& ev) const {
    eval(reference_at(spec_.scenario, t), s, ev);
  }

  // The same with the reference at that time already evaluated (RK4 stages share times).
  void eval(const ReferenceSample& ref, const LoopState& s, Eval& ev) const {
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
    ev.Tm = (ev.u(0) + m * spec_.airframe.gravity) / (tr.cphi * tr.ctheta);

    // The plant's phi, theta are the measured ones (y = x1), so their sines are shared.
    ev.dsdt.head<8>() = plant_rhs_impl(spec_.airframe, s.head<8>(), tr, ev.Tm, ev.u.tail<3>());
    ev.dsdt.segment<4>(8) = F * x2hat + spec_.L1 * x1til;           // (6), first row
    ev.dsdt.segment<4>(12) = f2hat + jbar_u + spec_.L2 * x1til;     // (6), second row
  }

  Law law() const { return law_; }
  const Vec4& kb1() const { return spec_.controller.kb1; }
  const ClosedLoopSpec& spec() const { return spec_; }
  const Vec4& kb2() const { return spec_.controller.kb2; }

 private:
  const ClosedLoopSpec& spec_;
  Law law_;
  Vec4 kb1sq_, kb2sq_;
};

LoopState initial_state(const ClosedLoop& loop, const Scenario& sc) {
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
      s.segment<4>(12) = loop.alpha(x1, reference_at(sc, 0.0), Trig(x1)).alpha;
      break;
    case ObserverInit::Explicit:
      s.segment<4>(8) = sc.x1hat0;
      s.segment<4>(12) = sc.x2hat0;
      break;
  }
  return s;
}

// Bookkeeping of the per-step checks (MODEL.md section 1 domain, section 5 bounds).
class Monitor {
 public:
  Monitor(const ClosedLoop& loop, SimulationSummary& summary)
      : loop_(loop), summary_(summary) {}

  // Checks one point of the trajectory; returns false when the run must stop. Order: the
  // state, the domain of (1), e1 (which needs only x1 and xd), then what the controller made
  // of it, so that an e1 on its bound is named as such rather than as the infinite Theta1
  // it causes.
  bool check(double t, const LoopState& s, const Eval& ev, bool initial) {
    if (!s.allFinite()) {
      stop(t, "", "non-finite state");
      return false;
    }
    const double phi = s(1), theta = s(2);
    if (!(std::abs(theta) < kHalfPi)) {
      record_final(t, s, ev);
      stop(t, "", "|theta| = " + fmt(std::abs(theta)) + " >= pi/2 (H(Omega) undefined)");
      return false;
    }
    if (!(std::cos(phi) * std::cos(theta) > 0.0)) {
      record_final(t, s, ev);
      stop(t, "", "cos(phi) cos(theta) = " + fmt(std::cos(phi) * std::cos(theta)) +
                      " <= 0 (thrust cannot act upward)");
      return false;
    }
    record_final(t, s, ev);
    const bool blf = loop_.law() == Law::Blf;
    // Assumption 1 covers e1 under both laws; e2(0) belongs to it only where the barrier
    // Theta3 needs it, i.e. under blf. Under the quadratic law e2(0) is measured like any step.
    const char* const a1 = initial ? " (Assumption 1)" : "";
    for (int i = 0; i < 4; ++i) {
      const double r1 = std::abs(ev.e1(i)) / loop_.kb1()(i);
      summary_.max_e1_ratio(i) = std::max(summary_.max_e1_ratio(i), r1);
    }
    for (int i = 0; i < 4; ++i) {
      if (!(std::abs(ev.e1(i)) < loop_.kb1()(i)) && !first_violation_) {
        violation(t, kE1Channel[i],
                  "|e1| = " + fmt(std::abs(ev.e1(i))) + " >= kb1 = " + fmt(loop_.kb1()(i)) + a1);
        if (blf) return false;
      }
    }
    if (!ev.e2.allFinite() || !ev.u.allFinite() || !std::isfinite(ev.Tm)) {
      stop(t, "", "non-finite controller output");
      return false;
    }
    for (int i = 0; i < 4; ++i) {
      const double r2 = std::abs(ev.e2(i)) / loop_.kb2()(i);
      summary_.max_e2_ratio(i) = std::max(summary_.max_e2_ratio(i), r2);
    }
    summary_.max_abs_u = summary_.max_abs_u.cwiseMax(ev.u.cwiseAbs());
    record_lipschitz(s);
    for (int i = 0; i < 4; ++i) {
      if (!(std::abs(ev.e2(i)) < loop_.kb2()(i)) && !first_violation_) {
        violation(t, kE2Channel[i],
                  "|e2| = " + fmt(std::abs(ev.e2(i))) + " >= kb2 = " + fmt(loop_.kb2()(i)) +
                      (blf ? a1 : ""));
        if (blf) return false;
      }
    }
    return true;
  }

  // Ends the run: domain, non-finite values, a blf bound, or the integrator giving up.
  void stop(double t, const std::string& channel, const std::string& reason) {
    stopped_ = true;
    stop_failure_ = Failure{t, channel, reason};
  }

  void finish() {
    if (stopped_) {
      summary_.failure = stop_failure_;
    } else if (first_violation_) {
      summary_.failure = first_violation_;
    }
    summary_.constraints_held = !stopped_ && !first_violation_;
  }

 private:
  // Records the first bound violation: under blf it ends the run, under the quadratic law
  // the run goes on (callers skip later ones, so no reason string is built per step).
  void violation(double t, const char* channel, const std::string& reason) {
    if (loop_.law() == Law::Blf) stop(t, channel, reason);
    first_violation_ = Failure{t, channel, reason};
  }

  // The LMI assumes |F|^2 <= M1 |x1til|^2 + M2 |x2til|^2 with F = f2(x2) - f2(x2hat); this
  // measures how far the run stays from that assumption (a ratio above 1 means the bound the
  // certificate was proven under did not hold along this trajectory).
  void record_lipschitz(const LoopState& s) {
    const ClosedLoopSpec& sp = loop_.spec();
    const Vec4 x1til = s.segment<4>(0) - s.segment<4>(8);
    const Vec4 x2til = s.segment<4>(4) - s.segment<4>(12);
    const double bound = sp.M1 * x1til.squaredNorm() + sp.M2 * x2til.squaredNorm();
    if (!(bound > 0.0)) return;
    const Vec4 F = f2(sp.airframe.inertia, s.segment<4>(4)) - f2(sp.airframe.inertia, s.segment<4>(12));
    summary_.max_lipschitz_ratio = std::max(summary_.max_lipschitz_ratio, F.squaredNorm() / bound);
  }

  void record_final(double t, const LoopState& s, const Eval& ev) {
    summary_.t_end = t;
    summary_.final_abs_e1 = ev.e1.cwiseAbs();
    summary_.final_abs_x2til = (s.segment<4>(4) - s.segment<4>(12)).cwiseAbs();
  }

  const ClosedLoop& loop_;
  SimulationSummary& summary_;
  bool stopped_ = false;
  Failure stop_failure_;
  std::optional<Failure> first_violation_;
};

void emit(const std::function<void(const Sample&)>& on_sample, double t, const LoopState& s,
          const Eval& ev) {
  if (!on_sample) return;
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
}

// Classical RK4 at the scenario step; u is re-evaluated in every stage from that stage's
// state. The evaluation at the step start doubles as the check of that point and as k1.
void run_rk4(const ClosedLoop& loop, const Scenario& sc, LoopState s, Monitor& mon,
             SimulationSummary& summary, const std::function<void(const Sample&)>& on_sample) {
  const double h = sc.step;
  const long n = std::max(0L, static_cast<long>(std::ceil(sc.horizon / h - 1e-9)));
  Eval k1, k2, k3, k4;
  double t = 0.0;
  loop.eval(t, s, k1);
  const bool ok0 = mon.check(t, s, k1, true);
  emit(on_sample, t, s, k1);
  if (!ok0) return;
  for (long k = 0; k < n; ++k) {
    const double t_next = (k + 1 == n) ? sc.horizon : static_cast<double>(k + 1) * h;
    const double dt = t_next - t;
    const ReferenceSample ref_mid = reference_at(sc, t + 0.5 * dt);
    const ReferenceSample ref_next = reference_at(sc, t_next);
    loop.eval(ref_mid, s + (0.5 * dt) * k1.dsdt, k2);
    loop.eval(ref_mid, s + (0.5 * dt) * k2.dsdt, k3);
    loop.eval(ref_next, s + dt * k3.dsdt, k4);
    s += (dt / 6.0) * (k1.dsdt + 2.0 * k2.dsdt + 2.0 * k3.dsdt + k4.dsdt);
    t = t_next;
    summary.steps = static_cast<int>(k + 1);
    loop.eval(ref_next, s, k1);
    const bool ok = mon.check(t, s, k1, false);
    emit(on_sample, t, s, k1);
    if (!ok) return;
  }
}

// Dormand-Prince 5(4) tableau (Dormand & Prince 1980), FSAL.
namespace dp {
constexpr double c2 = 1.0 / 5, c3 = 3.0 / 10, c4 = 4.0 / 5, c5 = 8.0 / 9;
constexpr double a21 = 1.0 / 5;
constexpr double a31 = 3.0 / 40, a32 = 9.0 / 40;
constexpr double a41 = 44.0 / 45, a42 = -56.0 / 15, a43 = 32.0 / 9;
constexpr double a51 = 19372.0 / 6561, a52 = -25360.0 / 2187, a53 = 64448.0 / 6561,
                 a54 = -212.0 / 729;
constexpr double a61 = 9017.0 / 3168, a62 = -355.0 / 33, a63 = 46732.0 / 5247,
                 a64 = 49.0 / 176, a65 = -5103.0 / 18656;
constexpr double b1 = 35.0 / 384, b3 = 500.0 / 1113, b4 = 125.0 / 192, b5 = -2187.0 / 6784,
                 b6 = 11.0 / 84;
// Difference of the 5th- and embedded 4th-order weights.
constexpr double d1 = 71.0 / 57600, d3 = -71.0 / 16695, d4 = 71.0 / 1920,
                 d5 = -17253.0 / 339200, d6 = 22.0 / 525, d7 = -1.0 / 40;
}  // namespace dp

double error_norm(const LoopState& err, const LoopState& y0, const LoopState& y1, double rtol,
                  double atol) {
  const LoopState scale = (y0.cwiseAbs().cwiseMax(y1.cwiseAbs()) * rtol).array() + atol;
  const double e = std::sqrt(err.cwiseQuotient(scale).squaredNorm() / 16.0);
  return std::isfinite(e) ? e : std::numeric_limits<double>::infinity();
}

// Hairer, Norsett & Wanner, Solving ODEs I, II.4: starting step from the local scales.
double initial_step(const ClosedLoop& loop, double t_end, const LoopState& y0, const Eval& f0,
                    double rtol, double atol) {
  const LoopState scale = (y0.cwiseAbs() * rtol).array() + atol;
  const double d0 = std::sqrt(y0.cwiseQuotient(scale).squaredNorm() / 16.0);
  const double d1 = std::sqrt(f0.dsdt.cwiseQuotient(scale).squaredNorm() / 16.0);
  double h0 = (d0 < 1e-5 || d1 < 1e-5) ? 1e-6 : 0.01 * d0 / d1;
  h0 = std::min(h0, t_end);
  Eval f1;
  loop.eval(h0, y0 + h0 * f0.dsdt, f1);
  const double d2 = std::sqrt((f1.dsdt - f0.dsdt).cwiseQuotient(scale).squaredNorm() / 16.0) / h0;
  const double dmax = std::max(d1, d2);
  const double h1 = (dmax <= 1e-15 || !std::isfinite(dmax)) ? std::max(1e-6, h0 * 1e-3)
                                                            : std::pow(0.01 / dmax, 0.2);
  return std::min({100.0 * h0, h1, t_end});
}

void run_dopri5(const ClosedLoop& loop, const Scenario& sc, const SimulationSettings& set,
                LoopState y, Monitor& mon, SimulationSummary& summary,
                const std::function<void(const Sample&)>& on_sample) {
  const double t_end = sc.horizon;
  Eval k1, k2, k3, k4, k5, k6, k7;
  double t = 0.0;
  loop.eval(t, y, k1);
  const bool ok0 = mon.check(t, y, k1, true);
  emit(on_sample, t, y, k1);
  if (!ok0 || t_end <= 0.0) return;
  double h = initial_step(loop, t_end, y, k1, set.rtol, set.atol);
  bool last_rejected = false;
  using namespace dp;
  while (t < t_end) {
    if (h < 16.0 * std::numeric_limits<double>::epsilon() * std::max(1.0, std::abs(t))) {
      mon.stop(t, "", "dopri5 step size underflow (h = " + fmt(h) + ")");
      return;
    }
    const bool final_step = t + h >= t_end * (1.0 - 1e-14);
    const double dt = final_step ? t_end - t : h;
    loop.eval(t + c2 * dt, y + dt * (a21 * k1.dsdt), k2);
    loop.eval(t + c3 * dt, y + dt * (a31 * k1.dsdt + a32 * k2.dsdt), k3);
    loop.eval(t + c4 * dt, y + dt * (a41 * k1.dsdt + a42 * k2.dsdt + a43 * k3.dsdt), k4);
    loop.eval(t + c5 * dt,
              y + dt * (a51 * k1.dsdt + a52 * k2.dsdt + a53 * k3.dsdt + a54 * k4.dsdt), k5);
    loop.eval(t + dt, y + dt * (a61 * k1.dsdt + a62 * k2.dsdt + a63 * k3.dsdt + a64 * k4.dsdt +
                                a65 * k5.dsdt),
              k6);
    const LoopState y_new =
        y + dt * (b1 * k1.dsdt + b3 * k3.dsdt + b4 * k4.dsdt + b5 * k5.dsdt + b6 * k6.dsdt);
    const double t_new = final_step ? t_end : t + dt;
    loop.eval(t_new, y_new, k7);
    const LoopState err = dt * (d1 * k1.dsdt + d3 * k3.dsdt + d4 * k4.dsdt + d5 * k5.dsdt +
                                d6 * k6.dsdt + d7 * k7.dsdt);
    const double en = error_norm(err, y, y_new, set.rtol, set.atol);
    if (en <= 1.0) {
      t = t_new;
      y = y_new;
      k1 = k7;
      ++summary.steps;
      const bool ok = mon.check(t, y, k1, false);
      emit(on_sample, t, y, k1);
      if (!ok) return;
      double factor = en == 0.0 ? 5.0 : std::clamp(0.9 * std::pow(en, -0.2), 0.2, 5.0);
      if (last_rejected) factor = std::min(factor, 1.0);
      h = dt * factor;
      last_rejected = false;
    } else {
      h = dt * std::max(0.2, 0.9 * std::pow(en, -0.2));
      last_rejected = true;
    }
  }
}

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

}  // namespace

ReferenceSample reference_at(const Scenario& scenario, double t) {
  ReferenceSample r;
  for (int i = 0; i < 4; ++i) {
    const ReferenceChannel& c = scenario.reference[static_cast<std::size_t>(i)];
    const double arg = c.frequency * t + c.phase;
    const double s = std::sin(arg), co = std::cos(arg);
    r.xd(i) = c.offset + c.amplitude * s;
    r.xd_dot(i) = c.amplitude * c.frequency * co;
    r.xd_ddot(i) = -c.amplitude * c.frequency * c.frequency * s;
  }
  return r;
}

VirtualControl virtual_control(const ClosedLoopSpec& spec, Law law, const Eigen::Vector4d& x1,
                               const ReferenceSample& ref) {
  return virtual_control_hand(spec.controller.kb1, spec.controller.k1, spec.eps1, law, x1, ref,
                              Trig(x1));
}

VirtualControl virtual_control_autodiff(const ClosedLoopSpec& spec, Law law,
                                        const Eigen::Vector4d& x1, const ReferenceSample& ref) {
  return virtual_control_ad(spec.controller.kb1, spec.controller.k1, spec.eps1, law, x1, ref);
}

Eigen::Matrix<double, 8, 1> plant_rhs(const Airframe& airframe,
                                      const Eigen::Matrix<double, 8, 1>& x, double Tm,
                                      const Eigen::Vector3d& tau) {
  return plant_rhs_impl(airframe, x, Trig(x.head<4>()), Tm, tau);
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
  spec.controller = c;
  spec.scenario = sc;
  spec.L1 = L1;
  spec.L2 = L2;
  spec.eps1 = eps1;
  spec.eps2 = eps2;
  spec.M1 = problem.lmi.M1;
  spec.M2 = problem.lmi.M2;
  return spec;
}

SimulationSummary simulate(const ClosedLoopSpec& spec, const SimulationSettings& settings,
                           const std::function<void(const Sample&)>& on_sample) {
  if (!(std::isfinite(spec.scenario.step) && spec.scenario.step > 0.0)) {
    throw InputError("/scenario/step", "must be a finite number > 0");
  }
  if (settings.integrator == Integrator::Dopri5 &&
      !(settings.rtol > 0.0 && settings.atol > 0.0 && std::isfinite(settings.rtol) &&
        std::isfinite(settings.atol))) {
    throw InputError("", "dopri5 needs rtol > 0 and atol > 0");
  }
  SimulationSummary summary;
  const ClosedLoop loop(spec, settings.law);
  Monitor mon(loop, summary);
  const LoopState s0 = initial_state(loop, spec.scenario);
  if (settings.integrator == Integrator::Rk4) {
    run_rk4(loop, spec.scenario, s0, mon, summary, on_sample);
  } else {
    run_dopri5(loop, spec.scenario, settings, s0, mon, summary, on_sample);
  }
  mon.finish();
  return summary;
}

}  // namespace helisynth
