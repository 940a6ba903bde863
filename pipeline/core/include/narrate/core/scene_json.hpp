#pragma once
// SCENE.json: {"t": 0.0, "robots": [{"name": "", "x": [..3], "psi": 0.0, "x0": [..3]}],
//              "objects": [{"name": "blue_cube", "position": [..3], "size": 0.04, "psi": 0.0}]}
// Optional: per robot "dx", "gripper_width", "hand" (a box); per object "orientation", "parent"
// and "geometry" {"box", "rim_height", "floor_height", "inner_radius", "outer_radius", "basin"}
// (boxes are {"centre": [..3], "half_extents": [..3]}). The README documents every key.

#include <string>
#include <string_view>

#include "narrate/core/scene.hpp"

namespace narrate {

/// Parses and validates SCENE.json text; `source` names the file in error messages.
SceneState parse_scene_json(std::string_view text, std::string_view source = "scene");

/// Writes a scene in the same format, every value it holds (parse_scene_json reads it back).
std::string scene_to_json(const SceneState& scene, int indent = 2);

}  // namespace narrate
