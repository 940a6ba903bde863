// Images in chat messages (--vision): base64 and digests, the Chat Completions content-part form
// a message with images is sent in (and the plain string form of one without), cassettes that
// record an image by its digest and replay only the same image, the offline planner ignoring
// images, and the Task Planner attaching its view to the plan and re-plan requests.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <unistd.h>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "common/png_header.hpp"
#include "common/two_cubes.hpp"
#include "narrate/core/error.hpp"
#include "narrate/language/cassette.hpp"
#include "narrate/language/chat_image.hpp"
#include "narrate/language/designers.hpp"
#include "narrate/language/offline_backend.hpp"
#include "narrate/language/openai_backend.hpp"

// After the Eigen-using headers (designers.hpp): httplib.h pulls in <resolv.h>, whose `_res`
// macro breaks Eigen.
#include "fake_openai_server.hpp"

namespace narrate::language {
namespace {

using testing::FakeOpenAiServer;
using ::testing::HasSubstr;
using ::testing::Not;
using ::testing::StartsWith;

std::vector<std::uint8_t> bytes_of(std::string_view s) { return {s.begin(), s.end()}; }

// A PNG header for 640x480 followed by `extra` bytes of a pattern `salt` varies.
ChatImage camera_like(std::size_t extra = 1000, std::uint8_t salt = 0) {
  ChatImage image;
  image.bytes = testing::png_header(640, 480);
  for (std::size_t i = 0; i < extra; ++i)
    image.bytes.push_back(static_cast<std::uint8_t>(i * 131 + salt));
  return image;
}

ChatRequest with_image(const ChatImage& image) {
  ChatRequest r;
  r.purpose = "tp";
  r.messages = {{"system", "You are a planner."}, {"user", "stack the cubes", {image}}};
  return r;
}

OpenAiConfig config_for(const FakeOpenAiServer& s) {
  OpenAiConfig c;
  c.base_url = s.base_url();
  c.model = "fake-model";
  c.api_key_env = "";
  c.timeout_s = 10.0;
  return c;
}

std::string read_all(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(ChatImages, Base64IsRfc4648) {
  // RFC 4648 section 10's test vectors.
  const std::pair<const char*, const char*> vectors[] = {{"", ""},
                                                         {"f", "Zg=="},
                                                         {"fo", "Zm8="},
                                                         {"foo", "Zm9v"},
                                                         {"foob", "Zm9vYg=="},
                                                         {"fooba", "Zm9vYmE="},
                                                         {"foobar", "Zm9vYmFy"}};
  for (const auto& [plain, coded] : vectors) {
    EXPECT_EQ(base64_encode(bytes_of(plain)), coded) << plain;
    EXPECT_EQ(base64_decode(coded), bytes_of(plain)) << coded;
  }
  std::vector<std::uint8_t> all(256);
  for (int i = 0; i < 256; ++i) all[i] = static_cast<std::uint8_t>(i);
  EXPECT_EQ(base64_decode(base64_encode(all)), all);
  EXPECT_THAT(base64_encode(all), HasSubstr("+/"));
}

TEST(ChatImages, Base64ErrorsNameWhere) {
  try {
    base64_decode("Zm9");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("length 3"));
  }
  try {
    base64_decode("Zm9v Zg=");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("character 4"));
  }
  EXPECT_THROW(base64_decode("Zg=a"), InputError);  // padding only at the end
  EXPECT_THROW(base64_decode("Zg==Zg=="), InputError);
}

TEST(ChatImages, DigestIsSizeAndFnv1a) {
  ChatImage a;
  a.bytes = bytes_of("a");
  const ImageDigest d = digest(a);
  EXPECT_EQ(d.mime_type, "image/png");
  EXPECT_EQ(d.size, 1u);
  EXPECT_EQ(d.fnv1a64, "af63dc4c8601ec8c");  // FNV-1a 64 of "a" (the published test value)
  EXPECT_EQ(describe(d), "image/png, 1 bytes, fnv1a64 af63dc4c8601ec8c");
  EXPECT_NE(digest(camera_like(1000, 0)), digest(camera_like(1000, 1)));
  EXPECT_EQ(data_url(a), "data:image/png;base64,YQ==");
}

TEST(ChatImages, AMessageWithAnImageIsSentAsContentParts) {
  FakeOpenAiServer server;
  server.script({{200, "", "[\"open_gripper()\"]"}});
  OpenAiBackend b(config_for(server));
  const ChatImage image = camera_like();
  b.complete(with_image(image));
  const auto seen = server.received();
  ASSERT_EQ(seen.size(), 1u);
  const nlohmann::json& messages = seen[0].body["messages"];
  ASSERT_EQ(messages.size(), 2u);
  // Without images: the plain string form, as before.
  EXPECT_TRUE(messages[0]["content"].is_string());
  EXPECT_EQ(messages[0]["content"], "You are a planner.");
  const nlohmann::json& parts = messages[1]["content"];
  ASSERT_TRUE(parts.is_array()) << parts.dump().substr(0, 200);
  ASSERT_EQ(parts.size(), 2u);
  EXPECT_EQ(parts[0], (nlohmann::json{{"type", "text"}, {"text", "stack the cubes"}}));
  EXPECT_EQ(parts[1]["type"], "image_url");
  EXPECT_EQ(parts[1]["image_url"]["detail"], "auto");
  const std::string url = parts[1]["image_url"]["url"];
  const std::string prefix = "data:image/png;base64,";
  ASSERT_THAT(url, StartsWith(prefix));
  const std::vector<std::uint8_t> sent = base64_decode(url.substr(prefix.size()));
  EXPECT_EQ(sent, image.bytes);
  const auto size = testing::png_size(sent);
  ASSERT_TRUE(size);
  EXPECT_EQ(size->width, 640u);
  EXPECT_EQ(size->height, 480u);
}

TEST(ChatImages, ARequestWithoutImagesIsUnchanged) {
  FakeOpenAiServer server;
  server.script({{200, "", "ok"}});
  OpenAiBackend b(config_for(server));
  ChatRequest r = with_image(camera_like());
  r.messages[1].images.clear();
  b.complete(r);
  const nlohmann::json messages = server.received().at(0).body["messages"];
  EXPECT_EQ(messages,
            (nlohmann::json::array({{{"role", "system"}, {"content", "You are a planner."}},
                                    {{"role", "user"}, {"content", "stack the cubes"}}})));
}

TEST(ChatImages, AnImageOfMegabytesArrivesWhole) {
  // A noisy 640x480 PNG is ~0.44 MB; a larger image's base64 passes libcurl's 1 MB Expect
  // threshold.
  FakeOpenAiServer server;
  server.script({{200, "", "ok"}});
  OpenAiBackend b(config_for(server));
  const ChatImage image = camera_like(1200000, 7);
  EXPECT_EQ(b.complete(with_image(image)).content, "ok");
  const auto seen = server.received();
  ASSERT_EQ(seen.size(), 1u);
  const std::string url = seen[0].body["messages"][1]["content"][1]["image_url"]["url"];
  EXPECT_EQ(base64_decode(url.substr(url.find(',') + 1)), image.bytes);
}

TEST(ChatImages, ACassetteRecordsTheDigestAndReplaysOnlyTheSameImage) {
  const std::string path =
      ::testing::TempDir() + "narrate_image_cassette_" + std::to_string(getpid()) + ".jsonl";
  std::remove(path.c_str());
  FakeOpenAiServer server;
  server.script({{200, "", "[\"open_gripper()\"]"}});
  const ChatImage image = camera_like(200000, 3);
  {
    RecordingBackend rec(std::make_unique<OpenAiBackend>(config_for(server)), path);
    EXPECT_EQ(rec.complete(with_image(image)).content, "[\"open_gripper()\"]");
  }
  const std::string text = read_all(path);
  EXPECT_LT(text.size(), 2000u) << "images are recorded by digest, not by their bytes";
  EXPECT_THAT(text, Not(HasSubstr("base64")));
  const auto line = nlohmann::json::parse(text);
  EXPECT_FALSE(line["messages"][0].contains("images"));  // the system message: as before
  ASSERT_EQ(line["messages"][1]["images"].size(), 1u);
  EXPECT_EQ(line["messages"][1]["images"][0], (nlohmann::json{{"mime_type", "image/png"},
                                                              {"bytes", image.bytes.size()},
                                                              {"fnv1a64", digest(image).fnv1a64}}));
  {
    ReplayBackend replay(path);
    EXPECT_EQ(replay.complete(with_image(image)).content, "[\"open_gripper()\"]");
    EXPECT_EQ(replay.remaining(), 0u);
  }
  const auto refused = [&](const ChatRequest& r) -> std::string {
    ReplayBackend replay(path);
    try {
      replay.complete(r);
    } catch (const LlmError& e) {
      EXPECT_EQ(e.kind(), LlmError::Kind::Replay);
      return e.what();
    }
    return "";
  };
  const std::string other = refused(with_image(camera_like(200000, 4)));
  EXPECT_THAT(other, HasSubstr("exchange 1: message 1 shows other images than the recording"));
  EXPECT_THAT(other, HasSubstr(digest(image).fnv1a64));
  ChatRequest none = with_image(image);
  none.messages[1].images.clear();
  EXPECT_THAT(refused(none), HasSubstr("no image now"));
  std::remove(path.c_str());
}

TEST(ChatImages, ABrokenImageDigestInACassetteIsNamed) {
  const std::string path =
      ::testing::TempDir() + "narrate_bad_image_cassette_" + std::to_string(getpid()) + ".jsonl";
  std::ofstream(path)
      << R"({"purpose": "tp", "messages": [{"role": "user", "content": "x", )"
      << R"("images": [{"mime_type": "image/png"}]}], "response": {"content": "y"}})"
      << "\n";
  try {
    ReplayBackend replay(path);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr(path + ":1: not a cassette entry"));
    EXPECT_THAT(e.what(), HasSubstr("bytes"));
  }
  std::remove(path.c_str());
}

