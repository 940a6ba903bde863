// `narrate launch` as a user runs it: the commands it would start (--dry-run), the flags that
// override the file, and bad input (exit 2 with the file and line in the message).

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>

namespace {

using ::testing::HasSubstr;

const std::string kBin = NARRATE_BIN;
const std::string kSource = NARRATE_SOURCE_DIR;

struct Result {
  int code = -1;
  std::string out;  // stdout and stderr together
};

Result narrate(const std::string& args) {
  Result r;
  FILE* pipe = ::popen(
      ("env -u NARRATE_DOMAIN -u NARRATE_PARTITION '" + kBin + "' " + args + " 2>&1").c_str(), "r");
  if (!pipe) return r;
  std::array<char, 4096> buf{};
  while (const std::size_t n = std::fread(buf.data(), 1, buf.size(), pipe))
    r.out.append(buf.data(), n);
  const int status = ::pclose(pipe);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

TEST(LaunchCli, DryRunPrintsEveryNodesCommand) {
  const Result r = narrate("launch " + kSource +
                           "/components/launch/stack.yaml --dry-run --seed 7 --domain 3 "
                           "--partition test-part --json");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_THAT(r.out, HasSubstr("sim (episode): "));
  EXPECT_THAT(r.out, HasSubstr(" node sim --task stack --seed 7 --domain 3 --partition test-part "
                               "--json\n"));
  EXPECT_THAT(r.out,
              HasSubstr(" node language --task stack --llm offline --query 'stack all cubes "
                        "on top of the blue one' --seed 7 --domain 3 --partition test-part\n"));
  EXPECT_THAT(r.out,
              HasSubstr(" node mpc --task stack --seed 7 --domain 3 --partition test-part\n"));
  EXPECT_THAT(r.out,
              HasSubstr(" node tracker --task stack --seed 7 --domain 3 --partition test-part\n"));
}

TEST(LaunchCli, DefaultsComeFromTheFileAndAutoPartition) {
  const Result r = narrate("launch " + kSource + "/components/launch/steak.yaml --dry-run");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_THAT(r.out, HasSubstr(" node sim --task steak --seed 1 --domain 0 --partition narrate-"));
  // Only the episode node gives its verdict as JSON (the launch reads it to say how it ended).
  EXPECT_THAT(r.out, ::testing::ContainsRegex("sim \\(episode\\): [^\n]* --json\n"));
  EXPECT_THAT(r.out, ::testing::Not(::testing::ContainsRegex("mpc: [^\n]*--json")));
}

TEST(LaunchCli, BadFileIsExit2NamingFileAndLine) {
  const auto path = std::filesystem::temp_directory_path() /
                    ("narrate_launch_cli_" + std::to_string(::getpid()) + ".yaml");
  std::ofstream(path) << "nodes:\n  - name: sim\n    node: simulator\n    episode: true\n";
  const Result r = narrate("launch " + path.string());
  std::filesystem::remove(path);
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_THAT(r.out, HasSubstr(path.string() + ":3:11: nodes[0].node: unknown node kind"));
}

// The last line of what a launch printed.
std::string last_line(const std::string& out) {
  const auto end = out.find_last_not_of('\n');
  if (end == std::string::npos) return "";
  const auto start = out.rfind('\n', end);
  return out.substr(start == std::string::npos ? 0 : start + 1,
                    end - (start == std::string::npos ? 0 : start + 1) + 1);
}

TEST(LaunchCli, TheLastLineSaysInPlainWordsThatTheEpisodeSucceeded) {
  const Result r = narrate("launch " + kSource + "/components/launch/stack.yaml");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_THAT(last_line(r.out),
              ::testing::MatchesRegex("\\[launch\\] episode succeeded: stack, seed 1, [0-9.]+ s "
                                      "sim time; 4 participants stopped cleanly"));
  EXPECT_THAT(r.out, ::testing::Not(HasSubstr("before the episode ended")));
}

TEST(LaunchCli, TheLastLineSaysThatTheEpisodeFailedAndWhy) {
  // The same participants with a simulator that ends the episode after 1 s of sim time.
  const auto path = std::filesystem::temp_directory_path() /
                    ("narrate_launch_fail_" + std::to_string(::getpid()) + ".yaml");
  std::ofstream(path) << "nodes:\n"
                         "  - {name: sim, node: sim, episode: true,"
                         " args: [--task, stack, --time-limit, 1]}\n"
                         "  - {name: language, node: language, args: [--task, stack]}\n"
                         "  - {name: mpc, node: mpc, args: [--task, stack]}\n"
                         "  - {name: tracker, node: tracker, args: [--task, stack]}\n";
  const Result r = narrate("launch " + path.string() + " --seed 2");
  std::filesystem::remove(path);
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_THAT(last_line(r.out),
              ::testing::StartsWith("[launch] episode failed: stack, seed 2, 1.0 s sim time: "));
  EXPECT_THAT(last_line(r.out), HasSubstr("cube"));  // the judge's first reasons
  EXPECT_THAT(last_line(r.out), ::testing::EndsWith("; 4 participants stopped cleanly"));
}

TEST(LaunchCli, BadFlagsAreExit2) {
  const std::string stack = kSource + "/components/launch/stack.yaml";
  EXPECT_EQ(narrate("launch " + stack + " --dry-run --domain 999").code, 2);
  EXPECT_EQ(narrate("launch " + stack + " --dry-run --partition 'a*'").code, 2);
  EXPECT_EQ(narrate("launch /nonexistent.yaml").code, 2);
  EXPECT_EQ(narrate("launch").code, 2);
  EXPECT_EQ(narrate("launch --help").code, 0);
}

}  // namespace
