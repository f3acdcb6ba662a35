// helisynth clear and verify --campaign, run as a user runs them: records against draws and
// replays computed here independently (the generator, set_key and simulate() in-process), -j 1
// against -j 2 and shards + merge, --resume, the exit codes, the sample count from
// --probability, and verify rejecting edited records, headers, summaries and draws.
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "helisynth/campaign.hpp"
#include "helisynth/certificate.hpp"
#include "helisynth/synthesise.hpp"
#include "helisynth/closed_loop.hpp"
#include "helisynth/json.hpp"
#include "helisynth/problem.hpp"
#include "helisynth/problem_edit.hpp"
#include "support/cli.hpp"

namespace helisynth {
namespace {

using nlohmann::json;

using test::CliRun;
using test::slurp;

std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    if (!line.empty()) out.push_back(line);
  }
  return out;
}

// The published gains' problem on a 2 s horizon, the attitude at its reference: fast replays.
json small_problem() {
  std::ifstream in(test::source_path("problems/paper-gains-replay.json"));
  json doc = json::parse(in);
  doc["scenario"]["horizon"] = 2;
  doc["scenario"]["step"] = 0.01;
  doc["scenario"]["initial_state"] = {5.5, 0, 0, 0, 0, 0, 0, 0};
  for (int c = 1; c < 4; ++c) doc["scenario"]["reference"][c] = json::object();
  return doc;
}

class CampaignCli : public test::CliTest {
 protected:
  void SetUp() override {
    test::CliTest::SetUp();
    write("p.json", small_problem());
  }
};

const std::string kKeys = " --uncertain scenario.initial_state.0=5.2:5.8 --uncertain scenario.initial_state.1=-0.05:0.05";

