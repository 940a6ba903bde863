// docker/compose.yaml must reproduce components/launch/stack.yaml: one service per node, each
// running exactly the command the launcher would start, all on one fixed domain and partition.
// No Docker engine runs here; `docker compose config` validates the file when the client exists.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <set>

#include "narrate/launch/launch.hpp"

namespace {

const std::string kSource = NARRATE_SOURCE_DIR;
const std::string kCompose = kSource + "/docker/compose.yaml";

// Runs a shell command; returns its exit status and stdout+stderr.
std::pair<int, std::string> shell(const std::string& command) {
  std::string output;
  FILE* pipe = ::popen((command + " 2>&1").c_str(), "r");
  if (!pipe) return {-1, ""};
  std::array<char, 4096> buf{};
  while (const std::size_t n = std::fread(buf.data(), 1, buf.size(), pipe))
    output.append(buf.data(), n);
  const int status = ::pclose(pipe);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, output};
}

TEST(Compose, ServicesRunTheLaunchFilesCommands) {
  const auto launch = narrate::launch::load_launch_file(kSource + "/components/launch/stack.yaml");
  const YAML::Node compose = YAML::LoadFile(kCompose);
  const YAML::Node services = compose["services"];
  ASSERT_TRUE(services.IsMap());
  EXPECT_EQ(services.size(), launch.nodes.size()) << "one service per node of stack.yaml";

  std::set<std::string> domains, partitions;
  for (const auto& node : launch.nodes) {
    SCOPED_TRACE(node.name);
    const YAML::Node service = services[node.name];
    ASSERT_TRUE(service.IsMap()) << "no service \"" << node.name << "\"";
    std::vector<std::string> command;
    for (const auto& a : service["command"]) command.push_back(a.as<std::string>());
    std::vector<std::string> expected{"narrate"};
    for (const auto& a : narrate::launch::node_arguments(node, launch.seed.value_or(1)))
      expected.push_back(a);
    EXPECT_EQ(command, expected);

    // The same image for every participant, built from the Dockerfile.
    EXPECT_EQ(service["image"].as<std::string>(), "narrate:latest");
    EXPECT_EQ(service["build"]["dockerfile"].as<std::string>(), "docker/Dockerfile");
    // Discovery (multicast) needs the host's network; nothing needs its IPC: the UDP-only profile
    // (data sharing off) is in the image, where the Dockerfile copies the repository.
    EXPECT_EQ(service["network_mode"].as<std::string>(), "host");
    for (const auto& key : service)
      EXPECT_NE(key.first.as<std::string>(), "ipc") << "no /dev/shm shared";

    const YAML::Node env = service["environment"];
    ASSERT_TRUE(env.IsMap());
    ASSERT_TRUE(env["NARRATE_DOMAIN"]) << "domain must be fixed";
    ASSERT_TRUE(env["NARRATE_PARTITION"]) << "partition must be fixed";
    ASSERT_TRUE(env["FASTRTPS_DEFAULT_PROFILES_FILE"]) << "the UDP-only profile";
    const std::string profile = env["FASTRTPS_DEFAULT_PROFILES_FILE"].as<std::string>();
    ASSERT_EQ(profile.rfind("/opt/narrate/", 0), 0u) << profile;
    EXPECT_TRUE(std::filesystem::exists(kSource + "/" + profile.substr(13))) << profile;
    domains.insert(env["NARRATE_DOMAIN"].as<std::string>());
    partitions.insert(env["NARRATE_PARTITION"].as<std::string>());
    EXPECT_NO_THROW(
        narrate::launch::check_partition(env["NARRATE_PARTITION"].as<std::string>(), "compose"));
  }
  EXPECT_EQ(domains.size(), 1u) << "every service on one domain";
  EXPECT_EQ(partitions.size(), 1u) << "every service in one partition";
}

TEST(Compose, DockerfileRunsTheMultiProcessDemo) {
  std::ifstream in(kSource + "/docker/Dockerfile");
  const std::string text((std::istreambuf_iterator<char>(in)), {});
  EXPECT_THAT(text, ::testing::HasSubstr("FROM debian:bookworm"));
  EXPECT_THAT(text, ::testing::HasSubstr("./bootstrap.sh"));
  EXPECT_THAT(text,
              ::testing::HasSubstr(R"(CMD ["narrate", "launch", "components/launch/stack.yaml"])"));
}

TEST(Compose, DockerComposeConfigAcceptsTheFile) {
  if (shell("docker compose version").first != 0) GTEST_SKIP() << "no `docker compose` client here";
  const auto [rc, output] = shell("docker compose -f '" + kCompose + "' config --quiet");
  EXPECT_EQ(rc, 0) << output;
}

}  // namespace
