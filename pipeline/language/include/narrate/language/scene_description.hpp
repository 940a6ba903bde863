#pragma once
// The scene as the language blocks are told it: one text appended to every Task Planner and
// Optimization Designer request (objects with positions, sizes, yaw and geometry; each gripper
// with its state and hand; the controller's limits). The offline planner reads the same text
// back (offline::parse_scene_text), so a model and the rules see the same facts.

#include <string>
#include <utility>
#include <vector>

#include "narrate/core/scene.hpp"

namespace narrate::language {

/// What the language blocks are told about the scene (appended to each user message).
struct SceneFacts {
  SceneFacts(const SceneState* scene = nullptr, std::vector<std::string> grippers = {},
             MotionLimits limits = {})
      : scene(scene), grippers(std::move(grippers)), limits(limits) {}
  const SceneState* scene = nullptr;
  std::vector<std::string> grippers;  ///< per arm, e.g. "open", "closed, empty", "holding red_cube"
  MotionLimits limits;                ///< the controller's bounds; 0: not told
};

/// The scene as the prompts describe it: objects with positions, sizes and geometry, the
/// grippers, the limits.
std::string describe_scene(const SceneFacts& facts);

}  // namespace narrate::language