TEST_F(CampaignCli, RecordsAreTheDrawsOfSectionEightReplayedAsSimulateReplaysThem) {
  const CliRun r = run("clear " + path("p.json") + kKeys + " --samples 6 --seed 42 -j 1 -o " + path("c.jsonl"));
  ASSERT_EQ(r.code, 0) << r.err;
  const std::vector<std::string> l = lines(slurp(path("c.jsonl")));
  ASSERT_EQ(l.size(), 7u);
  const json header = json::parse(l[0]);
  EXPECT_EQ(header["kind"], "campaign");
  EXPECT_EQ(header["points"], 6);
  EXPECT_EQ(header["keys"][0]["lo"], 5.2);
  const Problem nominal = problem_from_json(small_problem());
  for (std::size_t i = 0; i < 6; ++i) {
    const json rec = json::parse(l[1 + i]);
    EXPECT_EQ(rec["index"], i);
    // Draw k = 0 and k = 1 of sample i, as MODEL.md writes them.
    const double h0 = 5.2 + (5.8 - 5.2) * (static_cast<double>(campaign_bits(42, i, 0) >> 11) * 0x1p-53);
    const double phi0 = -0.05 + (0.05 - -0.05) * (static_cast<double>(campaign_bits(42, i, 1) >> 11) * 0x1p-53);
    EXPECT_EQ(rec["values"]["scenario.initial_state.0"].get<double>(), h0);
    EXPECT_EQ(rec["values"]["scenario.initial_state.1"].get<double>(), phi0);
    // The replay of that problem, built here.
    json doc = small_problem();
    set_key(doc, "scenario.initial_state.0", h0);
    set_key(doc, "scenario.initial_state.1", phi0);
    const Problem p = problem_from_json(doc);
    const ClosedLoopSpec spec = make_closed_loop_spec(p, p.gains->L1, p.gains->L2, 1.0, 1.0);
    const SimulationSummary s = simulate(spec, SimulationSettings{});
    EXPECT_EQ(rec["constraints_held"], s.constraints_held);
    EXPECT_EQ(rec["max_e1_ratio"], json(s.max_e1_ratio));
    EXPECT_EQ(rec["max_e2_ratio"], json(s.max_e2_ratio));
    // |e1_h(0)| / kb1_h = |h0 - 6| / 1 is a lower bound of the worst ratio.
    EXPECT_GE(rec["worst_ratio"].get<double>(), std::abs(h0 - 6.0));
  }
  EXPECT_NE(r.err.find("not a proof"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("empirical"), std::string::npos) << r.err;  // gains from a problem
}

TEST_F(CampaignCli, OneAndTwoJobsAndShardsPlusMergeGiveIdenticalFiles) {
  const std::string base = "clear " + path("p.json") + kKeys + " --samples 9 --seed 7 -q";
  ASSERT_EQ(run(base + " -j 1 -o " + path("j1.jsonl")).code, 0);
  ASSERT_EQ(run(base + " -j 2 -o " + path("j2.jsonl")).code, 0);
  for (int s = 0; s < 3; ++s) {
    ASSERT_EQ(run(base + " --shard " + std::to_string(s) + "/3 -o " + path("s" + std::to_string(s) + ".jsonl")).code, 0);
  }
  ASSERT_EQ(run("merge " + path("s1.jsonl") + " " + path("s0.jsonl") + " " + path("s2.jsonl") + " -o " +
                path("m.jsonl")).code, 0);
  const std::string j1 = slurp(path("j1.jsonl"));
  EXPECT_EQ(lines(j1).size(), 10u);
  EXPECT_EQ(slurp(path("j2.jsonl")), j1);
  EXPECT_EQ(slurp(path("m.jsonl")), j1);

  // --resume after a cut: the same file.
  const std::vector<std::string> l = lines(j1);
  std::ofstream(path("r.jsonl")) << l[0] << "\n" << l[1] << "\n" << l[2] << "\n" << l[3].substr(0, 20);
  ASSERT_EQ(run(base + " --resume -o " + path("r.jsonl")).code, 0);
  EXPECT_EQ(slurp(path("r.jsonl")), j1);
  // A campaign with another seed is refused by --resume and by merge.
  ASSERT_EQ(run("clear " + path("p.json") + kKeys + " --samples 9 --seed 8 -q --shard 1/3 -o " + path("o.jsonl")).code, 0);
  CliRun r = run("merge " + path("s0.jsonl") + " " + path("o.jsonl") + " " + path("s2.jsonl"));
  EXPECT_EQ(r.code, 2);
  r = run(base + " --resume -o " + path("o.jsonl"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("another campaign"), std::string::npos) << r.err;
}

TEST_F(CampaignCli, MergeRefusesToMixACampaignAndASweep) {
  ASSERT_EQ(run("clear " + path("p.json") + kKeys + " --samples 2 --seed 7 -q --shard 0/2 -o " + path("c.jsonl")).code, 0);
  const json sweep_header = {{"helisynth_sweep", 1}, {"sweep_sha256", std::string(64, 'a')},
                             {"problem_sha256", "x"}, {"points", 2},
                             {"axes", {{{"key", "lmi.M1"}, {"values", {0.1, 0.2}}}}}, {"zip", false},
                             {"replay", false}, {"warm_block", 16}, {"shard", {1, 2}}};
  std::ofstream(path("s.jsonl")) << sweep_header.dump() << "\n" << R"({"index":1,"values":{"lmi.M1":0.2}})" << "\n";
  const CliRun r = run("merge " + path("c.jsonl") + " " + path("s.jsonl"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("do not mix"), std::string::npos) << r.err;
}

TEST_F(CampaignCli, ExitCodesAndTheSampleCountFromAProbability) {
  // h0 in [4.6, 5.4]: |e1_h(0)| = 6 - h0 >= kb1_h = 1 for h0 <= 5, Assumption 1 fails there. Seed
  // 22 draws no h0 in (4.97, 5.15), where the barrier makes the loop stiff (checked here).
  CliRun r = run("clear " + path("p.json") + " --uncertain scenario.initial_state.0=4.6:5.4 --samples 8 --seed 22 -o " +
                 path("v.jsonl") + " --summary " + path("v.summary.json"));
  EXPECT_EQ(r.code, 1) << r.err;
  std::size_t violated = 0;
  const std::vector<std::string> l = lines(slurp(path("v.jsonl")));
  ASSERT_EQ(l.size(), 9u);
  for (std::size_t i = 1; i < l.size(); ++i) {
    const json rec = json::parse(l[i]);
    const double h0 = 4.6 + (5.4 - 4.6) * campaign_uniform(22, i - 1, 0);
    ASSERT_TRUE(h0 <= 4.97 || h0 >= 5.15) << h0;
    EXPECT_EQ(rec["constraints_held"].get<bool>(), h0 > 5.0) << h0;
    if (h0 <= 5.0) {
      EXPECT_EQ(rec["failure"]["kind"], "assumption");
      EXPECT_EQ(rec["failure"]["channel"], "h");
      ++violated;
    }
  }
  const json summary = json::parse(slurp(path("v.summary.json")));
  EXPECT_EQ(violated, 4u);
  EXPECT_EQ(summary["violations"], violated);
  EXPECT_EQ(summary["by_channel"]["assumption/h"], violated);
  EXPECT_EQ(summary["bound"], clopper_pearson_upper(violated, 8, 0.05));
  EXPECT_NE(r.err.find("assumption/h: 4"), std::string::npos) << r.err;

  // ln(0.1) / ln(0.9) = 21.85...: 22 samples.
  r = run("clear " + path("p.json") + kKeys + " --probability 0.1 --confidence 0.9 --seed 1 -q -o " + path("n.jsonl"));
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(json::parse(lines(slurp(path("n.jsonl")))[0])["points"], 22);

  for (const std::string bad : {" --uncertain scenario.nothing=0:1 --samples 2 --seed 1",
                                " --uncertain scenario.initial_state.0=5.8:5.2 --samples 2 --seed 1",
                                " --uncertain scenario.initial_state.0=5.2:5.8 --samples 2",
                                " --uncertain scenario.initial_state.0=5.2:5.8 --samples 2 --probability 0.1 --seed 1",
                                " --uncertain scenario.initial_state.0=5.2:5.8 --probability 0.1 --seed 1",
                                " --uncertain scenario.initial_state.0=5.2:5.8 --samples 2 --seed -1",
                                " --uncertain scenario.initial_state.0=5.2:5.8 --samples 2 --seed 18446744073709551616",
                                " --uncertain scenario.initial_state.0=5.2:5.8 --samples 0 --seed 1",
                                " --uncertain scenario.initial_state.0=5.2:5.8 --samples 2 --seed 1 --confidence 1.5"}) {
    r = run("clear " + path("p.json") + bad + " -o " + path("bad.jsonl"));
    EXPECT_EQ(r.code, 2) << bad << "\n" << r.err;
    EXPECT_EQ(lines(r.err).size(), 1u) << r.err;
    EXPECT_FALSE(std::filesystem::exists(path("bad.jsonl"))) << bad;
  }
}

// The options clear shares with the other subcommands: --max-input-mb refuses a source file
// larger than the limit (the file's size is measured here), and a seed is decimal digits in
// [0, 2^64) for verify --recheck-seed as for clear --seed (CLI11 alone wrapped -1 to 2^64 - 1).
TEST_F(CampaignCli, InputLimitAndSeedsAreTheCommonOptions) {
  const double mb = static_cast<double>(std::filesystem::file_size(path("p.json"))) / 1048576.0;
  const std::string clear = "clear " + path("p.json") + kKeys + " --samples 2 --seed 1 -q -o " + path("c.jsonl");
  CliRun r = run(clear + " --max-input-mb " + std::to_string(mb * 0.5));
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_EQ(lines(r.err).size(), 1u) << r.err;
  EXPECT_NE(r.err.find("p.json"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(path("c.jsonl")));
  r = run(clear + " --max-input-mb " + std::to_string(mb * 2.0));
  ASSERT_EQ(r.code, 0) << r.err;

  const std::string verify = "verify --problem " + path("p.json") + " --campaign " + path("c.jsonl");
  r = run(verify + " --max-input-mb " + std::to_string(mb * 0.5));
  EXPECT_EQ(r.code, 2) << r.out << r.err;
  for (const std::string bad : {"-1", "18446744073709551616", "1e3"}) {
    r = run(verify + " --recheck 1 --recheck-seed '" + bad + "'");
    EXPECT_EQ(r.code, 2) << bad << "\n" << r.out << r.err;
    EXPECT_EQ(lines(r.err).size(), 1u) << r.err;
  }
  r = run(verify + " --recheck 1 --recheck-seed 18446744073709551615");
  EXPECT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_NE(r.err.find("--recheck-seed 18446744073709551615"), std::string::npos) << r.err;
  r = run("verify " + path("p.json") + " --recheck-seed 3");
  EXPECT_EQ(r.code, 2) << r.out << r.err;
}

TEST_F(CampaignCli, AScaledPlantKeyIsOffNominalAndSaysSo) {
  const CliRun r = run("clear " + path("p.json") + " --uncertain scenario.plant.mass=*0.9:1.1 --samples 3 --seed 5 -o " +
                       path("m.jsonl"));
  ASSERT_LE(r.code, 1) << r.err;
  const std::vector<std::string> l = lines(slurp(path("m.jsonl")));
  const json header = json::parse(l[0]);
  EXPECT_DOUBLE_EQ(header["keys"][0]["lo"].get<double>(), 8 * 0.9);
  EXPECT_DOUBLE_EQ(header["keys"][0]["hi"].get<double>(), 8 * 1.1);
  for (std::size_t i = 1; i < l.size(); ++i) EXPECT_EQ(json::parse(l[i])["off_nominal"], true);
}

TEST_F(CampaignCli, VerifyRejectsEditedRecordsHeadersSummariesAndDraws) {
  ASSERT_EQ(run("clear " + path("p.json") + kKeys + " --samples 5 --seed 11 -q -o " + path("c.jsonl") + " --summary " +
                path("s.json")).code, 0);
  CliRun r = run("verify --problem " + path("p.json") + " --campaign " + path("c.jsonl") + " --summary " + path("s.json"));
  EXPECT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("VALID"), std::string::npos);
  r = run("verify --problem " + path("p.json") + " --campaign " + path("c.jsonl") + " --recheck 2 --recheck-seed 9");
  EXPECT_EQ(r.code, 0) << r.out << r.err;

  const std::vector<std::string> l = lines(slurp(path("c.jsonl")));
  auto write = [&](const std::string& name, const json& header, std::size_t edit, const json& record) {
    std::ofstream out(path(name));
    out << header.dump() << "\n";
    for (std::size_t i = 1; i < l.size(); ++i) out << (i == edit ? record.dump() : l[i]) << "\n";
  };
  json rec = json::parse(l[3]);
  rec["worst_ratio"] = rec["worst_ratio"].get<double>() * 0.5;
  write("record.jsonl", json::parse(l[0]), 3, rec);
  r = run("verify --problem " + path("p.json") + " --campaign " + path("record.jsonl"));
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("worst_ratio"), std::string::npos) << r.out;

  json header = json::parse(l[0]);
  header["seed"] = 12;
  write("header.jsonl", header, 0, json());
  r = run("verify --problem " + path("p.json") + " --campaign " + path("header.jsonl"));
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("FAIL  header"), std::string::npos) << r.out;

  // A sample replayed correctly but not drawn as specified (its values and its replay edited
  // together are still refused: the draws are re-derived).
  rec = json::parse(l[2]);
  rec["values"]["scenario.initial_state.0"] = 5.5;
  write("draw.jsonl", json::parse(l[0]), 2, rec);
  r = run("verify --problem " + path("p.json") + " --campaign " + path("draw.jsonl"));
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("FAIL  draws"), std::string::npos) << r.out;

  json summary = json::parse(slurp(path("s.json")));
  summary["bound"] = 0.001;
  std::ofstream(path("s2.json")) << summary.dump();
  r = run("verify --problem " + path("p.json") + " --campaign " + path("c.jsonl") + " --summary " + path("s2.json"));
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("FAIL  summary"), std::string::npos) << r.out;
}