TEST(ChatImages, TheOfflinePlannerIgnoresImages) {
  const SceneState scene = testing::two_cubes();
  const SceneFacts facts{&scene, {"open"}};
  OfflineBackend offline;
  TaskPlanner seeing(offline, "SYSTEM TP"), blind(offline, "SYSTEM TP");
  const Plan with = seeing.plan("put the red cube on the blue cube", facts, {""}, {camera_like()});
  const Plan without = blind.plan("put the red cube on the blue cube", facts, {""});
  ASSERT_FALSE(without.tasks.empty());
  ASSERT_EQ(with.tasks.size(), without.tasks.size());
  for (std::size_t i = 0; i < with.tasks.size(); ++i)
    EXPECT_EQ(with.tasks[i].text, without.tasks[i].text) << i;
  EXPECT_EQ(seeing.conversation().at(1).images.size(), 1u);
}

TEST(ChatImages, TheTaskPlannerShowsItsViewWithThePlanAndTheReplan) {
  FakeOpenAiServer server;
  server.script({{200, "", "not a plan"},
                 {200, "", "[\"open_gripper()\"]"},
                 {200, "", "[\"close_gripper()\"]"}});
  OpenAiBackend b(config_for(server));
  const SceneState scene = testing::two_cubes();
  const SceneFacts facts{&scene, {"open"}};
  TaskPlanner tp(b, "SYSTEM TP");
  tp.plan("put the red cube on the blue cube", facts, {""}, {camera_like(100, 1)});
  tp.replan("close it", facts, {""}, 1, {camera_like(100, 2)});
  const auto seen = server.received();
  ASSERT_EQ(seen.size(), 3u);
  // The plan's request, then its retry: the image is in the instruction's message only.
  const nlohmann::json& retry = seen[1].body["messages"];
  ASSERT_EQ(retry.size(), 4u);
  EXPECT_TRUE(retry[0]["content"].is_string());
  ASSERT_TRUE(retry[1]["content"].is_array());
  EXPECT_THAT(retry[1]["content"][0]["text"].get<std::string>(),
              HasSubstr("Instruction: put the red cube on the blue cube"));
  EXPECT_TRUE(retry[2]["content"].is_string());  // the model's answer
  EXPECT_THAT(retry[3]["content"].get<std::string>(), HasSubstr("Your answer was rejected"));
  // The re-plan shows its own view; the conversation keeps the first one.
  const nlohmann::json& replan = seen[2].body["messages"];
  ASSERT_EQ(replan.size(), 6u);
  ASSERT_TRUE(replan[5]["content"].is_array());
  EXPECT_THAT(replan[5]["content"][0]["text"].get<std::string>(), HasSubstr("Feedback: close it"));
  const std::string first = replan[1]["content"][1]["image_url"]["url"];
  const std::string now = replan[5]["content"][1]["image_url"]["url"];
  EXPECT_EQ(first, data_url(camera_like(100, 1)));
  EXPECT_EQ(now, data_url(camera_like(100, 2)));
}

}  // namespace
}  // namespace narrate::language
