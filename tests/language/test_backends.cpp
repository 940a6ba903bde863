// The OpenAI-compatible client against a fake server on loopback, and record/replay.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <sstream>

#include "fake_openai_server.hpp"
#include "narrate/language/cassette.hpp"
#include "narrate/language/openai_backend.hpp"

namespace narrate::language {
namespace {

using testing::FakeOpenAiServer;
using ::testing::HasSubstr;
using ::testing::Not;
using testing::Reply;

constexpr const char* kKeyEnv = "NARRATE_TEST_LLM_KEY";
constexpr const char* kSecret = "sk-test-secret-do-not-leak";

OpenAiConfig config_for(const FakeOpenAiServer& s) {
  OpenAiConfig c;
  c.base_url = s.base_url();
  c.model = "fake-model";
  c.api_key_env = kKeyEnv;
  c.backoff_initial_s = 0.01;
  c.backoff_max_s = 0.05;
  c.timeout_s = 2.0;
  return c;
}

ChatRequest hello() {
  ChatRequest r;
  r.purpose = "tp";
  r.messages = {{"system", "You are a planner."}, {"user", "stack the cubes"}};
  return r;
}

LlmError::Kind kind_of(LlmBackend& b) {
  try {
    b.complete(hello());
  } catch (const LlmError& e) {
    EXPECT_THAT(e.what(), Not(HasSubstr(kSecret)));  // the key never shows up
    return e.kind();
  }
  ADD_FAILURE() << "expected an error";
  return LlmError::Kind::Other;
}

class Backends : public ::testing::Test {
 protected:
  void SetUp() override { setenv(kKeyEnv, kSecret, 1); }
  void TearDown() override { unsetenv(kKeyEnv); }
  FakeOpenAiServer server;
};

TEST_F(Backends, CannedAnswerAndTheRequestItSent) {
  server.script({{200, "", "[\"open_gripper()\"]"}});
  OpenAiBackend b(config_for(server));
  const ChatResponse r = b.complete(hello());
  EXPECT_EQ(r.content, "[\"open_gripper()\"]");
  EXPECT_EQ(r.attempts, 1);
  const auto seen = server.received();
  ASSERT_EQ(seen.size(), 1u);
  EXPECT_EQ(seen[0].authorization, std::string("Bearer ") + kSecret);
  EXPECT_EQ(seen[0].body["model"], "fake-model");
  EXPECT_EQ(seen[0].body["messages"][1]["content"], "stack the cubes");
  EXPECT_THAT(b.describe(), HasSubstr("fake-model"));
}

TEST_F(Backends, NoKeyMeansNoAuthorizationHeader) {
  unsetenv(kKeyEnv);
  server.script({{200, "", "ok"}});
  OpenAiBackend b(config_for(server));
  b.complete(hello());
  EXPECT_EQ(server.received().at(0).authorization, "");
}

TEST_F(Backends, RetriesRateLimitsAndServerErrorsWithBackoff) {
  server.script({{429, "{\"error\": {\"message\": \"slow down\"}}", "", "0"},
                 {500, "{\"error\": \"oops\"}"},
                 {503, "busy"},
                 {200, "", "finally"}});
  OpenAiBackend b(config_for(server));
  const ChatResponse r = b.complete(hello());
  EXPECT_EQ(r.content, "finally");
  EXPECT_EQ(r.attempts, 4);
}

TEST_F(Backends, GivesUpAfterTheLastAttempt) {
  server.script({{500, "{\"error\": \"down\"}"}}, true);
  OpenAiConfig c = config_for(server);
  c.max_attempts = 3;
  OpenAiBackend b(c);
  try {
    b.complete(hello());
    FAIL();
  } catch (const LlmError& e) {
    EXPECT_EQ(e.kind(), LlmError::Kind::Server);
    EXPECT_THAT(e.what(), HasSubstr("after 3 attempts"));
  }
  EXPECT_EQ(server.received().size(), 3u);
}

TEST_F(Backends, ClearErrorsFor401UnknownModelAndGarbage) {
  server.script({{401, "{\"error\": {\"message\": \"Incorrect API key provided\"}}"}});
  {
    OpenAiBackend b(config_for(server));
    EXPECT_EQ(kind_of(b), LlmError::Kind::Unauthorized);
  }
  server.script({{404,
                  "{\"error\": {\"message\": \"The model `fake-model` does not exist\", \"code\": "
                  "\"model_not_found\"}}"}});
  {
    OpenAiBackend b(config_for(server));
    EXPECT_EQ(kind_of(b), LlmError::Kind::UnknownModel);
  }
  server.script({{200, "this is not json"}});
  {
    OpenAiBackend b(config_for(server));
    EXPECT_EQ(kind_of(b), LlmError::Kind::BadResponse);
  }
  server.script({{200, "{\"choices\": []}"}});
  {
    OpenAiBackend b(config_for(server));
    EXPECT_EQ(kind_of(b), LlmError::Kind::BadResponse);
  }
}

TEST_F(Backends, SlowAnswersTimeOut) {
  Reply late(200, "", "late");
  late.held = true;  // answered only once the test is over
  server.script({late}, true);
  OpenAiConfig c = config_for(server);
  c.timeout_s = 0.2;
  c.max_attempts = 2;
  OpenAiBackend b(c);
  EXPECT_EQ(kind_of(b), LlmError::Kind::Timeout);
}

TEST(BackendErrors, RefusedConnection) {
  OpenAiConfig c;
  c.base_url = "http://127.0.0.1:1/v1";  // nothing listens on port 1
  c.model = "m";
  OpenAiBackend b(c);
  try {
    b.complete(hello());
    FAIL();
  } catch (const LlmError& e) {
    EXPECT_EQ(e.kind(), LlmError::Kind::Connection);
    EXPECT_THAT(e.what(), HasSubstr("connection refused"));
  }
  OpenAiConfig bad;
  bad.base_url = "ftp://example";
  EXPECT_THROW(OpenAiBackend{bad}, LlmError);
}

TEST_F(Backends, RecordThenReplayReproducesTheRun) {
  const std::string path =
      ::testing::TempDir() + "narrate_cassette_" + std::to_string(getpid()) + ".jsonl";
  std::remove(path.c_str());
  server.script({{200, "", "first"}, {200, "", "second"}});
  {
    RecordingBackend rec(std::make_unique<OpenAiBackend>(config_for(server)), path);
    EXPECT_EQ(rec.complete(hello()).content, "first");
    ChatRequest od = hello();
    od.purpose = "od";
    EXPECT_EQ(rec.complete(od).content, "second");
  }
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  EXPECT_THAT(ss.str(), Not(HasSubstr(kSecret)));
  ReplayBackend replay(path);
  EXPECT_EQ(replay.remaining(), 2u);
  EXPECT_EQ(replay.complete(hello()).content, "first");
  ChatRequest other = hello();
  other.purpose = "od";
  other.messages[1].content = "a different instruction";
  try {
    replay.complete(other);
    FAIL();
  } catch (const LlmError& e) {
    EXPECT_EQ(e.kind(), LlmError::Kind::Replay);
    EXPECT_THAT(e.what(), HasSubstr("exchange 2: message 1 differs"));
  }
  std::remove(path.c_str());
}

}  // namespace
}  // namespace narrate::language