TEST_F(CampaignCli, ACertificatesGainsAndIntegrationAreWhatEachSampleReplays) {
  std::ifstream in(test::source_path("problems/near-hover.json"));
  json doc = json::parse(in);
  doc["scenario"]["horizon"] = 2;
  std::ofstream(path("nh.json")) << doc.dump(2);
  ASSERT_EQ(run("synth " + path("nh.json") + " -q -o " + path("nh.cert.json")).code, 0);
  const std::string keys = " --uncertain scenario.initial_state.1=-0.05:0.05 --uncertain airframe.inertia=*0.95:1.05";
  CliRun r = run("clear " + path("nh.cert.json") + keys + " --samples 4 --seed 3 -j 2 -o " + path("c.jsonl"));
  ASSERT_LE(r.code, 1) << r.err;
  const std::vector<std::string> l = lines(slurp(path("c.jsonl")));
  ASSERT_EQ(l.size(), 5u);
  EXPECT_EQ(json::parse(l[0])["source"], "certificate");
  const Certificate cert = load_certificate_file(path("nh.cert.json"));
  for (std::size_t i = 1; i < l.size(); ++i) {
    const json rec = json::parse(l[i]);
    json sample = doc;
    set_key(sample, "scenario.initial_state.1", rec["values"]["scenario.initial_state.1"]);
    sample["airframe"]["inertia"] = rec["values"]["airframe.inertia"];
    // An array key draws every element: three draws after the first key's one.
    for (std::size_t e = 0; e < 3; ++e) {
      const double nominal = doc["airframe"]["inertia"][e];
      EXPECT_EQ(rec["values"]["airframe.inertia"][e].get<double>(),
                nominal * 0.95 + (nominal * 1.05 - nominal * 0.95) * campaign_uniform(3, i - 1, 1 + e));
    }
    // synthesise.hpp's replay(): the certificate's gains, solved eps1, eps2, the problem's law.
    const SimulationSummary s = replay(problem_from_json(sample), cert, SimulationSettings{});
    EXPECT_EQ(rec["max_e1_ratio"], json(s.max_e1_ratio));
    EXPECT_EQ(rec["max_rate_ratio"], json(s.max_rate_ratio));
    EXPECT_EQ(rec["constraints_held"], s.constraints_held);
  }
  r = run("verify " + path("nh.cert.json") + " --campaign " + path("c.jsonl"));
  EXPECT_EQ(r.code, 0) << r.out << r.err;
  // Another certificate's campaign is refused (its digest is in the header).
  r = run("verify --problem " + path("p.json") + " --campaign " + path("c.jsonl"));
  EXPECT_EQ(r.code, 1) << r.out << r.err;
  EXPECT_NE(r.out.find("FAIL  header"), std::string::npos) << r.out;
}

