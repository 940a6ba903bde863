// Perception's cell as JSON: written key for key from the structs, read back with every key,
// type and range checked, each error naming the element by its JSON path.

#include "narrate/perception/cell_json.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <limits>
#include <set>

#include "narrate/core/error.hpp"

namespace narrate::perception {
namespace {

// Ordered: the text lists the keys in the structs' order, for the person reading it.
using json = nlohmann::ordered_json;
using Keys = std::initializer_list<const char*>;

constexpr Face kFaces[] = {Face::PlusX, Face::MinusX, Face::PlusY, Face::MinusY,
                           Face::PlusZ, Face::MinusZ, Face::Any};
constexpr ObjectShape kShapes[] = {ObjectShape::Block, ObjectShape::Pan};

// ---- Writing. nlohmann writes the shortest text that reads back as the same double.

template <typename Vector>
json numbers_json(const Vector& v) {
  json j = json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) j.push_back(v[i]);
  return j;
}

json pose_json(const Eigen::Isometry3d& pose) {
  json rows = json::array();
  for (int i = 0; i < 3; ++i) rows.push_back(numbers_json(pose.linear().row(i)));
  return {{"translation", numbers_json(pose.translation())}, {"rotation", rows}};
}

json aligned_box_json(const Eigen::AlignedBox3d& box) {
  return {{"min", numbers_json(box.min())}, {"max", numbers_json(box.max())}};
}

json box_json(const Box& box) {
  return {{"centre", numbers_json(box.centre)}, {"half_extents", numbers_json(box.half_extents)}};
}

json marker_json(const MarkerEntry& e) {
  return {{"id", e.id},
          {"object", e.object},
          {"face", face_name(e.face)},
          {"marker_length", e.marker_length},
          {"edge", e.edge}};
}

json model_json(const ObjectModel& m) {
  json colours = json::array();
  for (const auto& c : m.colours) colours.push_back(numbers_json(c));
  json frames = json::array();
  for (const auto& f : m.frames)
    frames.push_back({{"name", f.name},
                      {"object_from_frame", pose_json(f.object_from_frame)},
                      {"size", f.size}});
  return {{"name", m.name},
          {"shape", shape_name(m.shape)},
          {"colours", colours},
          {"length", m.length},
          {"width", m.width},
          {"height", m.height},
          {"frame_height", m.frame_height},
          {"frame_offset", numbers_json(m.frame_offset)},
          {"rim_radius", m.rim_radius},
          {"rim_inner_radius", m.rim_inner_radius},
          {"handle_angles", m.handle_angles},
          {"symmetry", m.symmetry},
          {"size", m.size},
          {"frames", frames}};
}

json fixture_json(const Fixture& f) {
  json j = {{"name", f.name}, {"world_from_fixture", pose_json(f.world_from_fixture)}};
  j["size"] = f.size;
  // An empty box has no bounds worth writing; it reads back as Eigen's empty box.
  if (!f.box.isEmpty()) j["box"] = aligned_box_json(f.box);
  j["top"] = f.top;
  return j;
}

json geometry_json(const ObjectGeometry& g) {
  return {{"box", box_json(g.box)},         {"rim_height", g.rim_height},
          {"floor_height", g.floor_height}, {"inner_radius", g.inner_radius},
          {"outer_radius", g.outer_radius}, {"basin", box_json(g.basin)}};
}

json described_json(const DescribedObject& d) {
  const ObjectState& s = d.state;
  return {{"name", s.name},
          {"position", numbers_json(s.position)},
          {"size", s.size},
          {"psi", s.psi},
          {"orientation", numbers_json(s.orientation)},
          {"parent", s.parent},
          {"geometry", geometry_json(s.geometry)},
          {"stamp", s.stamp},
          {"confidence", s.confidence},
          {"cameras", s.cameras},
          {"held", s.held},
          {"stale", s.stale},
          {"fixed", d.fixed},
          {"symmetry", d.symmetry}};
}

json cell_json(const CellDescription& c) {
  json markers = json::array(), models = json::array(), fixtures = json::array();
  for (const auto& e : c.markers.entries()) markers.push_back(marker_json(e));
  for (const auto& m : c.objects) models.push_back(model_json(m));
  for (const auto& f : c.fixtures) fixtures.push_back(fixture_json(f));
  return {{"markers", markers},
          {"objects", models},
          {"fixtures", fixtures},
          {"workspace", aligned_box_json(c.workspace)},
          {"table_height", c.table_height}};
}

// ---- Reading.

// A JSON value and its path from the root ("cell.objects[2].rim_radius"; the root's is "").
struct Node {
  const json& value;
  std::string path;

