// helisynth clear: a clearance campaign (MODEL.md section 8) of a certificate's gains, or of a
// problem's fixed gains: N uniform draws of the uncertain quantities, each replayed, one record
// per sample in index order, the Clopper-Pearson bound; or, with --worst-case, an NLopt search
// for the worst point of the box, written as a problem file that simulate replays.
#include <unistd.h>

#include <cmath>
#include <iostream>
#include <limits>
#include <memory>
#include <optional>
#include <set>
#include <thread>

#include "cli/batch_output.hpp"
#include "cli/common_options.hpp"
#include "cli/commands.hpp"
#include "formats/format.hpp"
#include "formats/temp_file_guard.hpp"
#include "helisynth/campaign.hpp"
#include "helisynth/certificate.hpp"
#include "helisynth/error.hpp"
#include "helisynth/json.hpp"
#include "helisynth/sweep.hpp"

namespace helisynth::cli {
namespace {

using nlohmann::json;

struct ClearOptions {
  std::string source;
  std::vector<std::string> uncertain;
  std::optional<std::size_t> samples;
  std::optional<double> probability, confidence, beta;
  std::string seed;  // digits: parsed here (CLI11 would wrap -1 and saturate 2^64)
  unsigned jobs = 0;  // 0: every hardware thread
  std::string shard;
  bool resume = false;
  std::string output;
  std::string summary;
  std::optional<WorstCaseAlgorithm> worst_case;
  std::size_t evals = 200;
  std::size_t max_points = kDefaultMaxPoints;
  bool check = false;
  bool quiet = false;
  double max_input_mb = default_max_input_mb();
};

CampaignOptions campaign_options(const ClearOptions& o) {
  if (o.seed.empty()) throw InputError("", "clear: --seed S is required (the draws are reproducible from it)");
  if (o.confidence && o.beta) throw InputError("", "clear: give --confidence C or --beta B, not both");
  CampaignOptions c;
  c.seed = parse_seed(o.seed, "--seed");
  c.beta = o.beta ? *o.beta : o.confidence ? 1.0 - *o.confidence : 0.05;
  if (o.confidence && !(*o.confidence > 0.0 && *o.confidence < 1.0)) {
    throw InputError("", "--confidence must be in (0, 1)");
  }
  if (o.worst_case && (o.samples || o.probability)) {
    throw InputError("", "--worst-case searches the box with --evals replays: --samples and --probability do not apply");
  }
  if (o.samples && *o.samples < 1) throw InputError("", "--samples must be at least 1");
  if (!o.worst_case) {
    if (o.samples.has_value() == o.probability.has_value()) {
      throw InputError("", "clear: give --samples N, or --probability P with --confidence C (or --beta B)");
    }
    if (o.probability && !o.confidence && !o.beta) {
      throw InputError("", "clear: --probability needs the confidence it holds at (--confidence C or --beta B)");
    }
    c.samples = o.samples ? *o.samples : samples_for(*o.probability, c.beta);
    c.probability = o.probability;
    if (c.samples > o.max_points) throw InputError("", over_max_points("a campaign", c.samples, o.max_points));
  } else {
    c.samples = 1;
  }
  c.jobs = o.jobs ? o.jobs : std::max(1u, std::thread::hardware_concurrency());
  if (!o.shard.empty()) std::tie(c.shard_index, c.shard_count) = parse_shard(o.shard);
  return c;
}

std::vector<Uncertain> uncertain_of(const ClearOptions& o) {
  std::vector<Uncertain> out;
  for (const std::string& u : o.uncertain) out.push_back(parse_uncertain(u));
  return out;
}

int run_worst_case(const ClearOptions& o, const CampaignPlan& plan) {
  if (o.output.empty()) throw InputError("", "--worst-case: -o FILE (the worst point as a problem file) is required");
  if (o.resume || !o.shard.empty() || !o.summary.empty()) {
    throw InputError("", "--worst-case: --resume, --shard and --summary belong to a sampled campaign");
  }
  const WorstCase w = search_worst_case(plan, *o.worst_case, o.evals);
  write_file_atomically(o.output, w.problem.dump(2) + "\n");
  if (!o.quiet) {
    std::cerr << "clear --worst-case: " << w.evaluations << " replays; worst constraint ratio "
              << (std::isfinite(w.ratio) ? detail::num6(w.ratio) : std::string("inf")) << " at "
              << w.record.at("values").dump() << (w.ratio >= 1.0 ? " (a violation)" : " (every constraint held)")
              << "\n  written to " << o.output << " (gains embedded): " << w.problem.at("description").get<std::string>()
              << "\n  A search finds a point, it proves nothing about the rest of the box.\n";
  }
  return w.ratio >= 1.0 ? kExitNo : kExitOk;
}

// The summary of the whole output: the records emitted, and with --resume those already there.
CampaignSummary summary_of(const ClearOptions& o, const json& header, const CampaignTally& emitted, bool resumed) {
  if (!resumed) return emitted.finish();
  CampaignTally tally(header);
  LineReader in = LineReader::open(o.output, LineLimits{});
  std::string line;
  while (in.next(line)) {
    if (in.number() == 1 || line.empty()) continue;
    tally.add(parse_json_line(line, in));
  }
  return tally.finish();
}

int run_clear(const ClearOptions& o) {
  detail::check_outputs({{"-o", o.output}, {"--summary", o.summary}}, {{"source", o.source}});
  const CampaignPlan plan(load_campaign_source(o.source, input_limits(o.max_input_mb)), uncertain_of(o), campaign_options(o));
  // The nominal problem and the first sample must load: a key or range no sample accepts is
  // a usage error, not a file of error records.
  plan.spec_of(plan.document_at(plan.values(0)));
  if (o.check) {
    std::cout << "helisynth clear: " << plan.options().samples << " samples, " << plan.indices().size()
              << " in this shard, " << plan.draws_per_sample() << " draws each\n";
    return kExitOk;
  }
  if (o.worst_case) return run_worst_case(o, plan);
  if (o.resume && o.output.empty()) throw InputError("", "--resume needs -o OUT (the file to resume)");
  if (ends_with(o.output, ".csv")) throw InputError("", "-o " + o.output + ": a campaign is written as JSON Lines only");

  const json header = plan.header();
  ResumeTarget target;
  target.header = header;
  target.points = plan.options().samples;
  target.shard_index = plan.options().shard_index;
  target.shard_count = plan.options().shard_count;
  for (const Range& r : plan.ranges()) target.keys.push_back(r.key);
  target.point = [&plan](std::size_t i) { return plan.values(i); };
  std::set<std::size_t> done;
  const std::unique_ptr<LineWriter> out = open_batch_output(
      o.output, o.resume, header.dump() + "\n", [&](LineReader& in) { return scan_for_resume(in, target, false); },
      done);
  const std::vector<std::size_t> mine = plan.indices();
  std::vector<std::size_t> todo;
  for (const std::size_t i : mine) {
    if (!done.count(i)) todo.push_back(i);
  }
  CampaignTally emitted(header);
  {
    Progress progress(!o.quiet && ::isatty(STDERR_FILENO) == 1, mine.size(), mine.size() - todo.size(), "samples",
                      "violations");
    run_batch(plan, todo, [&](const json& record) {
      out->write(record.dump() + "\n");
      emitted.add(record);
      progress.add(!record.value("constraints_held", false));
    });
  }
  const CampaignSummary s = summary_of(o, header, emitted, o.resume && !done.empty());
  if (!o.quiet) std::cerr << summary_text(s);
  if (!o.summary.empty()) {
    json j = to_json(s);
    j["campaign_sha256"] = header.at("campaign_sha256");
    j["shard"] = header.at("shard");
    write_file_atomically(o.summary, j.dump(2) + "\n");
  }
  if (s.violations > 0) return kExitNo;
  return s.undecided > 0 ? kExitNumerical : kExitOk;
}

}  // namespace

void setup_clear(CLI::App& app, Runner& run) {
  auto o = std::make_shared<ClearOptions>();
  CLI::App* sub = app.add_subcommand(
      "clear",
      "A clearance campaign: replay CERT's gains (or a problem's `gains`) for N independent uniform draws of the\n"
      "--uncertain quantities (MODEL.md section 8: reproducible from --seed on any machine, shard by shard), one\n"
      "JSON Lines record per sample in index order after a header, and a summary (stderr, --summary FILE): the\n"
      "violations by kind and channel, the one-sided Clopper-Pearson bound on the violation probability at the\n"
      "stated confidence, the worst sample. The bound is a statement about the declared distribution, not a proof\n"
      "for every point of the box; samples with the plant off nominal or a disturbance are empirical.\n"
      "  helisynth clear cert.json --uncertain scenario.initial_state.1=-0.05:0.05 --samples 200 --seed 1 -o c.jsonl\n"
      "--worst-case ALGO --evals K: search the box for the largest worst constraint ratio instead, and write that\n"
      "point as a problem file (-o) that simulate replays as it is.\n"
      "Exit: 0 no sample violated a constraint, 1 at least one did (records and summary written), 2 bad input or\n"
      "usage, 3 none violated but a sample ended without a verdict. --worst-case: 0 the worst ratio < 1, 1 >= 1.");
  sub->add_option("source", o->source, "Certificate (feasible) or problem file with `gains`")->required();
  sub->add_option("--uncertain", o->uncertain,
                  "KEY=LO:HI or KEY=*LO:HI (factors of the nominal value), repeatable; KEY a dotted key into the\n"
                  "problem (scenario.initial_state.1, scenario.plant.mass, airframe.inertia); an array key draws\n"
                  "every element; draws are numbered over the options in this order")
      ->required()
      ->allow_extra_args(false);
  sub->add_option("--samples", o->samples, "N, the number of samples");
  sub->add_option("--probability", o->probability,
                  "P: draw the N whose zero violations bound the violation probability by P (with --confidence)");
  sub->add_option("--confidence", o->confidence, "C = 1 - beta of the bound (default 0.95)");
  sub->add_option("--beta", o->beta, "beta = 1 - C, instead of --confidence");
  sub->add_option("--seed", o->seed, "S, a decimal integer in [0, 2^64) (required)");
  sub->add_option("-j,--jobs", o->jobs, "Samples replayed in parallel (worker processes; default: all cores)")
      ->check(CLI::PositiveNumber);
  sub->add_option("--shard", o->shard, "I/K: run only the samples with index % K == I (merge joins the shards)");
  sub->add_flag("--resume", o->resume, "Skip the samples already in OUT (checked first, as sweep --resume)");
  sub->add_option("-o,--output", o->output, "Output JSON Lines (default stdout); with --worst-case the problem file");
  sub->add_option("--summary", o->summary, "Also write the summary as JSON to FILE");
  enum_option<WorstCaseAlgorithm>(sub->add_option_function<WorstCaseAlgorithm>(
      "--worst-case", [o](const WorstCaseAlgorithm& a) { o->worst_case = a; },
      "direct-l, crs2, isres or mlsl (a local polish after it): search the box for the worst point"));
  sub->add_option("--evals", o->evals, "K: replays the worst-case search may run, polish included")
      ->capture_default_str()
      ->check(CLI::Range(std::size_t{2}, std::size_t{100000000}));
  sub->add_option("--max-points", o->max_points, "Refuse a campaign of more samples than this")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  sub->add_flag("--check", o->check, "Check the source, keys and options and load sample 0; replay nothing");
  add_input_limit_option(sub, o->max_input_mb, "a certificate or problem file");
  sub->add_flag("-q,--quiet", o->quiet, "No summary or progress on stderr (errors still print)");
  sub->callback([o, &run]() { run = [o]() { return run_clear(*o); }; });
}

}  // namespace helisynth::cli
