#pragma once
// The one URDF validator. Every consumer of a robot description (the simulator's loader, the
// tracker's robot model, and a robot that sends its URDF over DDS) checks it here, so the same
// bad file gets the same message, with the file and the line, wherever it is read. Plain values
// only: the XML parser stays in the .cpp.

#include <string>
#include <string_view>
#include <vector>

namespace narrate {

/// Where a URDF text comes from: the name its messages carry and where its meshes are found.
struct UrdfOrigin {
  std::string source = "urdf";  ///< file or label, the first part of every message
  std::string base_dir = ".";   ///< relative mesh paths resolve against it
  /// Where `package://NAME/...` meshes are looked for, after the ancestors of base_dir.
  std::vector<std::string> package_paths;

  /// A file's origin: its path as the source, its directory as the base.
  static UrdfOrigin of_file(const std::string& path, std::vector<std::string> package_paths = {});
};

/// A link or joint of a valid URDF, with the line it starts on.
struct UrdfElement {
  std::string name;
  int line = 0;
};

/// What validation found: links and joints in document order with their lines, the root link.
struct UrdfIndex {
  UrdfOrigin origin;
  std::vector<UrdfElement> links;
  std::vector<UrdfElement> joints;
  std::string root_link;

  int link_line(std::string_view name) const;   ///< 0 when absent
  int joint_line(std::string_view name) const;  ///< 0 when absent
  /// "source:line: what" ("source: what" for line 0): how a consumer words what it finds wrong
  /// with the same file for its own use (a tracker's chain, a simulator's mesh format).
  std::string message(int line, std::string_view what) const;
};

/// Checks a URDF text and throws narrate::InputError "source:line: what" naming the element at
/// the first problem: XML that is not well-formed; a root other than <robot>; an element the
/// URDF format does not have where it stands; a missing name, type, <parent>, <child>, <mass>,
/// <inertia> or <geometry>; a link or joint defined twice; a joint type other than revolute,
/// continuous, prismatic and fixed; a revolute or prismatic joint without <limit> (lower <=
/// upper, effort and velocity >= 0); a zero axis; a number that is malformed or not finite; a
/// mass that is not > 0; an inertia that is not positive definite or not physical (triangle
/// inequality of the principal moments); an empty or unknown geometry, a size that is not > 0;
/// a mesh that cannot be found; a joint to an undefined link, a link with two parents, a link no
/// joint reaches, a loop.
UrdfIndex validate_urdf(std::string_view xml, const UrdfOrigin& origin);

/// The URDF's mesh filename (relative, absolute, file://, package://NAME/...) as an existing
/// file; "" when there is none, with the candidates tried listed in `looked`.
std::string resolve_urdf_mesh(const std::string& filename, const UrdfOrigin& origin,
                              std::string* looked);

}  // namespace narrate
