#pragma once
// A fake world and fake writers behind the robot side's loops (SimLockstep, FreeRunningRobot):
// it records what the loop does, and its world steps 1 ms per step.

#include <set>
#include <string>
#include <utility>
#include <vector>

#include "narrate/core/error.hpp"
#include "robot_side_port.hpp"

namespace narrate::nodes::testing {

/// Records every call of the loop under test.
struct FakePort : RobotSidePort {
  std::vector<unsigned long long> published, mpc_published, again, applied;
  std::vector<bool> gripper_set;  ///< per applied command, the first arm's
  int steps = 0, holds = 0, finished = 0;
  std::vector<std::string> faults;
  int over_after = 1'000'000;              ///< steps until the world is over
  std::set<unsigned long long> bad_ticks;  ///< the commands of these ticks do not fit the arms
  std::vector<std::pair<unsigned long long, std::string>> drops;  ///< told dropped()

  void publish(unsigned long long k, bool mpc_tick) override {
    published.push_back(k);
    if (mpc_tick) mpc_published.push_back(k);
  }
  void publish_again(unsigned long long k) override { again.push_back(k); }
  void apply(const narrate_msgs::msg::JointCommands& c) override {
    if (bad_ticks.count(c.tick())) throw InputError("/tracker/command: a non-finite torque");
    applied.push_back(c.tick());
    gripper_set.push_back(c.gripper_set()[0]);
  }
  void dropped(unsigned long long tick, const std::string& why) override {
    drops.emplace_back(tick, why);
  }
  void hold_arms() override { ++holds; }
  void step() override { ++steps; }
  double time() const override { return steps * 0.001; }
  bool over() const override { return steps >= over_after; }
  void mark_finished() override { ++finished; }
  void fault(const std::string& what) override { faults.push_back(what); }
};

}  // namespace narrate::nodes::testing
