// Launch files: the shipped ones parse; every kind of mistake is an InputError that names the
// file, the line and the key; settings resolve flag > environment > file > default.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdlib>

#include "narrate/core/error.hpp"
#include "narrate/launch/launch.hpp"

namespace {

using narrate::InputError;
using narrate::launch::LaunchFile;
using narrate::launch::NodeKind;
using narrate::launch::parse_launch_yaml;
using ::testing::HasSubstr;

const std::string kSource = NARRATE_SOURCE_DIR;

// The message of the InputError that parsing `text` throws ("" when it parses).
std::string error_of(const std::string& text) {
  try {
    parse_launch_yaml(text, "bad.yaml");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

const char* kGood = R"(domain: 7
partition: my-run
seed: 4
nodes:
  - name: sim
    node: sim
    args: ["--task", "stack"]
    episode: true
  - name: lang
    node: language
    args: [--task, stack, --query, "stack all cubes"]
  - {name: mpc, node: mpc}
)";

TEST(LaunchFile, ParsesEveryKey) {
  const LaunchFile f = parse_launch_yaml(kGood, "good.yaml");
  EXPECT_EQ(f.path, "good.yaml");
  EXPECT_EQ(f.domain, 7);
  EXPECT_EQ(f.partition, "my-run");
  EXPECT_EQ(f.seed, 4);
  ASSERT_EQ(f.nodes.size(), 3u);
  EXPECT_EQ(f.nodes[0].name, "sim");
  EXPECT_EQ(f.nodes[0].kind, NodeKind::Sim);
  EXPECT_TRUE(f.nodes[0].episode);
  EXPECT_EQ(f.nodes[0].line, 5);
  EXPECT_EQ(f.nodes[1].kind, NodeKind::Language);
  EXPECT_EQ(f.nodes[1].args,
            (std::vector<std::string>{"--task", "stack", "--query", "stack all cubes"}));
  EXPECT_FALSE(f.nodes[1].episode);
  EXPECT_TRUE(f.nodes[2].args.empty());
  EXPECT_EQ(&f.episode_node(), &f.nodes[0]);
}

TEST(LaunchFile, OptionalKeysMayBeAbsent) {
  const LaunchFile f = parse_launch_yaml("nodes:\n  - {name: s, node: sim, episode: true}\n", "x");
  EXPECT_FALSE(f.domain);
  EXPECT_FALSE(f.partition);
  EXPECT_FALSE(f.seed);
}

TEST(LaunchFile, ShippedFilesParse) {
  for (const char* name : {"stack", "steak"}) {
    SCOPED_TRACE(name);
    const LaunchFile f =
        narrate::launch::load_launch_file(kSource + "/components/launch/" + name + ".yaml");
    std::vector<NodeKind> kinds;
    for (const auto& n : f.nodes) kinds.push_back(n.kind);
    EXPECT_EQ(kinds, (std::vector<NodeKind>{NodeKind::Sim, NodeKind::Language, NodeKind::Mpc,
                                            NodeKind::Tracker}));
    EXPECT_EQ(f.episode_node().kind, NodeKind::Sim);
    for (const auto& n : f.nodes) {
      ASSERT_GE(n.args.size(), 2u);
      EXPECT_EQ(n.args[0], "--task");
      EXPECT_EQ(n.args[1], name);
    }
    EXPECT_THAT(f.nodes[1].args, ::testing::Contains("offline"));
  }
}

TEST(LaunchFile, ShippedRobotFilesParse) {
  // The robot on its own clock, and the mock robot in the simulator's place.
  const LaunchFile hw =
      narrate::launch::load_launch_file(kSource + "/components/launch/stack_hardware.yaml");
  EXPECT_EQ(hw.episode_node().kind, NodeKind::Sim);
  EXPECT_THAT(hw.episode_node().args, ::testing::Contains("--hardware"));
  const LaunchFile mock =
      narrate::launch::load_launch_file(kSource + "/components/launch/mock_robot.yaml");
  EXPECT_EQ(mock.episode_node().kind, NodeKind::Robot);
  EXPECT_THAT(mock.episode_node().args, ::testing::Contains("mock"));
  std::vector<NodeKind> kinds;
  for (const auto& n : mock.nodes) kinds.push_back(n.kind);
  EXPECT_EQ(kinds, (std::vector<NodeKind>{NodeKind::Robot, NodeKind::Language, NodeKind::Mpc,
                                          NodeKind::Tracker}));
  EXPECT_THAT(mock.nodes[1].args, ::testing::Contains("prompts/plans/mock_reach.json"));
}

TEST(LaunchFile, ShippedPerceptionFilesParse) {
  for (const char* name : {"stack", "steak"}) {
    SCOPED_TRACE(name);
    const LaunchFile f = narrate::launch::load_launch_file(kSource + "/components/launch/" + name +
                                                           "_perception.yaml");
    std::vector<NodeKind> kinds;
    for (const auto& n : f.nodes) kinds.push_back(n.kind);
    EXPECT_EQ(kinds, (std::vector<NodeKind>{NodeKind::Sim, NodeKind::Camera, NodeKind::Camera,
                                            NodeKind::Perception, NodeKind::Language, NodeKind::Mpc,
                                            NodeKind::Tracker}));
    EXPECT_EQ(f.episode_node().kind, NodeKind::Sim);
    for (const auto& n : f.nodes) {
      ASSERT_GE(n.args.size(), 2u);
      EXPECT_EQ(n.args[0], "--task");
      EXPECT_EQ(n.args[1], name);
    }
    EXPECT_THAT(f.nodes[1].args, ::testing::Contains("front"));
    EXPECT_THAT(f.nodes[2].args, ::testing::Contains("side"));
    EXPECT_THAT(f.nodes[4].args, ::testing::Contains("estimated"));
    EXPECT_THAT(f.nodes[5].args, ::testing::Contains("estimated"));
    EXPECT_EQ(to_string(NodeKind::Camera), "camera");
    EXPECT_EQ(narrate::launch::parse_node_kind("perception"), NodeKind::Perception);
    EXPECT_EQ(narrate::launch::parse_node_kind("robot"), NodeKind::Robot);
  }
}

// One bad file: what the message must contain.
struct BadCase {
  const char* what;
  const char* text;
  std::vector<const char*> expected;
};

TEST(LaunchFile, BadFilesNameFileLineAndKey) {
  const std::vector<BadCase> cases = {
      {"unknown top-level key", "seed: 1\nnodez: []\n", {"bad.yaml:2:1:", "nodez", "unknown key"}},
      {"unknown node key",
       "nodes:\n  - name: sim\n    node: sim\n    episode: true\n    arg: [x]\n",
       {"bad.yaml:5:5:", "nodes[0].arg", "unknown key", "allowed: name, node, args, episode"}},
      {"missing name",
       "nodes:\n  - node: sim\n    episode: true\n",
       {"bad.yaml:2:5:", "nodes[0]", "missing key \"name\""}},
      {"missing node kind",
       "nodes:\n  - name: sim\n    episode: true\n",
       {"bad.yaml:2:5:", "nodes[0]", "missing key \"node\""}},
      {"duplicate name",
       "nodes:\n  - {name: a, node: sim, episode: true}\n  - {name: a, node: mpc}\n",
       {"bad.yaml:3:12:", "nodes[1].name", "duplicate name \"a\"", "first on line 2"}},
      {"unknown kind",
       "nodes:\n  - name: cam\n    node: webcam\n    episode: true\n",
       {"bad.yaml:3:11:", "nodes[0].node", "unknown node kind \"webcam\"",
        "sim, robot, language, mpc, tracker, camera, perception"}},
      {"no episode node",
       "nodes:\n  - {name: a, node: sim}\n  - {name: b, node: mpc}\n",
       {"bad.yaml:2:3:", "nodes:", "exactly one"}},
      {"two episode nodes",
       "nodes:\n  - {name: a, node: sim, episode: true}\n  - {name: b, node: mpc, episode: true}\n",
       {"bad.yaml:3:35:", "nodes[1].episode", "\"a\" (line 2) is already the episode node"}},
      {"seed not an integer",
       "seed: one\nnodes:\n  - {name: a, node: sim, episode: true}\n",
       {"bad.yaml:1:7:", "seed", "expected an integer", "\"one\""}},
      {"quoted domain",
       "domain: \"3\"\nnodes:\n  - {name: a, node: sim, episode: true}\n",
       {"bad.yaml:1:9:", "domain", "expected an integer"}},
      {"domain out of range",
       "domain: 300\nnodes:\n  - {name: a, node: sim, episode: true}\n",
       {"bad.yaml:1:9:", "domain", "out of range [0, 232]"}},
      {"args not a list",
       "nodes:\n  - {name: a, node: sim, episode: true, args: --json}\n",
       {"bad.yaml:2:47:", "nodes[0].args", "expected a list"}},
      {"args entry a mapping",
       "nodes:\n  - name: a\n    node: sim\n    episode: true\n    args: [--task, {x: 1}]\n",
       {"bad.yaml:5:20:", "nodes[0].args[1]", "expected a string"}},
      {"episode not a boolean",
       "nodes:\n  - {name: a, node: sim, episode: 1}\n",
       {"bad.yaml:2:35:", "nodes[0].episode", "expected true or false"}},
      {"shared flag in args",
       "nodes:\n  - name: a\n    node: sim\n    episode: true\n    args: [--seed, 3]\n",
       {"bad.yaml:5:12:", "nodes[0].args[0]", "--seed is set for every node"}},
      {"bad name",
       "nodes:\n  - {name: \"my sim\", node: sim, episode: true}\n",
       {"bad.yaml:2:12:", "nodes[0].name", "letters, digits"}},
      {"wildcard partition",
       "partition: \"run*\"\nnodes:\n  - {name: a, node: sim, episode: true}\n",
       {"bad.yaml:1:12:", "partition", "no wildcards"}},
      {"duplicate key",
       "seed: 1\nseed: 2\nnodes:\n  - {name: a, node: sim, episode: true}\n",
       {"bad.yaml:2:1:", "seed", "duplicate key"}},
      {"nodes empty", "nodes: []\n", {"bad.yaml:1:8:", "nodes", "non-empty list"}},
      {"nodes missing", "seed: 1\n", {"bad.yaml:1:1:", "missing key \"nodes\""}},
      {"node not a mapping",
       "nodes:\n  - sim\n",
       {"bad.yaml:2:5:", "nodes[0]", "expected a mapping"}},
      {"top level a list", "- a\n- b\n", {"bad.yaml:1:1:", "expected a mapping"}},
      {"empty file", "", {"bad.yaml", "empty launch file"}},
      {"YAML syntax", "nodes: [\n  {name: a\n", {"bad.yaml:", "not valid YAML"}},
  };
  for (const BadCase& c : cases) {
    SCOPED_TRACE(c.what);
    const std::string message = error_of(c.text);
    ASSERT_FALSE(message.empty()) << "parsed:\n" << c.text;
    for (const char* part : c.expected) EXPECT_THAT(message, HasSubstr(part));
  }
}

TEST(LaunchFile, UnreadableFileIsAnInputError) {
  EXPECT_THROW(narrate::launch::load_launch_file("/nonexistent/launch.yaml"), InputError);
}

// Sets an environment variable for one scope.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const char* value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old;
    if (value)
      setenv(name, value, 1);
    else
      unsetenv(name);
  }
  ~ScopedEnv() {
    if (old_)
      setenv(name_, old_->c_str(), 1);
    else
      unsetenv(name_);
  }

