#pragma once
// Clearance campaigns (MODEL.md section 8): N independent uniform draws of uncertain quantities
// of the embedded problem, each replayed with fixed gains, the violations counted and bounded
// (one-sided Clopper-Pearson), and a worst-case search over the same box.
//
//   campaign.hpp       the generator, the bound, the --uncertain grammar, the plan and its records
//   campaign_summary   (below) the summary of a campaign's records and its JSON
//   the worst-case search (NLopt) and the campaign check of verify are declared here as well.
#include <array>
#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include "helisynth/batch_plan.hpp"
#include "helisynth/closed_loop.hpp"
#include "helisynth/json.hpp"
#include "helisynth/json_io.hpp"
#include "helisynth/problem.hpp"
#include "helisynth/verify.hpp"

namespace helisynth {

// ------------------------------------------------------------------------------------------
// The generator of MODEL.md section 8 (campaign_draws.cpp, compiled with -ffp-contract=off)

/// Draws per sample at most: c = i * 65536 + k + 1 numbers the draws.
inline constexpr std::size_t kMaxDrawsPerSample = 65536;
/// Samples at most: i * 65536 stays below 2^64 with room (c must not wrap onto another sample).
inline constexpr std::uint64_t kMaxCampaignSamples = std::uint64_t{1} << 40;

/// z of draw k (0-based) of sample i (0-based): the c-th SplitMix64 output for `seed`,
/// c = i * 65536 + k + 1. k < kMaxDrawsPerSample.
std::uint64_t campaign_bits(std::uint64_t seed, std::uint64_t sample, std::uint64_t k);
/// U = (z >> 11) * 2^-53, uniform on [0, 1).
double campaign_uniform(std::uint64_t seed, std::uint64_t sample, std::uint64_t k);
/// w = (hi - lo) * U, then lo + w: separately rounded operations, no fused multiply-add.
double campaign_value(double lo, double hi, double U);

// ------------------------------------------------------------------------------------------
// The statistics of MODEL.md section 8 (campaign_stats.cpp)

/// One-sided Clopper-Pearson upper bound on the violation probability at confidence 1 - beta,
/// k violations among N samples: BetaInv(1 - beta; k + 1, N - k) (Boost.Math's ibeta_inv),
/// 1 - beta^(1/N) when k = 0, 1 when k = N. InputError unless 0 < beta < 1 and k <= N, N >= 1.
double clopper_pearson_upper(std::size_t violations, std::size_t samples, double beta);
/// The least N with N >= ln(beta) / ln(1 - p) (log1p(-p)): N samples without a violation bound
/// the violation probability by p at confidence 1 - beta. InputError unless 0 < p, beta < 1.
std::size_t samples_for(double p, double beta);

// ------------------------------------------------------------------------------------------
// What varies

/// One --uncertain KEY=LO:HI (absolute) or KEY=*LO:HI (factors of the nominal value).
struct Uncertain {
  std::string key;
  bool scaled = false;
  double lo = 0.0, hi = 0.0;
};
/// InputError naming the option on anything but KEY=LO:HI or KEY=*LO:HI with finite LO <= HI.
Uncertain parse_uncertain(const std::string& text);

/// A quantity's absolute range, element by element (one element for a number).
struct Range {
  std::string key;
  nlohmann::json::json_pointer pointer;
  bool array = false;
  std::vector<double> lo, hi;
};

// ------------------------------------------------------------------------------------------
// The plan

/// Where the gains come from: a certificate (its gains, solved eps1, eps2, and the integration
/// settings its replay records) or a problem with `gains` (its fixed eps1, eps2, the default
/// integration settings).
struct CampaignSource {
  nlohmann::json problem;   // the nominal problem document
  std::string digest;       // the certificate's problem_sha256, or the problem's digest
  std::string kind;         // "certificate" or "problem"
  Eigen::MatrixXd L1, L2;
  double eps1 = 1.0, eps2 = 1.0;
  SimulationSettings settings;
};
/// Reads a certificate (feasible, with gains) or a problem with gains and fixed eps1, eps2;
/// InputError naming the file and the field otherwise.
CampaignSource load_campaign_source(const std::string& path, const ReadLimits& limits = {});

struct CampaignOptions {
  std::uint64_t seed = 0;
  std::size_t samples = 0;
  double beta = 0.05;                                // the bound's confidence is 1 - beta
  std::optional<double> probability;                 // --probability: N was picked from it
  unsigned jobs = 1;
  std::size_t shard_index = 0, shard_count = 1;
};

/// The worst constraint ratio of one replay: the largest of every |e1|/kb1, |e2|/kb2, the
/// rate-box, attitude-box and actuator ratios (above 1 a violation); +inf for a run that left
/// the plant's domain, went non-finite or ended without a verdict; at least 1 for any other
/// failed run.
double worst_ratio(const SimulationSummary& summary);

class CampaignPlan : public BatchPlan {
 public:
  /// Resolves every key (numeric, problem_edit.hpp; a scenario.plant key on a problem without
  /// scenario.plant first copies the airframe's mass and inertia there), the ranges, and checks
  /// the options; InputError naming the option.
  CampaignPlan(CampaignSource source, std::vector<Uncertain> uncertain, CampaignOptions options);

  const CampaignSource& source() const { return source_; }
  const std::vector<Range>& ranges() const { return ranges_; }
  const CampaignOptions& options() const { return options_; }
  std::size_t draws_per_sample() const { return draws_; }

