// make_judge(): the scene's task picks its judge, with the scene's own cubes and objects.

#include <string_view>

#include "judges/judges.hpp"
#include "narrate/core/error.hpp"

namespace narrate::sim {
namespace judging {
namespace {

// A cube is named "<colour>_cube".
constexpr std::string_view kCube = "_cube";

std::string object_list(const SceneSpec& scene) {
  std::string s;
  for (const auto& o : scene.objects) s += (s.empty() ? "" : ", ") + o.name;
  return s.empty() ? "none" : s;
}

// Every object the query keeps in place must be in the scene.
void check_keeps(const SceneSpec& scene, const TaskQuery& query) {
  for (const auto& k : query.keep)
    if (!scene.object(k) || scene.object(k)->fixed())
      throw InputError("the query keeps '" + k +
                       "' at its original position, but the scene has no such movable object "
                       "(objects: " +
                       object_list(scene) + ")");
}

}  // namespace

const ObjectSpec& required_object(const SceneSpec& scene, const std::string& name) {
  const ObjectSpec* o = scene.object(name);
  if (!o)
    throw InputError("the " + task_name(scene.task) + " task needs an object '" + name +
                     "' (the scene has: " + object_list(scene) + ")");
  return *o;
}

}  // namespace judging

std::vector<std::string> cube_names(const SceneSpec& scene) {
  std::vector<std::string> out;
  for (const auto& o : scene.objects)
    if (!o.fixed() && o.name.size() > judging::kCube.size() && o.name.ends_with(judging::kCube))
      out.push_back(o.name);
  return out;
}

std::unique_ptr<TaskJudge> make_judge(const SceneSpec& scene, const TaskQuery& query,
                                      const Thresholds& th) {
  judging::check_keeps(scene, query);
  switch (scene.task) {
    case Task::Stack:
    case Task::Pyramid:
    case Task::L:
      return judging::make_cube_judge(scene.task, cube_names(scene), query, th);
    case Task::Clean:
      return judging::make_clean_judge(scene, th);
    case Task::MoveWet:
      return judging::make_move_wet_judge(scene, th);
    case Task::CookSteak:
      return judging::make_cook_steak_judge(scene, th);
  }
  throw InputError("no judge for task " + std::to_string(static_cast<int>(scene.task)));
}

}  // namespace narrate::sim