 private:
  const char* name_;
  std::optional<std::string> old_;
};

TEST(LaunchSettings, FlagBeatsEnvironmentBeatsFile) {
  const LaunchFile f = parse_launch_yaml(kGood, "good.yaml");
  {
    const ScopedEnv d("NARRATE_DOMAIN", nullptr), p("NARRATE_PARTITION", nullptr);
    const auto s = narrate::launch::resolve_settings(f, {});
    EXPECT_EQ(s.domain, 7);
    EXPECT_EQ(s.partition, "my-run");
    EXPECT_EQ(s.seed, 4);
  }
  {
    const ScopedEnv d("NARRATE_DOMAIN", "9"), p("NARRATE_PARTITION", "from-env");
    auto s = narrate::launch::resolve_settings(f, {});
    EXPECT_EQ(s.domain, 9);
    EXPECT_EQ(s.partition, "from-env");
    narrate::launch::LaunchOverrides o;
    o.domain = 11;
    o.partition = "from-flag";
    o.seed = 42;
    s = narrate::launch::resolve_settings(f, o);
    EXPECT_EQ(s.domain, 11);
    EXPECT_EQ(s.partition, "from-flag");
    EXPECT_EQ(s.seed, 42);
  }
  {
    const ScopedEnv d("NARRATE_DOMAIN", "x1");
    EXPECT_THROW(narrate::launch::resolve_settings(f, {}), InputError);
  }
  narrate::launch::LaunchOverrides bad;
  bad.partition = "a b";
  EXPECT_THROW(narrate::launch::resolve_settings(f, bad), InputError);
  bad.partition.reset();
  bad.domain = 233;
  EXPECT_THROW(narrate::launch::resolve_settings(f, bad), InputError);
}

