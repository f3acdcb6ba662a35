#pragma once
// The command-line test fixture: a fresh temporary folder per test, files in it, and the built
// binary (HELISYNTH_BINARY) run with its stdout and stderr captured. Header-only: every test
// binary that includes it gets its own copy (tests are one executable per file).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

namespace helisynth::test {

/// The whole file (binary), "" when it cannot be read.
inline std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// A file of the source tree, by its path from the root (e.g. "problems/near-hover.json").
inline std::string source_path(const std::string& relative) {
  return std::string(HELISYNTH_SOURCE_DIR) + "/" + relative;
}

struct CliRun {
  int code = -1;  // the exit code, -1 when the process did not exit normally
  std::string out, err;
};

/// Runs the shell command `command`, its stdout captured in the file `out`, stderr in `err`.
inline CliRun run_shell(const std::string& command, const std::string& out, const std::string& err) {
  CliRun r;
  const int status = std::system((command + " >'" + out + "' 2>'" + err + "'").c_str());
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = slurp(out);
  r.err = slurp(err);
  return r;
}

/// Runs `HELISYNTH_BINARY args` (a shell fragment: quote paths that need it), its output
/// captured in `dir`/stdout and `dir`/stderr.
inline CliRun run_cli(const std::string& args, const std::string& dir) {
  return run_shell(std::string(HELISYNTH_BINARY) + " " + args, dir + "/stdout", dir + "/stderr");
}

/// Runs `HELISYNTH_BINARY args` with the test's own stdout and stderr; the exit code.
inline int run_status(const std::string& args) {
  const int status = std::system((std::string(HELISYNTH_BINARY) + " " + args).c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

/// A test with its own empty folder (removed afterwards), named after the suite and the test.
class CliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const ::testing::TestInfo* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = ::testing::TempDir() + "helisynth_" + info->test_suite_name() + "_" + std::to_string(getpid()) +
           "_" + info->name();
    std::filesystem::remove_all(dir_);
    ASSERT_TRUE(std::filesystem::create_directories(dir_));
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  std::string path(const std::string& name) const { return dir_ + "/" + name; }
  void write(const std::string& name, const nlohmann::json& j) const {
    std::ofstream(path(name)) << j.dump(2) << "\n";
  }
  void write_text(const std::string& name, const std::string& text) const {
    std::ofstream(path(name), std::ios::binary) << text;
  }
  nlohmann::json read(const std::string& name) const { return nlohmann::json::parse(slurp(path(name))); }
  CliRun run(const std::string& args) const { return run_cli(args, dir_); }

  std::string dir_;
};

}  // namespace helisynth::test