// The worst ratio of the small problem replayed with h(0) = h0 (the attitude at its reference).
double ratio_at(double h0) {
  json doc = small_problem();
  doc["scenario"]["initial_state"][0] = h0;
  const Problem p = problem_from_json(doc);
  return worst_ratio(simulate(make_closed_loop_spec(p, p.gains->L1, p.gains->L2, 1.0, 1.0), SimulationSettings{}));
}

TEST_F(CampaignCli, WorstCaseFindsTheEndpointOfAMonotoneBoxAndItsProblemReplaysToTheSameRatio) {
  // Over h0 in [5.1, 5.9] the worst ratio falls as h0 rises (the altitude error starts at
  // 6 - h0 and the channel is decoupled from the attitude): checked here on a grid first.
  for (double h0 = 5.1; h0 < 5.85; h0 += 0.1) EXPECT_GT(ratio_at(h0), ratio_at(h0 + 0.1)) << h0;
  for (const std::string algorithm : {"direct-l", "crs2", "isres", "mlsl"}) {
    SCOPED_TRACE(algorithm);
    const CliRun r = run("clear " + path("p.json") + " --uncertain scenario.initial_state.0=5.1:5.9 --seed 1 " +
                         "--worst-case " + algorithm + " --evals 60 -o " + path("worst.json"));
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.err.find("60 replays"), std::string::npos) << r.err;
    const json worst = json::parse(slurp(path("worst.json")));
    const double h0 = worst["scenario"]["initial_state"][0];
    EXPECT_NEAR(h0, 5.1, 2e-3);
    // The written problem, loaded as simulate loads it, replays to the ratio the search reported.
    const Problem p = problem_from_json(worst);
    ASSERT_TRUE(p.gains.has_value());
    const ClosedLoopSpec spec =
        make_closed_loop_spec(p, p.gains->L1, p.gains->L2, p.lmi.epsilon[0].value, p.lmi.epsilon[1].value);
    const SimulationSummary s = simulate(spec, SimulationSettings{});
    EXPECT_EQ(worst_ratio(s), ratio_at(h0));
    EXPECT_NEAR(worst_ratio(s), ratio_at(5.1), 1e-2);
    char shown[32];
    std::snprintf(shown, sizeof shown, "%.6g", worst_ratio(s));
    EXPECT_NE(r.err.find(std::string("worst constraint ratio ") + shown), std::string::npos) << r.err;
    // simulate replays the file as it is.
    const CliRun sim = run("simulate " + path("worst.json") + " --json");
    ASSERT_EQ(sim.code, 0) << sim.err;
    EXPECT_EQ(json::parse(sim.out)["max_e1_ratio"], json(s.max_e1_ratio));
  }
}

}  // namespace
}  // namespace helisynth