  bool has(const char* key) const { return value.contains(key); }
  std::string key_path(const char* key) const { return path.empty() ? key : path + "." + key; }
  Node operator[](const char* key) const { return {value.at(key), key_path(key)}; }
  Node operator[](std::size_t i) const {
    return {value.at(i), path + "[" + std::to_string(i) + "]"};
  }
};

std::string shown(double v) { return json(v).dump(); }

// Checked reads; every error names `where` and the node's path.
class Reader {
 public:
  explicit Reader(std::string where) : where_(std::move(where)) {}

  [[noreturn]] void fail(const std::string& path, const std::string& what) const {
    throw InputError(where_ + ": " + (path.empty() ? "top level" : path) + ": " + what);
  }
  [[noreturn]] void fail(const Node& n, const std::string& what) const { fail(n.path, what); }

  // An object whose keys are all `required` and some `optional`.
  void object(const Node& n, Keys required, Keys optional = {}) const {
    if (!n.value.is_object()) fail(n, "expected an object, found " + type(n));
    for (const auto& [key, value] : n.value.items())
      if (!listed(key, required) && !listed(key, optional))
        fail(n, "unknown key \"" + key + "\" (keys: " + list(required, optional) + ")");
    for (const char* key : required)
      if (!n.has(key)) fail(n.key_path(key), "missing");
  }
  double number(const Node& n) const {
    if (!n.value.is_number()) fail(n, "expected a number, found " + type(n));
    const double v = n.value.get<double>();
    if (!std::isfinite(v)) fail(n, "must be finite");
    return v;
  }
  double positive(const Node& n) const {
    const double v = number(n);
    if (!(v > 0.0)) fail(n, "must be > 0, found " + shown(v));
    return v;
  }
  double non_negative(const Node& n) const {
    const double v = number(n);
    if (!(v >= 0.0)) fail(n, "must be >= 0, found " + shown(v));
    return v;
  }
  int integer(const Node& n) const {
    if (!n.value.is_number_integer()) fail(n, "expected an integer, found " + type(n));
    using limits = std::numeric_limits<int>;
    const bool fits = n.value.is_number_unsigned()
                          ? n.value.get<std::uint64_t>() <= std::uint64_t{limits::max()}
                          : n.value.get<std::int64_t>() >= limits::min() &&
                                n.value.get<std::int64_t>() <= limits::max();
    if (!fits) fail(n, "out of range for an integer");
    return n.value.get<int>();
  }
  bool boolean(const Node& n) const {
    if (!n.value.is_boolean()) fail(n, "expected true or false, found " + type(n));
    return n.value.get<bool>();
  }
  std::string text(const Node& n) const {
    if (!n.value.is_string()) fail(n, "expected a string, found " + type(n));
    return n.value.get<std::string>();
  }
  std::string name(const Node& n) const {
    std::string s = text(n);
    if (s.empty()) fail(n, "must not be empty");
    return s;
  }
  // An array of `size` elements (0: any number).
  std::size_t array(const Node& n, std::size_t size = 0) const {
    if (!n.value.is_array()) fail(n, "expected an array, found " + type(n));
    if (size > 0 && n.value.size() != size)
      fail(n, "expected " + std::to_string(size) + " elements, found " +
                  std::to_string(n.value.size()));
    return n.value.size();
  }
  template <int N>
  Eigen::Matrix<double, N, 1> vector(const Node& n) const {
    array(n, N);
    Eigen::Matrix<double, N, 1> v;
    for (int i = 0; i < N; ++i) v[i] = number(n[static_cast<std::size_t>(i)]);
    return v;
  }
  std::vector<double> numbers(const Node& n) const {
    std::vector<double> v(array(n));
    for (std::size_t i = 0; i < v.size(); ++i) v[i] = number(n[i]);
    return v;
  }
  std::vector<std::string> texts(const Node& n) const {
    std::vector<std::string> v(array(n));
    for (std::size_t i = 0; i < v.size(); ++i) v[i] = text(n[i]);
    return v;
  }
  // One of `all` by its name.
  template <typename Enum, std::size_t N>
  Enum named(const Node& n, const Enum (&all)[N], std::string (*name_of)(Enum),
             const char* what) const {
    const std::string s = text(n);
    std::string names;
    for (Enum e : all) {
      if (name_of(e) == s) return e;
      names += (names.empty() ? "" : ", ") + name_of(e);
    }
    fail(n, std::string("unknown ") + what + " '" + s + "' (" + what + "s: " + names + ")");
  }

