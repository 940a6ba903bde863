// The marker map: parsing (YAML, every key checked) and the face geometry of a cube's markers.

#include "narrate/perception/marker_map.hpp"

#include <yaml-cpp/yaml.h>

#include <set>

#include "narrate/core/error.hpp"
#include "yaml_fields.hpp"

namespace narrate::perception {

namespace embedded {
const std::string& marker_map_yaml();
}

std::string face_name(Face face) {
  switch (face) {
    case Face::PlusX:
      return "+x";
    case Face::MinusX:
      return "-x";
    case Face::PlusY:
      return "+y";
    case Face::MinusY:
      return "-y";
    case Face::PlusZ:
      return "+z";
    case Face::MinusZ:
      return "-z";
    case Face::Any:
      return "any";
  }
  return "?";
}

Eigen::Isometry3d object_from_marker(Face face, double edge) {
  Eigen::Vector3d n = Eigen::Vector3d::Zero();
  switch (face) {
    case Face::PlusX:
      n.x() = 1;
      break;
    case Face::MinusX:
      n.x() = -1;
      break;
    case Face::PlusY:
      n.y() = 1;
      break;
    case Face::MinusY:
      n.y() = -1;
      break;
    case Face::PlusZ:
      n.z() = 1;
      break;
    case Face::MinusZ:
      n.z() = -1;
      break;
    case Face::Any:
      throw std::logic_error("object_from_marker: a face, not Any");
  }
  const Eigen::Vector3d up = n.z() != 0 ? Eigen::Vector3d::UnitY() : Eigen::Vector3d::UnitZ();
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear().col(0) = up.cross(n);
  t.linear().col(1) = up;
  t.linear().col(2) = n;
  t.translation() = 0.5 * edge * n;
  return t;
}

MarkerMap::MarkerMap(std::vector<MarkerEntry> entries) : entries_(std::move(entries)) {
  std::set<int> ids;
  for (std::size_t i = 0; i < entries_.size(); ++i) {
    const MarkerEntry& e = entries_[i];
    const std::string at = "markers[" + std::to_string(i) + "]";
    if (e.id < 0 || e.id >= 50)
      throw InputError(at + ".id: " + std::to_string(e.id) + " is not in DICT_4X4_50 (0-49)");
    if (!ids.insert(e.id).second)
      throw InputError(at + ".id: " + std::to_string(e.id) + " appears twice");
    if (e.object.empty()) throw InputError(at + ".object: must not be empty");
    if (!(e.marker_length > 0.0) || !(e.edge > 0.0) || e.marker_length > e.edge)
      throw InputError(at + ": marker_length and edge must be > 0, marker_length <= edge");
  }
}

const MarkerEntry* MarkerMap::find(int id) const {
  for (const auto& e : entries_)
    if (e.id == id) return &e;
  return nullptr;
}

std::vector<std::string> MarkerMap::objects() const {
  std::vector<std::string> out;
  for (const auto& e : entries_)
    if (std::find(out.begin(), out.end(), e.object) == out.end()) out.push_back(e.object);
  return out;
}

MarkerMap parse_marker_map(const std::string& text, const std::string& where) {
  const YAML::Node root = yaml::load(text, where);
  yaml::only_keys(root, where, {"dictionary", "markers"});
  const std::string dict = yaml::text(root, "dictionary", where);
  if (dict != "DICT_4X4_50")
    throw InputError(yaml::at(root["dictionary"], where) +
                     "dictionary: only DICT_4X4_50 is drawn "
                     "and detected, found " +
                     dict);
  const YAML::Node list = root["markers"];
  if (!list || !list.IsSequence())
    throw InputError(yaml::at(root, where) + "markers: expected a list");
  std::vector<MarkerEntry> entries;
  for (std::size_t i = 0; i < list.size(); ++i) {
    const YAML::Node m = list[i];
    const std::string& ctx = where;  // errors name the file and the line
    yaml::only_keys(m, ctx, {"id", "object", "face", "marker_length", "edge"});
    MarkerEntry e;
    e.id = yaml::integer(m, "id", ctx);
    e.object = yaml::text(m, "object", ctx);
    const std::string face = yaml::text(m, "face", ctx);
    bool known = false;
    for (Face f : {Face::PlusX, Face::MinusX, Face::PlusY, Face::MinusY, Face::PlusZ, Face::MinusZ,
                   Face::Any})
      if (face_name(f) == face) {
        e.face = f;
        known = true;
      }
    if (!known)
      throw InputError(yaml::at(m["face"], ctx) + "face: \"" + face +
                       "\" is not one of +x, -x, +y, -y, +z, -z, any");
    e.marker_length = yaml::number(m, "marker_length", ctx);
    e.edge = yaml::number(m, "edge", ctx);
    entries.push_back(e);
  }
  try {
    return MarkerMap(std::move(entries));
  } catch (const InputError& e) {
    throw InputError(where + ": " + e.what());
  }
}

const std::string& default_marker_map_yaml() { return embedded::marker_map_yaml(); }

const MarkerMap& default_marker_map() {
  static const MarkerMap map =
      parse_marker_map(embedded::marker_map_yaml(), "perception/config/marker_map.yaml");
  return map;
}

}  // namespace narrate::perception
