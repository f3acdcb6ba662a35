#pragma once
// Closed loop of MODEL.md sections 1-5: plant (1), observer (6), barrier-Lyapunov
// backstepping controller (12), (20) with the [decision] law of section 5, or the quadratic
// baseline (Theta1 = Theta3 = I). The controller sees only x1, the observer state and xd.
#include <array>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include "helisynth/problem.hpp"

namespace helisynth {

/// How the closed loop is integrated. dopri5 (the default): Boost.Odeint's adaptive
/// Dormand-Prince 5(4) with dense output, error-controlled at rtol/atol, every accepted step
/// and every sample checked, a bound crossing located on the dense output. rk4: fixed step
/// (the scenario's step unless `step` is set), each step checked by step doubling: when the
/// estimate exceeds the tolerance the run gives no verdict (an integration failure).
enum class Integrator { Dopri5, Rk4 };

/// The arithmetic of a replay's sines, cosines and step-size roots (integration.arithmetic).
/// portable (the default): helisynth's own, in IEEE double operations only
/// (src/loop/portable_math.hpp), so a replay gives the same bits on every x86-64 processor.
/// libm: the C library's sin, cos and pow, as replays were made before this setting existed
/// (a certificate or campaign that records none); glibc chooses an FMA or a plain variant of
/// them at load time and the two differ in the last bit of a few results in 10,000, so such a
/// replay can differ between processors.
enum class Arithmetic { Portable, Libm };

struct SimulationSettings {
  Law law = Law::Blf;
  Integrator integrator = Integrator::Dopri5;
  double rtol = 1e-8;
  double atol = 1e-10;
  double step = 0.0;         // rk4 only: 0 means scenario.step
  long max_steps = 2000000;  // accepted steps before the run is stopped without a verdict
  Arithmetic arithmetic = Arithmetic::Portable;
};

/// What the integration did, recorded with every replay so that it can be repeated.
struct IntegrationInfo {
  Integrator method = Integrator::Dopri5;
  double rtol = 0.0;
  double atol = 0.0;
  double step = 0.0;  // rk4's fixed step (0 for dopri5)
  long steps = 0;     // accepted steps
  long rejected_steps = 0;
  // Largest local error estimate of an accepted step, in units of the tolerance
  // (atol + rtol |y|, max norm): at most 1 for dopri5 by construction; for rk4 the step-doubling
  // estimate, above 1 only in a run that was refused.
  double max_error_estimate = 0.0;
  Arithmetic arithmetic = Arithmetic::Portable;  // read as libm when a summary records none
};

/// The settings that repeat a recorded integration: its method, tolerances, step and
/// arithmetic (the law and max_steps are not recorded and keep their defaults). verify's replay
/// and a campaign over a certificate both replay the way synth did.
inline SimulationSettings repeat_settings(const IntegrationInfo& recorded) {
  SimulationSettings set;
  set.integrator = recorded.method;
  set.rtol = recorded.rtol;
  set.atol = recorded.atol;
  set.step = recorded.step;
  set.arithmetic = recorded.arithmetic;
  return set;
}

/// The reference xd, xd', xd'' at every sample time of a scenario (its reference, step and
/// horizon), computed once by sample_reference() so that the replays of a campaign share it.
/// Defined in src/loop/integrator.hpp.
struct SampleReference;
/// Null when the scenario has more than 200,000 samples (the table would pass 19 MB).
std::shared_ptr<const SampleReference> sample_reference(const Scenario& scenario,
                                                        Arithmetic arithmetic = Arithmetic::Portable);

/// Everything the closed loop needs, resolved: gains and eps1, eps2 come from a certificate
/// (solved values) or from the problem (fixed values and `gains`).
struct ClosedLoopSpec {
  Airframe airframe;  // the nominal airframe: what the controller and the observer use
  // The simulated airframe (eq. (1)): `airframe` with mass and inertia from scenario.plant.
  // Left default-constructed (mass 0, inertia 0) it means `airframe` itself.
  Airframe plant;
  Disturbance disturbance;  // added to the plant's input (scenario.disturbance)
  std::optional<ActuatorLimits> limits;  // airframe.limits: checked at every step and sample
  ControllerParams controller;
  Scenario scenario;
  Eigen::Matrix4d L1 = Eigen::Matrix4d::Zero();
  Eigen::Matrix4d L2 = Eigen::Matrix4d::Zero();
  double eps1 = 1.0;
  double eps2 = 1.0;
  double M1 = 0.0;  // the LMI's Lipschitz-type bounds, for the summary's max_lipschitz_ratio
  double M2 = 0.0;
  // The body-rate box the LMI's M2 was derived over (lmi.lipschitz): x2 and x2hat must stay in
  // it, or the run has left the domain the certificate was proven on.
  std::optional<Eigen::Vector3d> rate_box;
  // The attitude box of the sound form (lmi.lipschitz.attitude): the measured phi, theta must
  // stay in it, or the run has left the certified domain.
  std::optional<Eigen::Vector2d> attitude_box;
  // Optional: the reference at the sample times, made by sample_reference() for a scenario; a
  // replay uses it only when that scenario's reference, step and horizon are this one's (else
  // it is ignored). Its values are the ones the replay would compute, bit for bit: it saves
  // three sines and cosines per sample, nothing else.
  std::shared_ptr<const SampleReference> sample_reference;
};

/// One sample of the trajectory (for --csv and plots).
struct Sample {
  double t = 0.0;
  Eigen::Vector4d x1, x2, x1hat, x2hat, xd, e1, e2;
  Eigen::Vector4d u;  // (u1, tau_x, tau_y, tau_z)
  double Tm = 0.0;
};

/// Why a run failed. Only `Integration` gives no verdict on the closed loop itself.
enum class FailureKind {
  Assumption,   // Assumption 1: an initial error on or outside its bound
  Constraint,   // |e1_i| reached kb1_i or |e2_i| reached kb2_i
  Domain,       // x2 or x2hat left the certified body-rate box, or x1 the attitude box
  Plant,        // left the plant's domain: |theta| >= pi/2 or cos(phi) cos(theta) <= 0
  NonFinite,    // a state or a controller output is not finite
  Integration,  // the integrator could not deliver the requested accuracy: no verdict
  Actuator,     // Tm or |tau_i| outside airframe.limits (channel "thrust", "tau_x", "tau_y", "tau_z")
};
const char* to_string(FailureKind);
const char* to_string(Integrator);

struct Failure {
  double time = 0.0;
  std::string channel;  // "h", "phi", "theta", "psi", "v", "p", "q", "r" or ""
  FailureKind kind = FailureKind::Constraint;
  std::string reason;   // e.g. "|e1| = 1 >= kb1 = 1 (Assumption 1)"
};

/// Peak actuator use relative to airframe.limits: thrust = max_t |Tm - c| / h with
/// c = (min + max)/2, h = (max - min)/2 (at most 1 iff min <= Tm <= max); torque_i =
/// max_t |tau_i| / torque_i. Above 1 is a violation.
struct ActuatorRatio {
  double thrust = 0.0;
  Eigen::Vector3d torque = Eigen::Vector3d::Zero();
};

struct SimulationSummary {
  bool constraints_held = false;
  Eigen::Vector4d max_e1_ratio = Eigen::Vector4d::Zero();
  Eigen::Vector4d max_e2_ratio = Eigen::Vector4d::Zero();
  Eigen::Vector4d max_abs_u = Eigen::Vector4d::Zero();
  Eigen::Vector4d final_abs_e1 = Eigen::Vector4d::Zero();
  Eigen::Vector4d final_abs_x2til = Eigen::Vector4d::Zero();
  // max_t |F|^2 / (M1 |x1til|^2 + M2 |x2til|^2), F = f2(x2) - f2(x2hat): above 1, the
  // Lipschitz-type assumption of LMI (31) failed along this run (0 when M1 = M2 = 0).
  double max_lipschitz_ratio = 0.0;
  // max_t |w_i| / rate_box_i over x2 and x2hat (0 without a rate box): at most 1 in a run
  // that stayed in the certified domain.
  Eigen::Vector3d max_rate_ratio = Eigen::Vector3d::Zero();
  // max_t |phi| / phi_max, |theta| / theta_max of the measured x1, with an attitude box.
  std::optional<Eigen::Vector2d> max_attitude_ratio;
  // With airframe.limits (null without): the peak actuator use, above 1 a violation.
  std::optional<ActuatorRatio> max_actuator_ratio;
  // The run was off nominal (off_nominal(spec)): what it shows is empirical, outside what a
  // certificate proves. In JSON `"empirical": true`, absent for a nominal run.
  bool empirical = false;
  double t_end = 0.0;
  long samples = 0;  // points on the scenario.step grid (the CSV rows)
  IntegrationInfo integration;
  // blf: what stopped the run. quadratic: what stopped it (domain, non-finite value), else
  // the first bound violation, after which the run went on (bounds are measured, not enforced).
  std::optional<Failure> failure;
};

nlohmann::json to_json(const SimulationSummary& s);
/// The settings that change a replay's numbers: integrator, rtol, atol, step, max_steps and
/// arithmetic (the law is the problem's), as the sweep and campaign digests record them.
nlohmann::json integration_identity(const SimulationSettings& s);
/// Reads what to_json writes (src/summary_json.cpp); InputError with the pointer inside `j`.
SimulationSummary summary_from_json(const nlohmann::json& j);

/// Resolves the closed loop of `problem` (needs `controller` and `scenario`, 4 channels;
/// InputError otherwise) with the given 4x4 gains and the controller's eps1, eps2.
ClosedLoopSpec make_closed_loop_spec(const Problem& problem, const Eigen::MatrixXd& L1,
                                     const Eigen::MatrixXd& L2, double eps1, double eps2);

/// True when the simulated plant differs from the nominal airframe (mass, inertia) or a
/// disturbance acts: the replay is then empirical, outside what a certificate proves (eq. (7)
/// no longer describes the observer error).
bool off_nominal(const ClosedLoopSpec& spec);
/// The same for a problem's scenario (false without one).
bool off_nominal(const Problem& problem);

/// The one line every report of an off-nominal replay carries (simulate, synth, verify).
const char* empirical_note();

/// The reference of MODEL.md section 5 at time t with its closed-form derivatives:
/// xd_i = offset + amplitude sin(frequency t + phase).
struct ReferenceSample {
  Eigen::Vector4d xd = Eigen::Vector4d::Zero();
  Eigen::Vector4d xd_dot = Eigen::Vector4d::Zero();
  Eigen::Vector4d xd_ddot = Eigen::Vector4d::Zero();
};
ReferenceSample reference_at(const Scenario& scenario, double t, Arithmetic arithmetic = Arithmetic::Portable);

/// The virtual control alpha(x1, xd, xd') of eq. (12) and its exact derivatives, as the
/// controller uses them (hand-derived); exposed so tests can check them independently.
struct VirtualControl {
  Eigen::Vector4d alpha = Eigen::Vector4d::Zero();
  Eigen::Matrix4d dalpha_dx1 = Eigen::Matrix4d::Zero();  // d alpha / d x1
  // (d alpha/d xd) xd' + (d alpha/d xd') xd'': the part of alphadot not through x1.
  Eigen::Vector4d dalpha_dt = Eigen::Vector4d::Zero();
};
VirtualControl virtual_control(const ClosedLoopSpec& spec, Law law, const Eigen::Vector4d& x1,
                               const ReferenceSample& ref);
/// The same, differentiated by Eigen's forward-mode AutoDiffScalar (the reference route).
VirtualControl virtual_control_autodiff(const ClosedLoopSpec& spec, Law law,
                                        const Eigen::Vector4d& x1, const ReferenceSample& ref);

/// Right-hand side of plant (1), state (h, phi, theta, psi, v, p, q, r), inputs Tm and tau.
Eigen::Matrix<double, 8, 1> plant_rhs(const Airframe& airframe,
                                      const Eigen::Matrix<double, 8, 1>& x, double Tm,
                                      const Eigen::Vector3d& tau);

/// True when the run gave a verdict on the closed loop (held, or a real failure); false when
/// the integrator could not deliver the accuracy asked for.
inline bool decided(const SimulationSummary& s) {
  return !s.failure || s.failure->kind != FailureKind::Integration;
}

/// Runs the closed loop over [0, scenario.horizon]. `on_sample`, if set, sees the samples
/// t = 0, step, 2 step, ..., horizon (from the dense output; the integrator's own steps are
/// independent of them). Never throws for a failed run: the failure is in the summary.
SimulationSummary simulate(const ClosedLoopSpec& spec, const SimulationSettings& settings,
                           const std::function<void(const Sample&)>& on_sample = {});

}  // namespace helisynth
