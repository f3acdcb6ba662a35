// The top level of the command line (src/cli/main.cpp): only the subcommand a command line names
// is built, so each behaviour a user sees must be the one of the full set: --version, the top-level
// --help listing every subcommand, each subcommand's own --help, a misspelt subcommand refused, and
// a subcommand's name used as an argument of another one read as that argument.
#include <gtest/gtest.h>

#include <string>

#include "support/cli.hpp"

namespace helisynth {
namespace {

using test::CliRun;

class CommandLine : public test::CliTest {};

// The eleven of the README's command table.
const char* const kSubcommands[] = {"synth", "verify", "simulate", "export", "import", "frontier",
                                    "envelope", "tune", "sweep", "merge", "clear"};

TEST_F(CommandLine, VersionAndTheTopLevelHelpAreThoseOfTheFullSet) {
  CliRun r = run("--version");
  EXPECT_EQ(r.code, 0);
  EXPECT_EQ(r.out, std::string("helisynth ") + HELISYNTH_VERSION + "\n");
  r = run("--help");
  EXPECT_EQ(r.code, 0);
  for (const std::string name : kSubcommands) {
    EXPECT_NE(r.out.find("\n  " + name + " "), std::string::npos) << name << " missing from --help";
  }
}

TEST_F(CommandLine, EachSubcommandBuildsItsOwnHelpAndAMisspeltOneIsRefused) {
  for (const std::string name : kSubcommands) {
    const CliRun r = run(name + " --help");
    EXPECT_EQ(r.code, 0) << name;
    EXPECT_NE(r.out.find("Usage: helisynth " + name + " "), std::string::npos) << name << ": " << r.out.substr(0, 200);
  }
  CliRun r = run("synht problems/near-hover.json");
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_EQ(r.out, "");
  // A subcommand's name as another one's argument is that argument (a file named "synth").
  r = run("verify synth");
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("cannot read synth"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace helisynth
