#pragma once
// Mesh files referenced by URDFs: locating them and reading STL (binary or ASCII).

#include <string>

#include "narrate/sim/geometry.hpp"
#include "narrate/sim/robot_description.hpp"

namespace narrate::sim {

/// Resolves a URDF mesh filename (relative, absolute, file://, package://NAME/...) to an existing
/// file; returns "" when none exists and lists the candidates tried in `looked`.
std::string resolve_mesh(const std::string& filename, const std::string& base_dir,
                         const UrdfOptions& options, std::string* looked);

/// Reads an STL mesh; throws InputError naming `owner` on an unreadable or unsupported file.
Mesh read_mesh(const std::string& path, const std::string& owner);

}  // namespace narrate::sim