 private:
  static std::string type(const Node& n) { return n.value.type_name(); }
  static bool listed(const std::string& key, Keys keys) {
    for (const char* k : keys)
      if (key == k) return true;
    return false;
  }
  static std::string list(Keys required, Keys optional) {
    std::string s;
    for (Keys keys : {required, optional})
      for (const char* k : keys) s += (s.empty() ? "" : ", ") + std::string(k);
    return s;
  }

  std::string where_;
};

Eigen::Isometry3d read_pose(const Reader& r, const Node& n) {
  r.object(n, {"translation", "rotation"});
  const Node rows = n["rotation"];
  r.array(rows, 3);
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  for (std::size_t i = 0; i < 3; ++i)
    pose.linear().row(static_cast<int>(i)) = r.vector<3>(rows[i]).transpose();
  // Rows written by hand to six digits are orthonormal to about 1e-6.
  const Eigen::Matrix3d& m = pose.linear();
  if (!((m * m.transpose() - Eigen::Matrix3d::Identity()).norm() < 1e-5 && m.determinant() > 0))
    r.fail(rows, "must be a rotation (orthonormal rows, determinant +1)");
  pose.translation() = r.vector<3>(n["translation"]);
  return pose;
}

Eigen::AlignedBox3d read_aligned_box(const Reader& r, const Node& n) {
  r.object(n, {"min", "max"});
  const Eigen::AlignedBox3d box(r.vector<3>(n["min"]), r.vector<3>(n["max"]));
  if (!(box.min().array() <= box.max().array()).all()) r.fail(n, "min must not exceed max");
  return box;
}

Box read_box(const Reader& r, const Node& n) {
  r.object(n, {"centre", "half_extents"});
  return {r.vector<3>(n["centre"]), r.vector<3>(n["half_extents"])};
}

MarkerEntry read_marker(const Reader& r, const Node& n) {
  r.object(n, {"id", "object", "face", "marker_length", "edge"});
  MarkerEntry e;
  e.id = r.integer(n["id"]);
  e.object = r.text(n["object"]);
  e.face = r.named(n["face"], kFaces, face_name, "face");
  e.marker_length = r.number(n["marker_length"]);
  e.edge = r.number(n["edge"]);
  return e;
}

// The ids, the objects and the sizes checked as MarkerMap checks a map from YAML.
MarkerMap read_markers(const Reader& r, const Node& n, const std::string& where) {
  std::vector<MarkerEntry> entries;
  for (std::size_t i = 0, count = r.array(n); i < count; ++i)
    entries.push_back(read_marker(r, n[i]));
  try {
    return MarkerMap(std::move(entries));
  } catch (const InputError& e) {
    throw InputError(where + ": cell." + e.what());
  }
}

ObjectFrameModel read_frame_model(const Reader& r, const Node& n) {
  r.object(n, {"name", "object_from_frame", "size"});
  ObjectFrameModel f;
  f.name = r.name(n["name"]);
  f.object_from_frame = read_pose(r, n["object_from_frame"]);
  f.size = r.non_negative(n["size"]);
  return f;
}

// The pan's wall: optional keys (a block has none), radii that make a wall.
void read_rim(const Reader& r, const Node& n, ObjectModel& m) {
  if (n.has("rim_radius")) m.rim_radius = r.non_negative(n["rim_radius"]);
  if (n.has("rim_inner_radius")) m.rim_inner_radius = r.non_negative(n["rim_inner_radius"]);
  if (m.rim_inner_radius > m.rim_radius)
    r.fail(n.key_path("rim_inner_radius"), "must not exceed rim_radius");
  if (m.shape == ObjectShape::Pan && !(m.rim_radius > 0.0))
    r.fail(n.key_path("rim_radius"), "a pan needs rim_radius > 0");
  if (n.has("handle_angles")) m.handle_angles = r.numbers(n["handle_angles"]);
}

ObjectModel read_model(const Reader& r, const Node& n) {
  r.object(n,
           {"name", "shape", "colours", "length", "width", "height", "frame_height", "frame_offset",
            "symmetry", "size"},
           {"rim_radius", "rim_inner_radius", "handle_angles", "frames"});
  ObjectModel m;
  m.name = r.name(n["name"]);
  m.shape = r.named(n["shape"], kShapes, shape_name, "shape");
  const Node colours = n["colours"];
  if (r.array(colours) == 0)
    r.fail(colours, "at least one colour is needed (objects are told by it)");
  for (std::size_t i = 0; i < colours.value.size(); ++i) {
    const Eigen::Vector3d c = r.vector<3>(colours[i]);
    if (!((c.array() >= 0.0).all() && (c.array() <= 1.0).all()))
      r.fail(colours[i], "linear RGB must lie in [0, 1]");
    m.colours.push_back(c);
  }
  m.length = r.positive(n["length"]);
  m.width = r.positive(n["width"]);
  m.height = r.positive(n["height"]);
  m.frame_height = r.number(n["frame_height"]);
  m.frame_offset = r.vector<2>(n["frame_offset"]);
  read_rim(r, n, m);
  m.symmetry = r.integer(n["symmetry"]);
  if (m.symmetry < 1) r.fail(n["symmetry"], "must be >= 1");
  m.size = r.non_negative(n["size"]);
  if (n.has("frames"))
    for (std::size_t i = 0, count = r.array(n["frames"]); i < count; ++i)
      m.frames.push_back(read_frame_model(r, n["frames"][i]));
  return m;
}

Fixture read_fixture(const Reader& r, const Node& n) {
  r.object(n, {"name", "world_from_fixture", "size", "top"}, {"box"});
  Fixture f;
  f.name = r.name(n["name"]);
  f.world_from_fixture = read_pose(r, n["world_from_fixture"]);
  f.size = r.non_negative(n["size"]);
  if (n.has("box")) f.box = read_aligned_box(r, n["box"]);
  f.top = r.number(n["top"]);
  return f;
}

// Names must tell the elements of a list apart.
template <typename T>
void unique_names(const Reader& r, const Node& list, const std::vector<T>& items) {
  std::set<std::string> names;
  for (std::size_t i = 0; i < items.size(); ++i)
    if (!names.insert(items[i].name).second)
      r.fail(list[i]["name"], "duplicate name \"" + items[i].name + "\"");
}

CellDescription read_cell(const Reader& r, const Node& n, const std::string& where) {
  r.object(n, {"markers", "objects", "fixtures", "workspace", "table_height"});
  CellDescription c;
  c.markers = read_markers(r, n["markers"], where);
  for (std::size_t i = 0, count = r.array(n["objects"]); i < count; ++i)
    c.objects.push_back(read_model(r, n["objects"][i]));
  unique_names(r, n["objects"], c.objects);
  for (std::size_t i = 0, count = r.array(n["fixtures"]); i < count; ++i)
    c.fixtures.push_back(read_fixture(r, n["fixtures"][i]));
  unique_names(r, n["fixtures"], c.fixtures);
  c.workspace = read_aligned_box(r, n["workspace"]);
  c.table_height = r.number(n["table_height"]);
  return c;
}

ObjectGeometry read_geometry(const Reader& r, const Node& n) {
  r.object(n, {}, {"box", "rim_height", "floor_height", "inner_radius", "outer_radius", "basin"});
  ObjectGeometry g;
  if (n.has("box")) g.box = read_box(r, n["box"]);
  for (const auto& [key, field] : {std::pair{"rim_height", &ObjectGeometry::rim_height},
                                   std::pair{"floor_height", &ObjectGeometry::floor_height},
                                   std::pair{"inner_radius", &ObjectGeometry::inner_radius},
                                   std::pair{"outer_radius", &ObjectGeometry::outer_radius}})
    if (n.has(key)) g.*field = r.number(n[key]);
  if (n.has("basin")) g.basin = read_box(r, n["basin"]);
  return g;
}

// The estimate's provenance: a description leaves it at ObjectState's defaults.
void read_provenance(const Reader& r, const Node& n, ObjectState& s) {
  if (n.has("stamp")) s.stamp = r.number(n["stamp"]);
  if (n.has("confidence")) {
    s.confidence = r.number(n["confidence"]);
    if (!(s.confidence >= 0.0 && s.confidence <= 1.0))
      r.fail(n["confidence"], "must lie in [0, 1], found " + shown(s.confidence));
  }
  if (n.has("cameras")) s.cameras = r.texts(n["cameras"]);
  if (n.has("held")) s.held = r.boolean(n["held"]);
  if (n.has("stale")) s.stale = r.boolean(n["stale"]);
}

DescribedObject read_described(const Reader& r, const Node& n) {
  r.object(n, {"name", "position", "size", "fixed", "symmetry"},
           {"psi", "orientation", "parent", "geometry", "stamp", "confidence", "cameras", "held",
            "stale"});
  DescribedObject d;
  ObjectState& s = d.state;
  s.name = r.text(n["name"]);
  s.position = r.vector<3>(n["position"]);
  s.size = r.number(n["size"]);
  if (n.has("psi")) s.psi = r.number(n["psi"]);
  if (n.has("orientation")) s.orientation = r.vector<4>(n["orientation"]);
  if (n.has("parent")) s.parent = r.text(n["parent"]);
  if (n.has("geometry")) s.geometry = read_geometry(r, n["geometry"]);
  read_provenance(r, n, s);
  d.fixed = r.boolean(n["fixed"]);
  d.symmetry = r.integer(n["symmetry"]);
  if (d.symmetry < 1) r.fail(n["symmetry"], "must be >= 1");
  return d;
}

// Names, sizes, orientations, geometry and parents checked as the planner's scene is checked
// (validate_scene wants an arm: a default one, which no object may be named after).
void validate_objects(const std::vector<DescribedObject>& objects, const std::string& where) {
  SceneState scene;
  scene.arms.emplace_back();
  for (const auto& d : objects) scene.objects.push_back(d.state);
  try {
    validate_scene(scene);
  } catch (const InputError& e) {
    throw InputError(where + ": " + e.what());
  }
}

}  // namespace