TEST(LaunchSettings, AutoPartitionIsUniqueAndValid) {
  const ScopedEnv d("NARRATE_DOMAIN", nullptr), p("NARRATE_PARTITION", nullptr);
  const LaunchFile f = parse_launch_yaml("nodes:\n  - {name: s, node: sim, episode: true}\n", "x");
  const auto a = narrate::launch::resolve_settings(f, {});
  const auto b = narrate::launch::resolve_settings(f, {});
  EXPECT_EQ(a.domain, 0);
  EXPECT_EQ(a.seed, 1);
  EXPECT_NE(a.partition, "auto");
  EXPECT_NE(a.partition, b.partition);
  EXPECT_NO_THROW(narrate::launch::check_partition(a.partition, "auto"));
  // DDS's default partition, ROS 2's: its tools see such a run.
  EXPECT_NO_THROW(narrate::launch::check_partition("", "--partition"));
}

TEST(LaunchProcesses, AppendSharedSettingsAndJsonToTheEpisodeNode) {
  // The episode node always gives its verdict (the launch's last line says how it ended); the
  // settings' json only decides whether the launch prints it.
  const LaunchFile f = parse_launch_yaml(kGood, "good.yaml");
  narrate::launch::LaunchSettings s;
  s.domain = 5;
  s.partition = "p1";
  s.seed = 8;
  const auto procs = narrate::launch::launch_processes(f, s, "/bin/narrate");
  ASSERT_EQ(procs.size(), 3u);
  EXPECT_EQ(procs[0].argv,
            (std::vector<std::string>{"/bin/narrate", "node", "sim", "--task", "stack", "--seed",
                                      "8", "--domain", "5", "--partition", "p1", "--json"}));
  EXPECT_TRUE(procs[0].episode);
  EXPECT_EQ(procs[2].argv, (std::vector<std::string>{"/bin/narrate", "node", "mpc", "--seed", "8",
                                                     "--domain", "5", "--partition", "p1"}));
  EXPECT_FALSE(procs[2].episode);
  EXPECT_EQ(narrate::launch::node_arguments(f.nodes[2], 3),
            (std::vector<std::string>{"node", "mpc", "--seed", "3"}));
}

}  // namespace
