// The options several subcommands share are defined once (src/cli/common_options.*): the same
// name, range and message everywhere (issue 20 item 3).
#include <gtest/gtest.h>

#include <string>
#include <utility>

#include "support/cli.hpp"

namespace helisynth {
namespace {

using test::CliRun;

class CommonOptions : public test::CliTest {};

const std::string kNearHover = test::source_path("problems/near-hover.json");

// --gap-tol's range is validate(SolverSettings)'s: > 0 and finite, with its reason.
TEST_F(CommonOptions, GapTolIsCheckedByValidateInEverySolvingCommand) {
  for (const std::string cmd : {"synth", "sweep", "frontier", "envelope", "tune"}) {
    const CliRun r = run(cmd + " " + kNearHover + " --gap-tol 0");
    EXPECT_EQ(r.code, 2) << cmd << ": " << r.err;
    EXPECT_NE(r.err.find("--gap-tol: must be a finite number > 0, got 0"), std::string::npos) << cmd << ": " << r.err;
  }
}

// sweep, tune, frontier and envelope take the solver options synth takes.
TEST_F(CommonOptions, SolverOptionsExistWhereverASolveRuns) {
  for (const std::string cmd : {"synth", "sweep", "frontier", "envelope", "tune"}) {
    const CliRun r = run(cmd + " --help");
    EXPECT_EQ(r.code, 0) << cmd;
    for (const std::string option : {"--gap-tol", "--no-reduce", "--linear-solver", "--verbose-ipopt", "--max-input-mb"})
      EXPECT_NE(r.out.find(option), std::string::npos) << cmd << " lacks " << option;
  }
  const CliRun r = run("frontier " + kNearHover + " --linear-solver cholesky");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("cholesky"), std::string::npos) << r.err;
}

// --max-input-mb has one range and one conversion: 1e-6 MiB (1 byte) refuses every bundled
// problem in every command that reads one, with the message of the file reader.
TEST_F(CommonOptions, MaxInputMbIsOneOptionWithOneMeaning) {
  for (const std::string cmd : {"synth", "sweep", "frontier", "envelope", "tune", "simulate", "verify"}) {
    const CliRun big = run(cmd + " " + kNearHover + " --max-input-mb 2e6");
    EXPECT_EQ(big.code, 2) << cmd;
    EXPECT_NE(big.err.find("--max-input-mb"), std::string::npos) << cmd << ": " << big.err;
  }
  for (const auto& [cmd, extra] : {std::pair<std::string, std::string>{"synth", ""}, {"frontier", "--scale lmi.M1"},
                                   {"envelope", ""}, {"tune", "--params lmi.M1 --bounds 0:1 -o x.json"}}) {
    const CliRun r = run(cmd + " " + kNearHover + " --max-input-mb 1e-6 " + extra);
    EXPECT_EQ(r.code, 2) << cmd << ": " << r.err;
    EXPECT_NE(r.err.find("over the input limit of 1 bytes"), std::string::npos) << cmd << ": " << r.err;
  }
}

// --rtol and --atol of the replay: simulate and tune refuse the same out-of-range value.
TEST_F(CommonOptions, ReplayTolerancesHaveOneRange) {
  for (const std::string& cmd : {"simulate " + kNearHover, "tune " + kNearHover + " --params lmi.M1 --bounds 0:1 -o " + path("t.json")}) {
    CliRun r = run(cmd + " --rtol 0.5");
    EXPECT_EQ(r.code, 2) << cmd << ": " << r.err;
    EXPECT_NE(r.err.find("--rtol"), std::string::npos) << r.err;
    r = run(cmd + " --atol 0");
    EXPECT_EQ(r.code, 2) << cmd << ": " << r.err;
  }
}

}  // namespace
}  // namespace helisynth
