#pragma once
// Mesh files referenced by URDFs: reading STL (binary or ASCII). resolve_urdf_mesh
// (narrate/urdf/validator.hpp) locates them.

#include <string>

#include "narrate/sim/geometry.hpp"

namespace narrate::sim {

/// Reads an STL mesh; throws InputError naming `owner` on an unreadable or unsupported file.
Mesh read_mesh(const std::string& path, const std::string& owner);

}  // namespace narrate::sim
