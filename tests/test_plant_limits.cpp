// scenario.plant, scenario.disturbance and airframe.limits (issue 16, item 1). Every expected
// number comes from an independent route: eq. (1) evaluated here by hand against central
// differences of the recorded trajectory, the controller's thrust formula of MODEL.md section 2,
// maxima taken over the recorded samples, and the first sample past a limit.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include <sys/wait.h>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include "helisynth/certificate.hpp"
#include "helisynth/closed_loop.hpp"
#include "helisynth/error.hpp"
#include "helisynth/json_io.hpp"
#include "helisynth/problem.hpp"
#include "helisynth/synthesise.hpp"
#include "helisynth/verify.hpp"

namespace helisynth {
namespace {

using nlohmann::json;
using Vec3 = Eigen::Vector3d;

std::string source_path(const std::string& rel) { return std::string(HELISYNTH_SOURCE_DIR) + "/" + rel; }

json paper_document(double horizon) {
  json doc = read_json_file(source_path("problems/paper-gains-replay.json"));
  doc["scenario"]["horizon"] = horizon;
  return doc;
}

struct Replay {
  SimulationSummary summary;
  std::vector<Sample> samples;
};

// The closed loop of a problem document with its own gains (dopri5, default tolerances).
Replay run(const json& doc) {
  const Problem p = problem_from_json(doc);
  const ClosedLoopSpec spec = make_closed_loop_spec(p, p.gains->L1, p.gains->L2, 1.0, 1.0);
  Replay r;
  r.summary = simulate(spec, SimulationSettings{}, [&r](const Sample& s) { r.samples.push_back(s); });
  return r;
}

// The plant's acceleration by eq. (1) with mass m, inertia J and the disturbance, by hand.
Eigen::Vector4d plant_acceleration(const Sample& s, double m, double g, const Vec3& J, double force,
                                   const Vec3& torque) {
  const double phi = s.x1(1), theta = s.x1(2);
  const double p = s.x2(1), q = s.x2(2), r = s.x2(3);
  Eigen::Vector4d a;
  a(0) = (std::cos(phi) * std::cos(theta) * s.Tm - m * g + force) / m;
  a(1) = (s.u(1) + torque(0) - (J(2) - J(1)) * q * r) / J(0);
  a(2) = (s.u(2) + torque(1) - (J(0) - J(2)) * p * r) / J(1);
  a(3) = (s.u(3) + torque(2) - (J(1) - J(0)) * p * q) / J(2);
  return a;
}

TEST(PlantLimits, OffNominalPlantIntegratesItsOwnMassInertiaAndDisturbance) {
  json doc = paper_document(2.0);
  const double m = 8.0, g = 9.81, mp = 9.6, force = 3.0;
  const Vec3 J(0.26, 0.35, 0.29), Jp(0.30, 0.40, 0.25), torque(0.02, -0.01, 0.03);
  doc["scenario"]["plant"] = {{"mass", mp}, {"inertia", {Jp(0), Jp(1), Jp(2)}}};
  doc["scenario"]["disturbance"] = {{"force", force}, {"torque", {torque(0), torque(1), torque(2)}}};
  const Replay r = run(doc);
  ASSERT_TRUE(r.summary.constraints_held) << r.summary.failure->reason;
  EXPECT_TRUE(r.summary.empirical);
  const double h = 5e-4;  // the scenario's sample step
  double worst_plant = 0, best_nominal = 1e300;
  for (std::size_t k = 200; k + 1 < r.samples.size(); k += 97) {
    const Sample& s = r.samples[k];
    // The controller turns u1 into thrust with the nominal mass (MODEL.md section 2).
    EXPECT_NEAR(s.Tm, (s.u(0) + m * g) / (std::cos(s.x1(1)) * std::cos(s.x1(2))), 1e-12 * std::abs(s.Tm));
    const Eigen::Vector4d fd = (r.samples[k + 1].x2 - r.samples[k - 1].x2) / (2 * h);
    worst_plant = std::max(worst_plant, (fd - plant_acceleration(s, mp, g, Jp, force, torque)).cwiseAbs().maxCoeff());
    best_nominal = std::min(best_nominal, std::abs(fd(0) - plant_acceleration(s, m, g, J, 0, Vec3::Zero())(0)));
  }
  // Central differences at h = 0.5 ms are good to about h^2 |x'''| / 6; the nominal plant's
  // vertical acceleration is off by about g (1 - m/mp) + force/m = 2 m/s^2 everywhere.
  EXPECT_LT(worst_plant, 1e-4);
  EXPECT_GT(best_nominal, 1.0);
}

TEST(PlantLimits, PlantEqualToAirframeIsBitForBitTheNominalRun) {
  const json nominal = paper_document(20.0);
  json same = nominal;
  same["scenario"]["plant"] = {{"mass", 8}, {"inertia", {0.26, 0.35, 0.29}}};
  same["scenario"]["disturbance"] = {{"force", 0}, {"torque", {0, 0, 0}}};
  const Replay a = run(nominal), b = run(same);
  ASSERT_EQ(a.samples.size(), b.samples.size());
  for (std::size_t k = 0; k < a.samples.size(); ++k) {
    const Sample &x = a.samples[k], &y = b.samples[k];
    ASSERT_TRUE(x.t == y.t && x.x1 == y.x1 && x.x2 == y.x2 && x.x1hat == y.x1hat && x.x2hat == y.x2hat &&
                x.u == y.u && x.Tm == y.Tm)
        << "sample " << k;
  }
  EXPECT_EQ(to_json(a.summary), to_json(b.summary));
  EXPECT_FALSE(b.summary.empirical);
  EXPECT_FALSE(to_json(b.summary).contains("empirical"));
  EXPECT_TRUE(to_json(b.summary).at("max_actuator_ratio").is_null());
}

json with_limits(json doc, double tmin, double tmax, const Vec3& torque) {
  doc["airframe"]["limits"] = {{"thrust", {tmin, tmax}}, {"torque", {torque(0), torque(1), torque(2)}}};
  return doc;
}

TEST(PlantLimits, ActuatorRatioIsTheMaximumOverTheTrajectory) {
  // The paper replay commands Tm from -96 N (t = 0) to 104 N, |tau| up to (3.7, 11.9, 23.7) N m.
  const double tmin = -150, tmax = 250;
  const Vec3 torque(5, 15, 30);
  const Replay r = run(with_limits(paper_document(20.0), tmin, tmax, torque));
  ASSERT_TRUE(r.summary.constraints_held) << r.summary.failure->reason;
  ASSERT_TRUE(r.summary.max_actuator_ratio);
  const double c = 0.5 * (tmin + tmax), half = 0.5 * (tmax - tmin);
  double thrust = 0;
  Vec3 tau = Vec3::Zero();
  for (const Sample& s : r.samples) {
    thrust = std::max(thrust, std::abs(s.Tm - c) / half);
    for (int i = 0; i < 3; ++i) tau(i) = std::max(tau(i), std::abs(s.u(1 + i)) / torque(i));
  }
  // The summary's maximum also runs over the integrator's own steps, which lie between samples.
  const ActuatorRatio& got = *r.summary.max_actuator_ratio;
  EXPECT_GE(got.thrust, thrust * (1 - 1e-12));
  EXPECT_LE(got.thrust, thrust * (1 + 1e-3));
  for (int i = 0; i < 3; ++i) {
    EXPECT_GE(got.torque(i), tau(i) * (1 - 1e-12));
    EXPECT_LE(got.torque(i), tau(i) * (1 + 1e-3));
  }
  const json j = to_json(r.summary).at("max_actuator_ratio");
  EXPECT_EQ(j.at("thrust").get<double>(), got.thrust);
  EXPECT_EQ(j.at("torque").size(), 3u);
  const SimulationSummary back = summary_from_json(to_json(r.summary));
  ASSERT_TRUE(back.max_actuator_ratio);
  EXPECT_EQ(back.max_actuator_ratio->torque, got.torque);
}

// Where the unlimited run first crosses `exceeds`, the limited one stops: at a time between
// the last sample inside and the first outside (the limit does not change the dynamics).
template <class Exceeds>
void expect_stop_at_first_crossing(const json& unlimited, const json& limited, const Exceeds& exceeds,
                                   const std::string& channel) {
  const Replay free_run = run(unlimited);
  std::size_t k = 0;
  while (k < free_run.samples.size() && !exceeds(free_run.samples[k])) ++k;
  ASSERT_LT(k, free_run.samples.size());
  ASSERT_GT(k, 0u);
  const Replay r = run(limited);
  ASSERT_TRUE(r.summary.failure);
  EXPECT_FALSE(r.summary.constraints_held);
  EXPECT_EQ(r.summary.failure->kind, FailureKind::Actuator);
  EXPECT_EQ(r.summary.failure->channel, channel);
  EXPECT_GT(r.summary.failure->time, free_run.samples[k - 1].t);
  EXPECT_LE(r.summary.failure->time, free_run.samples[k].t);
  EXPECT_EQ(to_json(r.summary).at("failure").at("kind"), "actuator");
}

TEST(PlantLimits, ThrustAndTorqueLimitsStopTheRunWhereTheyAreFirstCrossed) {
  const json doc = paper_document(20.0);
  const Replay free_run = run(doc);
  double peak = -1e300;
  for (const Sample& s : free_run.samples) peak = std::max(peak, s.Tm);
  const double tm0 = free_run.samples.front().Tm;
  ASSERT_GT(peak, tm0);
  const double tmax = 0.5 * (tm0 + peak);  // crossed after t = 0
  expect_stop_at_first_crossing(doc, with_limits(doc, -1e4, tmax, Vec3(100, 100, 100)),
                                [tmax](const Sample& s) { return s.Tm > tmax; }, "thrust");
  // A torque limit below what the controller commands at t = 0 stops the run there.
  const double tau_z0 = std::abs(free_run.samples.front().u(3));
  const Replay r = run(with_limits(doc, -1e4, 1e4, Vec3(100, 100, 0.9 * tau_z0)));
  ASSERT_TRUE(r.summary.failure);
  EXPECT_EQ(r.summary.failure->kind, FailureKind::Actuator);
  EXPECT_EQ(r.summary.failure->channel, "tau_z");
  EXPECT_EQ(r.summary.failure->time, 0.0);
  EXPECT_NEAR(r.summary.max_actuator_ratio->torque(2), 1 / 0.9, 1e-12);
}

// The certified near-hover design is VALID; the same design under a thrust limit below what
// its replay commands is no longer (synth's replay fails, verify rejects the certificate).
TEST(PlantLimits, CertifiedDesignOverItsThrustLimitIsNotValid) {
  const json doc = read_json_file(source_path("problems/near-hover.json"));
  const Synthesis nominal = synthesise(problem_from_json(doc));
  ASSERT_TRUE(nominal.certificate.replay && nominal.certificate.replay->constraints_held);
  EXPECT_TRUE(verify_certificate(to_json(nominal.certificate), VerifyOptions{}).valid);
  // The thrust its replay commands, sample by sample (the certificate's gains and eps1, eps2).
  const Problem problem = problem_from_json(doc);
  const Certificate& c = nominal.certificate;
  double peak = -1e300;
  const SimulationSummary again =
      simulate(make_closed_loop_spec(problem, c.gains.L1, c.gains.L2, c.decision.epsilon[0], c.decision.epsilon[1]),
               SimulationSettings{}, [&peak](const Sample& s) { peak = std::max(peak, s.Tm); });
  ASSERT_TRUE(again.constraints_held);
  const double hover = 8.0 * 9.81;
  ASSERT_GT(peak, hover);
  const json limited = with_limits(doc, 0, 0.5 * (hover + peak), Vec3(100, 100, 100));
  const Synthesis s = synthesise(problem_from_json(limited));
  ASSERT_TRUE(s.certificate.replay);
  EXPECT_FALSE(s.certificate.replay->constraints_held);
  ASSERT_TRUE(s.certificate.replay->failure);
  EXPECT_EQ(s.certificate.replay->failure->kind, FailureKind::Actuator);
  const Verdict v = verify_certificate(to_json(s.certificate), VerifyOptions{});
  EXPECT_FALSE(v.valid);
  bool replay_named = false;
  for (const Check& c : v.checks) {
    if (c.name == "replay") replay_named = !c.passed && c.detail.find("actuator limit") != std::string::npos;
  }
  EXPECT_TRUE(replay_named);
}

TEST(PlantLimits, OffNominalCertificateSaysItsReplayIsEmpirical) {
  json doc = read_json_file(source_path("problems/near-hover.json"));
  doc["scenario"]["disturbance"] = {{"torque", {0.001, 0, 0}}};
  const Synthesis s = synthesise(problem_from_json(doc));
  ASSERT_TRUE(s.certificate.replay);
  EXPECT_TRUE(s.certificate.replay->empirical);
  const json cert = to_json(s.certificate);
  EXPECT_EQ(cert.at("replay").at("empirical"), true);
  const Verdict v = verify_certificate(cert, VerifyOptions{});
  for (const Check& c : v.checks) {
    if (c.name == "claim") EXPECT_NE(c.detail.find("the proof does not cover it"), std::string::npos) << c.detail;
    if (c.name == "replay") EXPECT_NE(c.detail.find("empirical"), std::string::npos) << c.detail;
  }
  // The replay comparison includes the new fields: an edited one is caught.
  json edited = cert;
  edited["replay"].erase("empirical");
  EXPECT_FALSE(verify_certificate(edited, VerifyOptions{}).valid);
}

struct BadInput {
  const char* pointer;  // where the bad value goes (a JSON pointer into the document)
  json value;
  const char* path;     // the path the error must name
  const char* reason;   // a phrase the error must contain
};

TEST(PlantLimits, BadInputsNameTheirPath) {
  const std::vector<BadInput> cases = {
      {"/scenario/plant", {{"mass", 0}, {"inertia", {1, 1, 1}}}, "/scenario/plant/mass", "0"},
      {"/scenario/plant", {{"mass", 2}, {"inertia", {1, -1, 1}}}, "/scenario/plant/inertia/1", "-1"},
      {"/scenario/plant", {{"mass", 2}}, "/scenario/plant", "inertia"},
      {"/scenario/disturbance", {{"force", "up"}}, "/scenario/disturbance/force", "number"},
      {"/scenario/disturbance", {{"torque", {1, 2}}}, "/scenario/disturbance/torque", "3"},
      {"/airframe/limits", {{"thrust", {100, 100}}, {"torque", {1, 1, 1}}}, "/airframe/limits/thrust/0", "< max"},
      {"/airframe/limits", {{"thrust", {200, 100}}, {"torque", {1, 1, 1}}}, "/airframe/limits/thrust/0", "< max"},
      {"/airframe/limits", {{"thrust", {0, 100}}, {"torque", {1, 0, 1}}}, "/airframe/limits/torque/1", "0"},
      {"/airframe/limits", {{"thrust", {0, 100}}}, "/airframe/limits", "torque"},
      {"/airframe/limits", {{"thrust", {0, 100}}, {"torque", {1, 1, 1}}, {"force", 1}}, "/airframe/limits/force", "unknown key"},
  };
  for (const BadInput& c : cases) {
    json doc = paper_document(2.0);
    doc[json::json_pointer(c.pointer)] = c.value;
    try {
      (void)problem_from_json(doc);
      ADD_FAILURE() << c.pointer << " = " << c.value.dump() << " was accepted";
    } catch (const InputError& e) {
      EXPECT_EQ(e.path(), c.path) << e.what();
      EXPECT_NE(std::string(e.what()).find(c.reason), std::string::npos) << e.what();
    }
  }
}

// A spec built by hand (not from a problem) is checked by simulate itself.
TEST(PlantLimits, SimulateRejectsAHandBuiltSpecWithBadPlantOrLimits) {
  const Problem p = problem_from_json(paper_document(1.0));
  ClosedLoopSpec spec = make_closed_loop_spec(p, p.gains->L1, p.gains->L2, 1.0, 1.0);
  ClosedLoopSpec bad = spec;
  bad.plant.mass = -1;
  EXPECT_THROW(simulate(bad, SimulationSettings{}), InputError);
  bad = spec;
  bad.disturbance.force = std::nan("");
  EXPECT_THROW(simulate(bad, SimulationSettings{}), InputError);
  bad = spec;
  bad.limits = ActuatorLimits{10, 5, Vec3::Ones()};
  EXPECT_THROW(simulate(bad, SimulationSettings{}), InputError);
}

#ifdef HELISYNTH_BINARY
TEST(PlantLimits, CliExitsTwoOnABadLimit) {
  const std::string dir = ::testing::TempDir();
  json doc = paper_document(1.0);
  doc["airframe"]["limits"] = {{"thrust", {0, 100}}, {"torque", {1, 1, 0}}};
  const std::string file = dir + "/bad-limits.json", err = dir + "/bad-limits.err";
  std::ofstream(file) << doc.dump();
  const int status = std::system((std::string(HELISYNTH_BINARY) + " simulate " + file + " 2>" + err).c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 2);
  const json text = read_json_file(file);  // the input is untouched
  EXPECT_EQ(text, doc);
}
#endif

}  // namespace
}  // namespace helisynth
