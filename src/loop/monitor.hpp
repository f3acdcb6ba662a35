#pragma once
// Internal: the observer of a run (Odeint's sense): checks each point of the trajectory
// against the plant's domain (MODEL.md 1), the bounds of section 5 and the certified rate box
// of section 4a, and keeps the summary's maxima.
#include <optional>

#include "loop/controller.hpp"

namespace helisynth::loop {

class Monitor {
 public:
  Monitor(const ClosedLoop& loop, SimulationSummary& summary) : loop_(loop), summary_(summary) {}

  /// What would be news at this point: the first thing wrong that ends the run, or (quadratic
  /// law) the first bound violation. Pure; integrators use it to locate a crossing.
  std::optional<Failure> inspect(double t, const LoopState& s, const Eval& ev, bool initial) const;

  /// Checks and records one point; returns false when the run must stop.
  bool check(double t, const LoopState& s, const Eval& ev, bool initial);
  /// The same with the point's inspect() result already in hand (it is not recomputed).
  bool check(double t, const LoopState& s, const Eval& ev, const std::optional<Failure>& issue);

  /// Ends the run without a verdict (the integrator gave up).
  void give_up(double t, const std::string& reason);

  void finish();

 private:
  void record(double t, const LoopState& s, const Eval& ev);

  const ClosedLoop& loop_;
  SimulationSummary& summary_;
  std::optional<Failure> stop_;
  std::optional<Failure> first_violation_;
  // The numerators of the summary's ratios at their peaks so far (finish() divides).
  Vec4 peak_e1_ = Vec4::Zero(), peak_e2_ = Vec4::Zero();  // |e1|, |e2|
  Vec3 peak_rate_ = Vec3::Zero();                          // max(|w|, |what|)
  std::optional<Eigen::Vector2d> peak_attitude_;           // |phi|, |theta|
  double peak_thrust_ = 0.0;                               // |Tm - centre of the thrust range|
  Vec3 peak_torque_ = Vec3::Zero();                        // |tau|
  bool actuator_seen_ = false;
};

}  // namespace helisynth::loop
