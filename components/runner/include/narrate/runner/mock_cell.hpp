#pragma once
// The mock robot (`narrate node robot --driver mock`), as ros2_control's mock hardware is: a
// robot side with no simulator. Each arm of a cell description moves by its own rigid-body
// dynamics (tracker::ArmPlant: KDL from the arm's URDF) under the commanded torques, with no
// contacts and no objects; each gripper opens and closes at its finger speed. It knows no task,
// so it judges none: its episode succeeds when the plan finishes in time.

#include <chrono>
#include <memory>
#include <vector>

#include "narrate/episode/cell.hpp"
#include "narrate/runner/robot_world.hpp"
#include "narrate/tracker/arm_plant.hpp"

namespace narrate::runner {

/// The arms of a cell description, integrated on their own.
class MockCell final : public RobotWorld {
 public:
  /// Each arm starts at rest at its home posture, its gripper open, and holds until the first
  /// command. `time_limit`, `settle_time` in s. Throws InputError for a description that is not
  /// usable (episode::arm_setups' messages).
  MockCell(const episode::CellDescription& cell, double time_limit, double settle_time);
  ~MockCell() override;

  std::vector<episode::ArmInput> inputs() const override;
  std::vector<ObjectState> objects() const override { return {}; }
  void apply(const std::vector<episode::ArmOutput>& out) override;
  void hold_arms() override;
  void step() override;
  double time() const override { return t_; }
  bool over() const override;
  void mark_finished() override;
  void start_clock() override { wall0_ = std::chrono::steady_clock::now(); }
  RunResult result(bool code_failure, bool plan_finished) const override;

 private:
  struct Arm;
  std::vector<std::unique_ptr<Arm>> arms_;
  double period_, limit_, settle_;
  double t_ = 0.0, finished_at_ = -1.0;
  std::chrono::steady_clock::time_point wall0_ = std::chrono::steady_clock::now();
};

}  // namespace narrate::runner
