#pragma once
// The problem file: airframe, LMI data, controller, scenario, optional gains (MODEL.md 1-6).
#include <array>
#include <optional>
#include <string>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include "helisynth/json_io.hpp"

namespace helisynth {

/// airframe.limits: what the actuators can deliver. Every replay checks the physical thrust
/// thrust_min <= Tm <= thrust_max [N] and |tau_i| <= torque_i [N m] (kind "actuator").
struct ActuatorLimits {
  double thrust_min = 0.0;
  double thrust_max = 0.0;
  Eigen::Vector3d torque = Eigen::Vector3d::Zero();
};

/// Plant parameters of eq. (1): mass m [kg], gravity g [m/s^2], J = diag(inertia) [kg m^2].
struct Airframe {
  double mass = 0.0;
  double gravity = 9.81;
  Eigen::Vector3d inertia = Eigen::Vector3d::Zero();
  std::optional<ActuatorLimits> limits;
};

/// One LMI multiplier eps_i (i = 1..8): a fixed number, or a decision variable with hard
/// bounds min <= eps_i <= max (0 < min <= max).
struct EpsilonSpec {
  bool free = false;
  double value = 1.0;  // used when !free
  double min = 0.0;    // used when free
  double max = 0.0;
};

enum class Objective { Feasibility, MaxDecay, AnalyticCenter };

/// Which (1,5) block of LMI (31). MODEL.md prints Y^T; the derivation (see docs in lmi.hpp
/// and tests/test_lmi.cpp) needs Y. "corrected" is the default.
enum class LmiLayout { Corrected, AsPrinted };

/// Which LMI: Paper is (31) as the paper derives it, with f1(x1) = I inside V3' (it proves the
/// observer bound only at zero roll and pitch); Sound is MODEL.md 4b, (31) in the corrected
/// layout with the attitude kinematics f1 = I + Delta bounded by delta (blocks 11, 12).
enum class LmiForm { Paper, Sound };

/// How F = f2(x2) - f2(x2hat) enters (31): Norm bounds it by M2 (blocks 6 and 8, eps3 and
/// eps4); Polytopic writes F = D x2til with D in the product of the three row polytopes over the
/// rate box (MODEL.md 4c): one M block per vertex D_v (64), eps3 and eps4 unused.
enum class RateBound { Norm, Polytopic };

/// The multipliers: eps1..eps6 of (31), eps7, eps8 of the sound form's blocks 11, 12.
inline constexpr int kMaxEpsilon = 8;

struct LmiParams {
  double M1 = 0.0;  // Lipschitz-type bounds |F|^2 <= M1|x1til|^2 + M2|x2til|^2 (>= 0)
  double M2 = 0.0;
  // lmi.lipschitz: the body-rate box |p|, |q|, |r| <= rate_box (rad/s) over which M1 = 0 and
  // M2 were derived from the airframe (lipschitz.hpp); empty when the file gives M1, M2.
  std::optional<Eigen::Vector3d> rate_box;
  // lmi.lipschitz.attitude: |phi| <= attitude_box(0), |theta| <= attitude_box(1) (rad), over
  // which delta bounds |H(Omega) - I|_2 (MODEL.md 4b); empty without it.
  std::optional<Eigen::Vector2d> attitude_box;
  double delta = 0.0;  // sound form only: |Delta(x1)|_2 <= delta on the certified domain
  LmiForm form = LmiForm::Paper;
  RateBound rate_bound = RateBound::Norm;
  // Polytopic bound only: a_i of MODEL.md 4a in floating point (a1 = (Jyy - Jzz)/Jxx, ...) and
  // proven bounds on |fl(a_i) - a_i| for the airframe's inertia as written (problem.cpp).
  Eigen::Vector3d rate_coefficients = Eigen::Vector3d::Zero();
  Eigen::Vector3d rate_coefficient_error = Eigen::Vector3d::Zero();
  double decay_rate = 0.0;  // alpha >= 0: 2 alpha P added to the quadratic form of V3'
  std::array<EpsilonSpec, kMaxEpsilon> epsilon{};  // entries past epsilon_count() unused
  Objective objective = Objective::Feasibility;
  double radius = 1e9;   // feasp's feasibility radius: |x|_2 <= radius
  double margin = 1e-4;  // max-decay / analytic-center keep lambda_max(F_k) <= -margin
  int channels = 4;      // n; 4 for the helicopter, other n only for observer-only problems
  LmiLayout layout = LmiLayout::Corrected;
};

enum class Law { Blf, Quadratic };

/// Controller of MODEL.md section 5: gains k1, k2 > 0, bounds kb1 (on e1), kb2 (on e2).
struct ControllerParams {
  Law law = Law::Blf;
  double k1 = 0.0;
  double k2 = 0.0;
  Eigen::Vector4d kb1 = Eigen::Vector4d::Zero();
  Eigen::Vector4d kb2 = Eigen::Vector4d::Zero();
};

/// xd_i(t) = offset + amplitude * sin(frequency * t + phase).
struct ReferenceChannel {
  double offset = 0.0;
  double amplitude = 0.0;
  double frequency = 0.0;
  double phase = 0.0;
};

enum class ObserverInit { Zero, Alpha, Explicit };

/// scenario.plant: the simulated airframe's mass [kg] and principal inertias [kg m^2] when they
/// differ from `airframe` (which the controller and observer keep using).
struct PlantParams {
  double mass = 0.0;
  Eigen::Vector3d inertia = Eigen::Vector3d::Zero();
};

/// scenario.disturbance: a constant force on the altitude channel [N] and torque [N m] added
/// to the plant's input (eq. (1)); zero by default.
struct Disturbance {
  double force = 0.0;
  Eigen::Vector3d torque = Eigen::Vector3d::Zero();
};

struct Scenario {
  std::array<ReferenceChannel, 4> reference{};
  Eigen::Matrix<double, 8, 1> initial_state = Eigen::Matrix<double, 8, 1>::Zero();  // h,phi,theta,psi,v,p,q,r
  ObserverInit observer_init = ObserverInit::Zero;
  Eigen::Vector4d x1hat0 = Eigen::Vector4d::Zero();  // used when observer_init == Explicit
  Eigen::Vector4d x2hat0 = Eigen::Vector4d::Zero();
  double horizon = 20.0;
  double step = 1e-3;
  std::optional<PlantParams> plant;  // absent: the plant is `airframe`
  Disturbance disturbance;
};

struct Gains {
  Eigen::MatrixXd L1;
  Eigen::MatrixXd L2;
};

struct Problem {
  std::string name;
  std::string description;
  Airframe airframe;
  LmiParams lmi;
  std::optional<ControllerParams> controller;
  std::optional<Scenario> scenario;
  std::optional<Gains> gains;
  nlohmann::json document;  // the validated input document, as given (embedded in certificates)
};

/// Validates `doc` against schemas/problem.schema.json and the semantic rules, then converts.
/// Throws InputError naming the JSON pointer of the first offending value.
Problem problem_from_json(const nlohmann::json& doc);

/// Reads (read_json_file: regular file, size cap, no duplicate keys), validates and converts.
Problem load_problem_file(const std::string& path, const ReadLimits& limits = {});

/// Canonical serialisation: keys sorted, no whitespace, numbers in shortest round-trip form.
std::string canonical_serialisation(const nlohmann::json& doc);

/// Lower-case hex SHA-256 of canonical_serialisation(doc).
std::string problem_digest(const nlohmann::json& doc);

/// How many multipliers the form uses: 6 (paper) or 8 (sound).
int epsilon_count(const LmiParams& params);

/// Whether eps_{i+1} (0-based i) enters the form's LMI: i < epsilon_count, except eps3 and eps4
/// with the polytopic rate bound (written null there, in problem files and certificates).
bool epsilon_used(const LmiParams& params, int i);

const char* to_string(Objective);
const char* to_string(LmiForm);
const char* to_string(RateBound);
const char* to_string(Law);

}  // namespace helisynth
