#pragma once
// The marker map: which ArUco id is printed on which object and face, and how large. The cell's
// markers encode the cube's colour (the paper's real setup); the default map is
// perception/config/marker_map.yaml, compiled into the binary.

#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <vector>

namespace narrate::perception {

/// A face of a cube-shaped object, in its own frame; `Any` when every face carries the marker.
enum class Face { PlusX, MinusX, PlusY, MinusY, PlusZ, MinusZ, Any };

/// "+x", "-x", ..., "any".
std::string face_name(Face face);

/// The pose of the marker printed on `face` in the object frame of a cube with edge `edge`:
/// the face's centre, z out of the face, y ("up" of the marker) along the object's +z on a side
/// face and along its +y on the top and bottom faces, x = y cross z. `face` must not be Any.
Eigen::Isometry3d object_from_marker(Face face, double edge);

/// One printed marker.
struct MarkerEntry {
  int id = -1;
  std::string object;  ///< the object's name, e.g. "blue_cube"
  Face face = Face::Any;
  double marker_length = 0.0;  ///< printed black square's side (border included), m
  double edge = 0.0;           ///< the cube's edge, m (its centre is edge / 2 behind the face)
};

/// Which id is which object and face.
class MarkerMap {
 public:
  MarkerMap() = default;
  /// Throws InputError for an id outside DICT_4X4_50 (0-49), a duplicate id, or sizes <= 0.
  explicit MarkerMap(std::vector<MarkerEntry> entries);

  const MarkerEntry* find(int id) const;
  const std::vector<MarkerEntry>& entries() const { return entries_; }
  /// The objects the map names, in the order they first appear.
  std::vector<std::string> objects() const;

 private:
  std::vector<MarkerEntry> entries_;
};

/// Parses a marker map from YAML text (`dictionary: DICT_4X4_50`, `markers: [{id, object,
/// face, marker_length, edge}]`); throws InputError naming `where`, the line and the key.
MarkerMap parse_marker_map(const std::string& yaml_text, const std::string& where);
/// The map compiled into the binary (perception/config/marker_map.yaml).
const MarkerMap& default_marker_map();
/// The text of the default map.
const std::string& default_marker_map_yaml();

}  // namespace narrate::perception
