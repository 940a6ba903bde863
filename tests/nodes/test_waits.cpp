// The participants' waits on DDS: a verdict seen by one copy of the keep-going test is seen by
// all, and a wait for a camera sample of a tick ends when a later tick's came first.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>

#include "camera_io.hpp"
#include "narrate/nodes/topics.hpp"
#include "waits.hpp"

namespace narrate::nodes {
namespace {

using sensor_msgs::msg::Image;
constexpr double kTick = 0.001;      // s per physics tick
constexpr double kHangGuard = 20.0;  // s a handshake may take before the test fails

dds::BusOptions bus_in(const std::string& test, const std::string& name) {
  dds::BusOptions o;
  o.domain = 78;
  o.partition = "test-waits-" + test + "-" + std::to_string(getpid());
  o.name = name;
  return o;
}

TEST(KeepWaiting, EveryCopySeesTheVerdictWhicheverReadIt) {
  dds::Bus a(bus_in("verdict", "sim")), b(bus_in("verdict", "participant"));
  StatusWriter verdicts(a, topic::kVerdict, dds::TopicKind::Events);
  StatusReader in(b, topic::kVerdict, dds::TopicKind::Events);
  ASSERT_TRUE(verdicts.wait_matched(1, kHangGuard));
  ASSERT_TRUE(in.wait_writers(1, kHangGuard));
  KeepWaiting go(in);
  ASSERT_TRUE(go()) << "the premise: no verdict yet";
  narrate_msgs::msg::EpisodeStatus v;
  v.source("sim");
  v.over(true);
  verdicts.write(v);
  std::function<bool()> copy = go;  // as a wait takes it
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (copy() && std::chrono::steady_clock::now() < deadline) in.wait_writers(1, 0.01);
  ASSERT_FALSE(copy()) << "the verdict never came";
  EXPECT_FALSE(go()) << "the copy read the verdict: the original must know it too";
}

TEST(CameraSample, AWaitForATickALaterFrameOvertookEndsAndTheLaterOneIsTakenNext) {
  dds::Bus a(bus_in("overtaken", "camera")), b(bus_in("overtaken", "perception"));
  ImageWriter out(a, "/camera/front/color/image_raw", dds::TopicKind::Frames);
  ImageReader in(b, "/camera/front/color/image_raw", dds::TopicKind::Frames);
  ASSERT_TRUE(out.wait_matched(1, kHangGuard));
  ASSERT_TRUE(in.wait_writers(1, kHangGuard));
  // Frames of ticks 100 and 300: the one of tick 200 was overwritten before it was read.
  for (unsigned long long k : {100ull, 300ull}) {
    Image m;
    m.header(header_of(static_cast<double>(k) * kTick, "front"));
    out.write(m);
  }
  const auto always = [] { return true; };
  bool overtaken = false;
  const auto missing =
      camera_sample<Image>(in, 200, kTick, "camera front", kHangGuard, always, overtaken);
  EXPECT_FALSE(missing.has_value());
  EXPECT_TRUE(overtaken);
  overtaken = false;
  const auto next =
      camera_sample<Image>(in, 300, kTick, "camera front", kHangGuard, always, overtaken);
  ASSERT_TRUE(next.has_value());
  EXPECT_FALSE(overtaken);
  EXPECT_EQ(tick_of_stamp(*next, kTick), 300u);
}

}  // namespace
}  // namespace narrate::nodes
