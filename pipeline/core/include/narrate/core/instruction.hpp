#pragma once
// The shared reader of instructions: what a person's instruction asks for, structured and read
// against the objects of the scene. The offline Task Planner plans from it and the judges judge
// by it, so both read the paper's queries and their natural variations the same way.

#include <string>
#include <string_view>
#include <vector>

#include "narrate/core/error.hpp"

namespace narrate {

/// The paper's task families (Put: one or more "put A on B" pairs).
enum class TaskFamily { Stack, Put, Pyramid, L, Clean, MoveWet, CookSteak };

/// The family's short name: "stack", "put", "pyramid", "l", "clean", "wet", "steak".
std::string to_string(TaskFamily family);

/// One "put A on B" of an instruction.
struct Placement {
  std::string object;   ///< what is put
  std::string support;  ///< what it is put on
};

/// What an instruction asks for; objects by their scene names ("blue_cube"). A field the
/// instruction leaves open is empty: the planner chooses, a judge that needs it refuses.
struct Instruction {
  TaskFamily family = TaskFamily::Stack;
  /// Stack: the cube the others go on. Put: the support that everything ends on, when the
  /// pairs form one column.
  std::string base;
  /// Stack: the cubes to put on the base, bottom first; every other cube (scene order) when the
  /// instruction says "all" or names none. Without a base: only the cubes it names.
  std::vector<std::string> on_top;
  std::vector<std::string> pyramid_base;  ///< Pyramid: the two base cubes, as named
  std::string top;                        ///< Pyramid: the top cube
  std::string corner;                     ///< L: the corner cube
  /// Put: the pairs in an order that can be carried out (a support is placed before what goes on
  /// it).
  std::vector<Placement> placements;
  std::vector<std::string> keep;  ///< objects to leave at their original position
  std::string object;             ///< Clean / MoveWet / CookSteak: what is cleaned, moved, cooked
  std::string tool;         ///< Clean: what cleans it; MoveWet: what is held beneath ("using")
  std::string destination;  ///< MoveWet: where it goes; CookSteak: where it cooks, when named
  std::string arm;          ///< MoveWet: the robot that carries the object ("left", "right")

  /// One line of what was read ("pyramid: base green_cube and blue_cube, top red_cube; keep
  /// green_cube").
  std::string describe() const;
};

/// An instruction the reader cannot read, or one that names what the scene does not have; the
/// message says what was understood and what would be.
class InstructionError : public InputError {
 public:
  using InputError::InputError;
};

/// Reads an instruction against the names of the scene's objects (scene order; cubes are named
/// "<colour>_cube"). Colours are the scene's own; a colour without a cube in the scene is an
/// error naming the cubes there are. Throws InstructionError.
Instruction read_instruction(std::string_view text, const std::vector<std::string>& objects);

/// What read_instruction understands, one example per family (for messages and --help).
std::string instruction_forms();

}  // namespace narrate
