#pragma once
// Certificate files (schemas/certificate.schema.json): what synth proved, with everything a
// sceptical verifier needs to re-prove it.
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "helisynth/closed_loop.hpp"
#include "helisynth/json_io.hpp"
#include "helisynth/lmi.hpp"
#include "helisynth/solve.hpp"

namespace helisynth {

/// Version 2 added the sound form (lmi_data.form, delta, attitude; replay.max_attitude_ratio).
/// Version 1 is still read, as the paper form.
inline constexpr int kCertificateFormatVersion = 2;

/// The LMI data the certificate was solved with: its form; M1, M2 (lmi.M1, lmi.M2, or derived
/// from the airframe over lmi.lipschitz's rate box); for the sound form delta (lmi.delta, or
/// derived over the attitude box).
struct LmiData {
  LmiForm form = LmiForm::Paper;
  double M1 = 0.0;
  double M2 = 0.0;
  double delta = 0.0;  // sound form only (written as null for the paper form)
  std::optional<Eigen::Vector3d> rates;
  std::optional<Eigen::Vector2d> attitude;
  RateBound rate_bound = RateBound::Norm;
  // Polytopic bound: the vertex blocks' names and six signed rate values (rate_vertices).
  std::vector<std::pair<std::string, std::array<double, 6>>> vertices;
};

/// The LMI data of `params`, as a certificate records it.
LmiData lmi_data_of(const LmiParams& params);

struct Certificate {
  int format_version = kCertificateFormatVersion;
  std::string tool_version;
  nlohmann::json problem;      // embedded problem document
  std::string problem_sha256;  // digest of its canonical serialisation
  SolveStatus status = SolveStatus::Inaccurate;
  Objective objective = Objective::Feasibility;
  double t = 0.0;
  double t_lower = 0.0;
  Decision decision;
  // An unused entry (eps3, eps4 of the polytopic bound) is NaN here and null in the file.
  int epsilon_count = 6;  // entries of decision.epsilon the file carries (the form's count)
  Gains gains;
  std::vector<std::string> block_names;
  std::vector<double> lambda_max;
  SolveInfo solver;
  std::vector<DualBlock> dual;             // infeasible only
  LmiData lmi_data;
  std::optional<SimulationSummary> replay;  // closed-loop summary when the problem has a scenario
};

/// The certificate of a solve: embedded problem and digest, variables, gains (feasible only),
/// block eigenvalues, solver facts, dual matrices; with `replay` and a feasible result on a
/// problem with controller and scenario, also the closed-loop summary with the certified
/// gains and eps1, eps2 (the problem's law, `replay_settings`), which verify re-runs and
/// compares.
Certificate make_certificate(const Problem& problem, const Lmi& lmi, Objective objective,
                             const SolveResult& result, bool replay = true,
                             const SimulationSettings& replay_settings = {});

nlohmann::json to_json(const Certificate& c);

/// The one reader of certificate files: validates `j` against schemas/certificate.schema.json,
/// then converts; InputError with the JSON pointer of the first offending value. Checks shapes
/// (n x n variables and gains, square Z_k), not values: that is verify's job.
/// certificate_from_json(to_json(c)) equals c in every field.
Certificate certificate_from_json(const nlohmann::json& j);

/// read_json_file + certificate_from_json.
Certificate load_certificate_file(const std::string& path, const ReadLimits& limits = {});

/// Writes `text` to `path` by the output policy of every writer (src/temp_file_guard.hpp): a
/// regular file or new path atomically (temporary file in the same folder, then rename), a
/// symbolic link through to its target, a character device or FIFO streamed to; anything else
/// is refused. Throws InputError("", reason) on failure; never leaves a partial file at `path`.
void write_file_atomically(const std::string& path, const std::string& text);

}  // namespace helisynth
