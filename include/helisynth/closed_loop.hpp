#pragma once
// Closed loop of MODEL.md sections 1-5: plant (1), observer (6), barrier-Lyapunov
// backstepping controller (12), (20) with the [decision] law of section 5, or the quadratic
// baseline (Theta1 = Theta3 = I). The controller sees only x1, the observer state and xd.
#include <array>
#include <functional>
#include <optional>
#include <string>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include "helisynth/problem.hpp"

namespace helisynth {

enum class Integrator { Rk4, Dopri5 };

struct SimulationSettings {
  Law law = Law::Blf;
  Integrator integrator = Integrator::Rk4;
  double rtol = 1e-8;  // dopri5 only
  double atol = 1e-10;
};

/// Everything the closed loop needs, resolved: gains and eps1, eps2 come from a certificate
/// (solved values) or from the problem (fixed values and `gains`).
struct ClosedLoopSpec {
  Airframe airframe;
  ControllerParams controller;
  Scenario scenario;
  Eigen::Matrix4d L1 = Eigen::Matrix4d::Zero();
  Eigen::Matrix4d L2 = Eigen::Matrix4d::Zero();
  double eps1 = 1.0;
  double eps2 = 1.0;
  double M1 = 0.0;  // the LMI's Lipschitz-type bounds, for the summary's max_lipschitz_ratio
  double M2 = 0.0;
};

/// One sample of the trajectory (for --csv and plots).
struct Sample {
  double t = 0.0;
  Eigen::Vector4d x1, x2, x1hat, x2hat, xd, e1, e2;
  Eigen::Vector4d u;  // (u1, tau_x, tau_y, tau_z)
  double Tm = 0.0;
};

struct Failure {
  double time = 0.0;
  std::string channel;  // "h", "phi", "theta", "psi", "v", "p", "q", "r" or "" (domain)
  std::string reason;   // e.g. "|e1| = 1 >= kb1 = 1 (Assumption 1)"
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
  double t_end = 0.0;
  int steps = 0;
  // blf: what stopped the run. quadratic: what stopped it (domain, non-finite value), else
  // the first bound violation, after which the run went on (bounds are measured, not enforced).
  std::optional<Failure> failure;
};

nlohmann::json to_json(const SimulationSummary& s);
/// Reads what to_json writes (src/summary_json.cpp); InputError with the pointer inside `j`.
SimulationSummary summary_from_json(const nlohmann::json& j);

/// Resolves the closed loop of `problem` (needs `controller` and `scenario`, 4 channels;
/// InputError otherwise) with the given 4x4 gains and the controller's eps1, eps2.
ClosedLoopSpec make_closed_loop_spec(const Problem& problem, const Eigen::MatrixXd& L1,
                                     const Eigen::MatrixXd& L2, double eps1, double eps2);

/// The reference of MODEL.md section 5 at time t with its closed-form derivatives:
/// xd_i = offset + amplitude sin(frequency t + phase).
struct ReferenceSample {
  Eigen::Vector4d xd = Eigen::Vector4d::Zero();
  Eigen::Vector4d xd_dot = Eigen::Vector4d::Zero();
  Eigen::Vector4d xd_ddot = Eigen::Vector4d::Zero();
};
ReferenceSample reference_at(const Scenario& scenario, double t);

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

/// Runs the closed loop over [0, scenario.horizon]. `on_sample`, if set, sees every accepted
/// step (and t = 0). Never throws for a failed run: the failure is in the summary.
SimulationSummary simulate(const ClosedLoopSpec& spec, const SimulationSettings& settings,
                           const std::function<void(const Sample&)>& on_sample = {});

}  // namespace helisynth
