#pragma once
// Perception's knowledge of a cell as data: a file a person writes for a real cell, or the text
// of the latched sample the simulator publishes on /perception/cell, so the perception process
// needs no scene factory. The JSON mirrors the structs key for key:
//   {"cell": {"markers": [{"id", "object", "face", "marker_length", "edge"}],
//             "objects": [{"name", "shape", "colours": [[r, g, b]], "length", "width", "height",
//                          "frame_height", "frame_offset": [x, y], "rim_radius",
//                          "rim_inner_radius", "handle_angles": [..], "symmetry", "size",
//                          "frames": [{"name", "object_from_frame", "size"}]}],
//             "fixtures": [{"name", "world_from_fixture", "size", "box", "top"}],
//             "workspace": {"min": [..3], "max": [..3]}, "table_height"},
//    "objects": [{"name", "position", "size", "psi", "orientation": [qx, qy, qz, qw], "parent",
//                 "geometry": {"box", "rim_height", "floor_height", "inner_radius",
//                              "outer_radius", "basin"},
//                 "stamp", "confidence", "cameras", "held", "stale", "fixed", "symmetry"}]}
// A pose is {"translation": [..3], "rotation": [[..3], [..3], [..3]]} (rows, orthonormal), a
// geometry box {"centre": [..3], "half_extents": [..3]}, a face "+x" .. "-z" or "any", a shape
// "block" or "pan". Every key is required but these, which default to the structs' defaults:
// an object model's rim_radius, rim_inner_radius, handle_angles and frames; a fixture's box
// (absent: empty, nothing left out of the clouds); an object's parent, geometry (and each of its
// keys), stamp, confidence, cameras, held and stale (an estimate's provenance).

#include <string>
#include <string_view>
#include <vector>

#include "narrate/perception/scene_estimator.hpp"
#include "narrate/perception/scene_tracker.hpp"

namespace narrate::perception {

/// Perception's knowledge of a cell: what it looks for (marker map, object models, fixtures,
/// workspace, table height) and every object as its description gives it. A person writes it
/// for a real cell; the simulator publishes its scene's on /perception/cell.
struct PerceptionCell {
  CellDescription cell;
  std::vector<DescribedObject> objects;
};

/// "block" or "pan".
std::string shape_name(ObjectShape shape);

/// The cell as JSON text (indented); every double written so it reads back as the same double.
std::string perception_cell_json(const PerceptionCell& cell);
/// Parses perception_cell_json's text. Throws InputError naming `where` (a path or a topic) and
/// the element as a JSON path ("cell.json: cell.objects[2].rim_radius: expected a number, found
/// string"): not JSON, a missing or unknown key, a wrong type, an unknown name, a value out of
/// range, or what MarkerMap and validate_scene refuse (a duplicate marker id or object name).
PerceptionCell parse_perception_cell(std::string_view json, const std::string& where);
/// Reads a file of it; throws InputError naming the path.
PerceptionCell read_perception_cell(const std::string& path);

}  // namespace narrate::perception
