#pragma once
// Runs the narrate binary (path in the NARRATE_BIN definition of the test target) the way a user
// does, capturing stdout, stderr and the exit code.

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

namespace narrate::testing {

/// What one run of the binary printed and returned.
struct CliRun {
  int code = -1;
  std::string out, err;
};

/// A shell command line; stderr goes through a file named per process and call, since ctest
/// runs test cases in parallel.
inline CliRun run_command(const std::string& command) {
  static int calls = 0;
  const std::string err_path = ::testing::TempDir() + "narrate_cli_" + std::to_string(getpid()) +
                               "_" + std::to_string(++calls) + ".txt";
  CliRun r;
  FILE* p = popen((command + " 2>" + err_path).c_str(), "r");
  if (!p) return r;
  char buf[4096];
  std::size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) r.out.append(buf, n);
  const int status = pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  std::ifstream e(err_path);
  std::stringstream ss;
  ss << e.rdbuf();
  r.err = ss.str();
  std::remove(err_path.c_str());
  return r;
}

/// `narrate <args>`.
inline CliRun run_narrate(const std::string& args) {
  return run_command(std::string(NARRATE_BIN) + " " + args);
}

}  // namespace narrate::testing