std::string shape_name(ObjectShape shape) {
  switch (shape) {
    case ObjectShape::Block:
      return "block";
    case ObjectShape::Pan:
      return "pan";
  }
  return "?";
}

std::string perception_cell_json(const PerceptionCell& cell) {
  json objects = json::array();
  for (const auto& d : cell.objects) objects.push_back(described_json(d));
  return json{{"cell", cell_json(cell.cell)}, {"objects", objects}}.dump(2);
}

PerceptionCell parse_perception_cell(std::string_view text, const std::string& where) {
  json root;
  try {
    root = json::parse(text);
  } catch (const json::exception& e) {  // a syntax error, or a number beyond a double's range
    throw InputError(where + ": not JSON: " + e.what());
  }
  const Reader r(where);
  // Paths start at the root's keys: "cell.markers[0]", "objects[2]".
  const Node top{root, ""};
  r.object(top, {"cell", "objects"});
  PerceptionCell out;
  out.cell = read_cell(r, top["cell"], where);
  const Node objects = top["objects"];
  for (std::size_t i = 0, count = r.array(objects); i < count; ++i)
    out.objects.push_back(read_described(r, objects[i]));
  validate_objects(out.objects, where);
  return out;
}

PerceptionCell read_perception_cell(const std::string& path) {
  return parse_perception_cell(read_text_file(path), path);
}

}  // namespace narrate::perception
