#include "scene_setup.hpp"

namespace narrate::nodes {

sim::SceneSpec scene_of(const runner::RunOptions& o) {
  return sim::make_scene(sim::parse_task(o.task), o.seed, o.robot);
}

}  // namespace narrate::nodes
