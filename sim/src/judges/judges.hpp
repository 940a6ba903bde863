#pragma once
// The per-task judges behind make_judge(): one file each (stack_judge.cpp, pyramid_judge.cpp,
// l_judge.cpp, clean_judge.cpp, move_wet_judge.cpp, cook_steak_judge.cpp). The three cube tasks
// share CubeJudge (cube_judge.cpp): the cubes kept in place, at rest and released at the end.

#include <memory>
#include <string>
#include <vector>

#include "narrate/sim/checkers.hpp"
#include "narrate/sim/judge.hpp"

namespace narrate::sim::judging {

/// One cube of a state: its name and centre (world, m).
struct Cube {
  std::string name;
  Vec3 p;
};

/// A cube task's judge: the shape the task asks for (a derived judge's shape()), then the cubes
/// the query keeps where they were, at rest and released by every gripper.
class CubeJudge : public TaskJudge {
 public:
  void observe(const Snapshot& snapshot) override;
  void verdict(const Snapshot& final, Verdict& v) const override;
  std::vector<std::string> targets() const override { return cubes_; }
  /// The shape and keep criteria of a static state. Throws InputError when the state lacks one
  /// of the cubes, or lacks the initial pose of a kept one.
  void judge_static(const StaticState& state, Verdict& v) const;

 protected:
  /// `cubes`: the scene's cubes (at least one), in the scene's order.
  CubeJudge(std::vector<std::string> cubes, TaskQuery query, const Thresholds& thresholds);
  /// The task's shape criteria, from the cubes' centres (in the scene's cube order).
  virtual void shape(const std::vector<Cube>& cubes, Verdict& v) const = 0;
  /// Throws InputError naming the scene's cubes when `name` is not one of them.
  void require_cube(const std::string& name, const std::string& role) const;

  std::vector<std::string> cubes_;
  TaskQuery query_;
  Thresholds th_;

 private:
  void keep_checks(const StaticState& state, Verdict& v) const;

  bool started_ = false;
  std::vector<ObjectPose> initial_;
};

/// |z - edge/2|: how far a cube's centre is from resting on the table, m.
double on_table_error(const Vec3& p, double edge);
/// The cube of that name (one of the judge's cubes).
const Cube& find_cube(const std::vector<Cube>& cubes, const std::string& name);

std::unique_ptr<CubeJudge> make_stack_judge(std::vector<std::string> cubes, const TaskQuery& query,
                                            const Thresholds& thresholds);
std::unique_ptr<CubeJudge> make_pyramid_judge(std::vector<std::string> cubes,
                                              const TaskQuery& query, const Thresholds& thresholds);
std::unique_ptr<CubeJudge> make_l_judge(std::vector<std::string> cubes, const TaskQuery& query,
                                        const Thresholds& thresholds);
/// The judge of a cube task (stack, pyramid, l); nullptr for another task.
std::unique_ptr<CubeJudge> make_cube_judge(Task task, std::vector<std::string> cubes,
                                           const TaskQuery& query, const Thresholds& thresholds);

std::unique_ptr<TaskJudge> make_clean_judge(const SceneSpec& scene, const Thresholds& thresholds);
std::unique_ptr<TaskJudge> make_move_wet_judge(const SceneSpec& scene,
                                               const Thresholds& thresholds);
std::unique_ptr<TaskJudge> make_cook_steak_judge(const SceneSpec& scene,
                                                 const Thresholds& thresholds);

/// The scene's object of that name; throws InputError naming the task that needs it.
const ObjectSpec& required_object(const SceneSpec& scene, const std::string& name);

}  // namespace narrate::sim::judging
