#pragma once
// The offline planner's rules (not an LLM): the scene as the prompts describe it, read back;
// instructions of the paper's task families turned into sub-task lists; the sub-task sentences
// those lists use turned into formulations in the dialect; feedback applied to a formulation.

#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "narrate/core/scene.hpp"
#include "narrate/dialect/od_answer.hpp"

namespace narrate::language::offline {

/// Next to a cube, a placed cube's centre comes to rest this many edges from the cube's.
constexpr double kBeside = 1.25;

/// An object line of the scene description (e.g. `scene.find("pan")->geometry.rim_height`).
struct TextObject {
  std::string name;
  Vec3 position = Vec3::Zero();
  double size = 0.0;
  double psi = 0.0;
  std::string parent;       ///< the object this is a frame of, else ""
  ObjectGeometry geometry;  ///< what the line tells of its shape (zero: not told)
};

/// A gripper line of the scene description.
struct TextRobot {
  std::string name;  ///< "" single arm, "left", "right"
  Vec3 position = Vec3::Zero();
  double yaw = 0.0;
  std::string gripper;  ///< "open", "holding red_cube", ...
  Box hand;             ///< the hand's box in the gripper frame (zero: not told)
};

/// The scene as describe_scene() wrote it.
struct SceneText {
  std::vector<TextObject> objects;
  std::vector<TextRobot> robots;
  MotionLimits limits;  ///< the controller's bounds the description tells (0: not told)
  const TextObject* find(std::string_view name) const;
  bool two_arms() const { return robots.size() > 1; }
  /// Names of the objects that end in "_cube", in scene order.
  std::vector<std::string> cubes() const;
  /// Names of every object, in scene order.
  std::vector<std::string> names() const;
};

/// Reads a scene description back (describe_scene's text); unknown lines and segments are
/// skipped.
SceneText parse_scene_text(std::string_view text);

/// An instruction or sub-task outside what the rules cover; the message says what they cover.
class NotUnderstood : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// What the offline planner understands, for error messages and --help.
std::string understood_instructions();

/// Instruction -> the Task Planner's list of sub-tasks.
std::vector<std::string> plan_task(const std::string& instruction, const SceneText& scene);

/// Sub-task sentence -> formulation.
dialect::OdAnswer formulate_motion(const std::string& sub_task, const SceneText& scene);

/// A person's feedback on a formulation ("go twice as fast", "keep more distance from the red
/// cube"): the changed formulation; a change of speed is relative to the controller's `limits`
/// as the scene description tells them. Throws NotUnderstood.
dialect::OdAnswer apply_feedback(const dialect::OdAnswer& current, const std::string& feedback,
                                 const MotionLimits& limits);

/// A number as the formulations write it (shortest of 6 significant digits).
std::string num(double v);

/// Lower case, punctuation as spaces, single spaces, trimmed.
std::string normalize(std::string_view text);

}  // namespace narrate::language::offline