  /// The drawn values of sample `index`, one entry per key (a number, or an array).
  std::vector<nlohmann::json> values(std::size_t index) const;
  /// The problem document of sample `index` (the nominal one with the draws substituted).
  nlohmann::json sample_document(std::size_t index) const;
  /// The problem document of a point of the box (one value per key), for the worst-case search.
  nlohmann::json document_at(const std::vector<nlohmann::json>& values) const;
  /// The closed loop of a document with the source's gains; InputError for a bad document.
  ClosedLoopSpec spec_of(const nlohmann::json& document) const;
  /// The replay settings (the source's, with the problem's law).
  SimulationSettings settings_of(const ClosedLoopSpec& spec) const;
  /// The indices of this shard, ascending.
  std::vector<std::size_t> indices() const;
  /// {"helisynth_campaign": 1, "kind": "campaign", "campaign_sha256", "problem_sha256",
  /// "source", "points", "seed", "beta", "keys": [{key, lo, hi, scaled}], "integration", "shard"}.
  nlohmann::json header() const;
  /// The record of sample `index` (never throws: a bad document is a record with its error).
  nlohmann::json record(std::size_t index) const;

  // BatchPlan
  unsigned jobs() const override { return options_.jobs; }
  BatchRun run_point_record(std::size_t index, const Eigen::VectorXd& start) const override;
  nlohmann::json failed_record(std::size_t index, const std::string& error) const override;

 private:
  CampaignSource source_;
  std::vector<Range> ranges_;
  std::vector<bool> scaled_;
  std::vector<std::vector<double>> spec_;  // LO, HI as typed
  CampaignOptions options_;
  std::size_t draws_ = 0;
  std::shared_ptr<const SampleReference> sample_reference_;  // of the nominal scenario
};

/// The record of a replay: index, values, constraints_held, decided, failure, off_nominal,
/// worst_ratio (null for +inf), every max_*_ratio of the summary, steps, error (null).
nlohmann::json campaign_record(std::size_t index, const nlohmann::json& values, const SimulationSummary& s,
                               bool off_nominal);

// ------------------------------------------------------------------------------------------
// The summary of a campaign's records (campaign_summary.cpp)

struct CampaignSummary {
  std::size_t samples = 0;
  std::size_t violations = 0;  // samples whose constraints did not hold (decided)
  std::size_t undecided = 0;   // samples without a verdict (integration) or with an error
  std::size_t off_nominal = 0;
  std::map<std::string, std::size_t> by_kind;     // "constraint", "domain", ...
  std::map<std::string, std::size_t> by_channel;  // "constraint/phi", ...
  double beta = 0.05;
  double bound = 1.0;  // Clopper-Pearson upper bound on P(violation or no verdict)
  std::optional<std::size_t> worst_index;
  nlohmann::json worst = nullptr;  // the worst record
  std::string source_kind;
};

/// The summary accumulated one record at a time (a campaign of a million samples is not held).
class CampaignTally {
 public:
  explicit CampaignTally(const nlohmann::json& header);
  void add(const nlohmann::json& record);
  CampaignSummary finish() const;

 private:
  CampaignSummary s_;
  double worst_ = 0.0;
};

/// The summary of `records` (index order) of a campaign with `header`.
CampaignSummary summarise_campaign(const nlohmann::json& header, const std::vector<nlohmann::json>& records);
nlohmann::json to_json(const CampaignSummary& s);
/// The text for stderr, ending with summary_statement.
std::string summary_text(const CampaignSummary& s);
/// What the bound says and does not: the declared distribution, not a proof; off-nominal
/// samples (and fixed gains without a certificate) are empirical.
std::string summary_statement(const CampaignSummary& s);

// ------------------------------------------------------------------------------------------
// Worst-case search (campaign_worst.cpp)

enum class WorstCaseAlgorithm { DirectL, Crs2, Isres, Mlsl };

template <>
struct EnumNames<WorstCaseAlgorithm> {
  static constexpr std::array<std::pair<WorstCaseAlgorithm, const char*>, 4> table{{
      {WorstCaseAlgorithm::DirectL, "direct-l"},
      {WorstCaseAlgorithm::Crs2, "crs2"},
      {WorstCaseAlgorithm::Isres, "isres"},
      {WorstCaseAlgorithm::Mlsl, "mlsl"},
  }};
};

struct WorstCase {
  std::vector<nlohmann::json> values;  // one per key
  double ratio = 0.0;                  // its worst constraint ratio (+inf possible)
  std::size_t evaluations = 0;         // replays run, polish included
  nlohmann::json record;               // its campaign record (index 0)
  nlohmann::json problem;              // a problem file simulate replays as it is
};

/// Maximises worst_ratio over the box of `plan` with `evals` replays at most.
WorstCase search_worst_case(const CampaignPlan& plan, WorstCaseAlgorithm algorithm, std::size_t evals);

/// The problem document of `values` with the source's gains embedded, eps1 and eps2 fixed to
/// the source's values: `simulate FILE` replays it as it is (with the source's settings).
nlohmann::json replayable_problem(const CampaignPlan& plan, const std::vector<nlohmann::json>& values);

// ------------------------------------------------------------------------------------------
// verify --campaign (campaign_verify.cpp)

struct CampaignCheckOptions {
  std::optional<std::size_t> recheck;  // replay K records chosen by recheck_seed (default: all)
  std::uint64_t recheck_seed = 0;
  std::string summary;  // a --summary FILE to check against the records
  ReadLimits limits;    // of the certificate or problem file (verify --max-input-mb)
};

/// Re-derives the campaign in `campaign` from `source` (certificate, or problem with gains) and
/// its header's keys, seed and counts: the header must be the one they give, every record's
/// values the draws for its index, the chosen records equal to a new replay field by field, and
/// the summary file (if given) the summary of the records. InputError for an unreadable file.
Verdict verify_campaign(const std::string& source, const std::string& campaign, const CampaignCheckOptions& options);

}  // namespace helisynth
