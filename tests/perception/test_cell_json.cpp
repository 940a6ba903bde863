// Perception's cell as data: every task's cell written as JSON reads back bit for bit, bad
// files are refused naming the file and the element, and a calibration parses from its text.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <limits>
#include <numbers>
#include <sstream>

#include "narrate/core/error.hpp"
#include "narrate/core/tasks.hpp"
#include "narrate/perception/calibration.hpp"
#include "narrate/perception/cell_json.hpp"
#include "narrate/perception/sim_cell.hpp"
#include "narrate/sim/scenes.hpp"
#include "sim_views.hpp"

namespace narrate::perception {
namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;

// The first difference between two values, field by field; bitwise for doubles (-0.0 is not
// 0.0, a NaN is itself), so "equal" means the round trip lost nothing.
class Differences {
 public:
  const std::string& first() const { return first_; }

  void number(const std::string& path, double a, double b) {
    if (std::bit_cast<std::uint64_t>(a) != std::bit_cast<std::uint64_t>(b))
      note(path, shown(a) + " vs " + shown(b));
  }
  void integer(const std::string& path, long a, long b) {
    if (a != b) note(path, std::to_string(a) + " vs " + std::to_string(b));
  }
  void text(const std::string& path, const std::string& a, const std::string& b) {
    if (a != b) note(path, "\"" + a + "\" vs \"" + b + "\"");
  }
  template <typename Matrix>
  void matrix(const std::string& path, const Matrix& a, const Matrix& b) {
    for (Eigen::Index i = 0; i < a.rows(); ++i)
      for (Eigen::Index j = 0; j < a.cols(); ++j)
        number(path + "(" + std::to_string(i) + "," + std::to_string(j) + ")", a(i, j), b(i, j));
  }
  void numbers(const std::string& path, const std::vector<double>& a,
               const std::vector<double>& b) {
    if (count(path, a.size(), b.size()))
      for (std::size_t i = 0; i < a.size(); ++i) number(item(path, i), a[i], b[i]);
  }
  // Whether both lists have the same length (noted when not).
  bool count(const std::string& path, std::size_t a, std::size_t b) {
    integer(path + ".size()", static_cast<long>(a), static_cast<long>(b));
    return a == b;
  }
  static std::string item(const std::string& path, std::size_t i) {
    return path + "[" + std::to_string(i) + "]";
  }

 private:
  static std::string shown(double v) {
    std::ostringstream s;
    s.precision(17);
    s << v;
    return s.str();
  }
  void note(const std::string& path, const std::string& what) {
    if (first_.empty()) first_ = path + ": " + what;
  }
  std::string first_;
};

void compare(Differences& d, const std::string& p, const MarkerEntry& a, const MarkerEntry& b) {
  d.integer(p + ".id", a.id, b.id);
  d.text(p + ".object", a.object, b.object);
  d.text(p + ".face", face_name(a.face), face_name(b.face));
  d.number(p + ".marker_length", a.marker_length, b.marker_length);
  d.number(p + ".edge", a.edge, b.edge);
}

void compare(Differences& d, const std::string& p, const ObjectFrameModel& a,
             const ObjectFrameModel& b) {
  d.text(p + ".name", a.name, b.name);
  d.matrix(p + ".object_from_frame", a.object_from_frame.matrix(), b.object_from_frame.matrix());
  d.number(p + ".size", a.size, b.size);
}

void compare(Differences& d, const std::string& p, const ObjectModel& a, const ObjectModel& b) {
  d.text(p + ".name", a.name, b.name);
  d.text(p + ".shape", shape_name(a.shape), shape_name(b.shape));
  if (d.count(p + ".colours", a.colours.size(), b.colours.size()))
    for (std::size_t i = 0; i < a.colours.size(); ++i)
      d.matrix(Differences::item(p + ".colours", i), a.colours[i], b.colours[i]);
  d.number(p + ".length", a.length, b.length);
  d.number(p + ".width", a.width, b.width);
  d.number(p + ".height", a.height, b.height);
  d.number(p + ".frame_height", a.frame_height, b.frame_height);
  d.matrix(p + ".frame_offset", a.frame_offset, b.frame_offset);
  d.number(p + ".rim_radius", a.rim_radius, b.rim_radius);
  d.number(p + ".rim_inner_radius", a.rim_inner_radius, b.rim_inner_radius);
  d.numbers(p + ".handle_angles", a.handle_angles, b.handle_angles);
  d.integer(p + ".symmetry", a.symmetry, b.symmetry);
  d.number(p + ".size", a.size, b.size);
  if (d.count(p + ".frames", a.frames.size(), b.frames.size()))
    for (std::size_t i = 0; i < a.frames.size(); ++i)
      compare(d, Differences::item(p + ".frames", i), a.frames[i], b.frames[i]);
}

void compare(Differences& d, const std::string& p, const Eigen::AlignedBox3d& a,
             const Eigen::AlignedBox3d& b) {
  d.matrix(p + ".min", a.min(), b.min());
  d.matrix(p + ".max", a.max(), b.max());
}

void compare(Differences& d, const std::string& p, const Fixture& a, const Fixture& b) {
  d.text(p + ".name", a.name, b.name);
  d.matrix(p + ".world_from_fixture", a.world_from_fixture.matrix(), b.world_from_fixture.matrix());
  d.number(p + ".size", a.size, b.size);
  compare(d, p + ".box", a.box, b.box);
  d.number(p + ".top", a.top, b.top);
}

void compare(Differences& d, const std::string& p, const Box& a, const Box& b) {
  d.matrix(p + ".centre", a.centre, b.centre);
  d.matrix(p + ".half_extents", a.half_extents, b.half_extents);
}

void compare(Differences& d, const std::string& p, const ObjectGeometry& a,
             const ObjectGeometry& b) {
  compare(d, p + ".box", a.box, b.box);
  d.number(p + ".rim_height", a.rim_height, b.rim_height);
  d.number(p + ".floor_height", a.floor_height, b.floor_height);
  d.number(p + ".inner_radius", a.inner_radius, b.inner_radius);
  d.number(p + ".outer_radius", a.outer_radius, b.outer_radius);
  compare(d, p + ".basin", a.basin, b.basin);
}

void compare(Differences& d, const std::string& p, const ObjectState& a, const ObjectState& b) {
  d.text(p + ".name", a.name, b.name);
  d.matrix(p + ".position", a.position, b.position);
  d.number(p + ".size", a.size, b.size);
  d.number(p + ".psi", a.psi, b.psi);
  d.matrix(p + ".orientation", a.orientation, b.orientation);
  d.text(p + ".parent", a.parent, b.parent);
  compare(d, p + ".geometry", a.geometry, b.geometry);
  d.number(p + ".stamp", a.stamp, b.stamp);
  d.number(p + ".confidence", a.confidence, b.confidence);
  if (d.count(p + ".cameras", a.cameras.size(), b.cameras.size()))
    for (std::size_t i = 0; i < a.cameras.size(); ++i)
      d.text(Differences::item(p + ".cameras", i), a.cameras[i], b.cameras[i]);
  d.integer(p + ".held", a.held, b.held);
  d.integer(p + ".stale", a.stale, b.stale);
}

// A list compared element by element (after its length).
template <typename T>
void compare_list(Differences& d, const std::string& p, const std::vector<T>& a,
                  const std::vector<T>& b) {
  if (d.count(p, a.size(), b.size()))
    for (std::size_t i = 0; i < a.size(); ++i) compare(d, Differences::item(p, i), a[i], b[i]);
}

void compare(Differences& d, const std::string& p, const DescribedObject& a,
             const DescribedObject& b) {
  compare(d, p + ".state", a.state, b.state);
  d.integer(p + ".fixed", a.fixed, b.fixed);
  d.integer(p + ".symmetry", a.symmetry, b.symmetry);
}

// The first field in which two cells differ ("" when none).
std::string first_difference(const PerceptionCell& a, const PerceptionCell& b) {
  Differences d;
  compare_list(d, "cell.markers", a.cell.markers.entries(), b.cell.markers.entries());
  compare_list(d, "cell.objects", a.cell.objects, b.cell.objects);
  compare_list(d, "cell.fixtures", a.cell.fixtures, b.cell.fixtures);
  compare(d, "cell.workspace", a.cell.workspace, b.cell.workspace);
  d.number("cell.table_height", a.cell.table_height, b.cell.table_height);
  compare_list(d, "objects", a.objects, b.objects);
  return d.first();
}

PerceptionCell cell_of(const sim::SceneSpec& scene) {
  PerceptionCell c;
  c.cell = cell_from_scene(scene);
  c.objects = described_objects(scene, c.cell);
  return c;
}

std::string error_of(const std::string& text) {
  try {
    parse_perception_cell(text, "cell.json");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

// `text` with the first `from` replaced by `to`; the test fails when there is none.
std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

// A cell as a person writes it: the optional keys left out.
const std::string kHandWritten = R"({
  "cell": {
    "markers": [{"id": 3, "object": "blue_cube", "face": "any", "marker_length": 0.03,
                 "edge": 0.04}],
    "objects": [{"name": "sponge", "shape": "block", "colours": [[0.9, 0.8, 0.1]],
                 "length": 0.09, "width": 0.06, "height": 0.035, "frame_height": 0.0175,
                 "frame_offset": [0, 0], "symmetry": 2, "size": 0.09}],
    "fixtures": [{"name": "sink", "size": 0.3, "top": 0.1,
                  "world_from_fixture": {"translation": [0.2, 0, 0],
                                         "rotation": [[0, -1, 0], [1, 0, 0], [0, 0, 1]]}}],
    "workspace": {"min": [-0.5, -0.6, -0.05], "max": [0.5, 0.6, 0.3]},
    "table_height": 0
  },
  "objects": [{"name": "blue_cube", "position": [0, 0, 0], "size": 0.04, "fixed": false,
               "symmetry": 4},
              {"name": "sponge", "position": [0, 0, 0], "size": 0.09, "fixed": false,
               "symmetry": 2}]
})";

TEST(PerceptionCellJson, EveryTaskCellReadsBackFieldForField) {
  for (const std::string& name : task_names())
    for (const std::uint64_t seed : {1u, 7u}) {
      SCOPED_TRACE(name + " seed " + std::to_string(seed));
      const Task task = parse_task(name);
      const PerceptionCell cell = cell_of(sim::make_scene(task, seed));
      // The premise: the cell holds what the task has, so the round trip covers it.
      const bool cubes = task == Task::Stack || task == Task::Pyramid || task == Task::L;
      EXPECT_FALSE(cell.cell.markers.entries().empty());
      EXPECT_EQ(cell.cell.objects.empty(), cubes);
      EXPECT_EQ(!cell.cell.fixtures.empty(), task == Task::MoveWet || task == Task::CookSteak);
      EXPECT_GE(cell.objects.size(), 4u);  // the table and four cubes, or a pan and its handle ...
      EXPECT_TRUE(std::any_of(cell.objects.begin(), cell.objects.end(),
                              [](const auto& d) { return d.fixed; }));
      EXPECT_TRUE(std::any_of(cell.objects.begin(), cell.objects.end(),
                              [](const auto& d) { return d.state.geometry.described(); }));
      if (!cubes) {
        EXPECT_TRUE(std::any_of(cell.objects.begin(), cell.objects.end(),
                                [](const auto& d) { return !d.state.parent.empty(); }));
        EXPECT_TRUE(std::any_of(cell.cell.objects.begin(), cell.cell.objects.end(), [](auto& m) {
          return m.shape == ObjectShape::Pan && !m.frames.empty() && !m.handle_angles.empty();
        }));
      }

      const std::string text = perception_cell_json(cell);
      const PerceptionCell back = parse_perception_cell(text, "cell.json");
      EXPECT_EQ(first_difference(cell, back), "");
      EXPECT_EQ(perception_cell_json(back), text);
    }
}

TEST(PerceptionCellJson, TheComparisonSeesAChangedField) {
  const PerceptionCell cell = cell_of(sim::make_scene(Task::MoveWet, 1));
  ASSERT_EQ(first_difference(cell, cell), "");
  PerceptionCell other = cell;
  other.cell.fixtures[0].box.max().z() = std::nextafter(other.cell.fixtures[0].box.max().z(), 1.0);
  EXPECT_THAT(first_difference(cell, other), StartsWith("cell.fixtures[0].box.max(2,0)"));
  other = cell;
  other.cell.table_height = -0.0;  // equal as a number, another double bit for bit
  EXPECT_THAT(first_difference(cell, other), StartsWith("cell.table_height"));
  other = cell;
  other.objects[1].state.held = true;
  EXPECT_THAT(first_difference(cell, other), StartsWith("objects[1].state.held"));
}

TEST(PerceptionCellJson, HardDoublesReadBackBitForBit) {
  PerceptionCell cell = cell_of(sim::make_scene(Task::Stack, 1));
  for (const double v : {0.1 + 0.2, 1.0 / 3.0, -0.0, 5e-324, 2.2250738585072009e-308,
                         std::numeric_limits<double>::max(), std::nextafter(1.0, 2.0),
                         -123456789.12345679, 1e23, 9007199254740993.0}) {
    cell.cell.table_height = v;
    const PerceptionCell back = parse_perception_cell(perception_cell_json(cell), "cell.json");
    EXPECT_EQ(first_difference(cell, back), "") << v;
  }
}

TEST(PerceptionCellJson, AFileReadsBackAndAMissingOneNamesItsPath) {
  PerceptionCell cell = cell_of(sim::make_scene(Task::CookSteak, 3));
  // What a scene's description leaves at its defaults: an estimate's provenance, a tilted pose.
  ObjectState& steak = cell.objects.back().state;
  steak.psi = 1.0 / 3.0;
  steak.stamp = 12.345;
  steak.confidence = 0.8125;
  steak.cameras = {"front", "side"};
  steak.held = steak.stale = true;
  cell.cell.fixtures[0].world_from_fixture.linear() =
      Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  cell.cell.table_height = 1e-300;
  const std::string path = ::testing::TempDir() + "steak_cell.json";
  std::ofstream(path) << perception_cell_json(cell);
  EXPECT_EQ(first_difference(cell, read_perception_cell(path)), "");
  std::remove(path.c_str());
  try {
    read_perception_cell(path);
    ADD_FAILURE() << "a missing file was read";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr(path));
  }
}

TEST(PerceptionCellJson, AHandWrittenCellLeavesOptionalKeysAtTheirDefaults) {
  const PerceptionCell c = parse_perception_cell(kHandWritten, "cell.json");
  ASSERT_EQ(c.cell.markers.entries().size(), 1u);
  EXPECT_EQ(c.cell.markers.find(3)->face, Face::Any);
  ASSERT_EQ(c.cell.objects.size(), 1u);
  EXPECT_EQ(c.cell.objects[0].rim_radius, 0.0);
  EXPECT_TRUE(c.cell.objects[0].frames.empty());
  ASSERT_EQ(c.cell.fixtures.size(), 1u);
  EXPECT_TRUE(c.cell.fixtures[0].box.isEmpty());
  EXPECT_TRUE(c.cell.fixtures[0].world_from_fixture.linear().isApprox(
      Eigen::AngleAxisd(std::numbers::pi / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix()));
  ASSERT_EQ(c.objects.size(), 2u);
  EXPECT_EQ(c.objects[0].symmetry, 4);
  EXPECT_EQ(c.objects[0].state.stamp, ObjectState{}.stamp);
  EXPECT_EQ(c.objects[0].state.orientation, ObjectState{}.orientation);
  // What it reads writes and reads back the same.
  EXPECT_EQ(first_difference(c, parse_perception_cell(perception_cell_json(c), "again")), "");
}

TEST(PerceptionCellJson, BadInputIsRefusedNamingWhereAndTheElement) {
  ASSERT_EQ(error_of(kHandWritten), "");
  const auto bad = [](const std::string& from, const std::string& to) {
    return error_of(replaced(kHandWritten, from, to));
  };
  EXPECT_THAT(error_of(kHandWritten.substr(0, 40)), StartsWith("cell.json: not JSON: "));
  EXPECT_THAT(error_of("[1, 2]"), StartsWith("cell.json: top level: expected an object"));
  // A missing key, a wrong type, an unknown key.
  EXPECT_THAT(bad(",\n    \"table_height\": 0", ""),
              StartsWith("cell.json: cell.table_height: missing"));
  EXPECT_THAT(bad("\"size\": 0.3,", ""), StartsWith("cell.json: cell.fixtures[0].size: missing"));
  EXPECT_THAT(bad("\"length\": 0.09", "\"length\": \"long\""),
              StartsWith("cell.json: cell.objects[0].length: expected a number, found string"));
  EXPECT_THAT(bad("\"fixed\": false", "\"fixed\": 0"),
              StartsWith("cell.json: objects[0].fixed: expected true or false, found number"));
  EXPECT_THAT(bad("\"id\": 3", "\"id\": 3.5"),
              StartsWith("cell.json: cell.markers[0].id: expected an integer"));
  EXPECT_THAT(bad("\"symmetry\": 2,", "\"symmetry\": 2, \"colour\": 1,"),
              AllOf(StartsWith("cell.json: cell.objects[0]: unknown key \"colour\""),
                    HasSubstr("keys: name, shape")));
  EXPECT_THAT(
      bad("\"objects\": [{\"name\": \"blue_cube\"", "\"objekts\": [{\"name\": \"blue_cube\""),
      StartsWith("cell.json: top level: unknown key \"objekts\""));
  // Unknown names.
  EXPECT_THAT(bad("\"face\": \"any\"", "\"face\": \"top2\""),
              StartsWith("cell.json: cell.markers[0].face: unknown face 'top2' (faces: +x, -x, "
                         "+y, -y, +z, -z, any)"));
  EXPECT_THAT(bad("\"shape\": \"block\"", "\"shape\": \"disc\""),
              StartsWith("cell.json: cell.objects[0].shape: unknown shape 'disc' (shapes: "
                         "block, pan)"));
  // What the marker map refuses: a duplicate id, an id outside the dictionary.
  EXPECT_THAT(bad("\"edge\": 0.04}",
                  "\"edge\": 0.04}, {\"id\": 3, \"object\": \"red_cube\", "
                  "\"face\": \"+z\", \"marker_length\": 0.03, \"edge\": 0.04}"),
              StartsWith("cell.json: cell.markers[1].id: 3 appears twice"));
  EXPECT_THAT(bad("\"id\": 3", "\"id\": 50"), StartsWith("cell.json: cell.markers[0].id: 50"));
  // Sizes: negative, zero, not finite (JSON has no NaN: a NaN is written as null).
  EXPECT_THAT(bad("\"width\": 0.06", "\"width\": -0.06"),
              StartsWith("cell.json: cell.objects[0].width: must be > 0, found -0.06"));
  EXPECT_THAT(bad("\"edge\": 0.04", "\"edge\": 0"),
              StartsWith("cell.json: cell.markers[0]: marker_length and edge must be > 0"));
  EXPECT_THAT(bad("\"height\": 0.035", "\"height\": null"),
              StartsWith("cell.json: cell.objects[0].height: expected a number, found null"));
  // A number beyond double's range is refused by the parser, which cannot say where it was.
  EXPECT_THAT(bad("\"height\": 0.035", "\"height\": 1e999"),
              AllOf(StartsWith("cell.json: not JSON: "), HasSubstr("1e999")));
  EXPECT_THAT(bad("\"size\": 0.04", "\"size\": -1"),
              StartsWith("cell.json: objects[0].size: must be > 0"));
  // Poses, boxes, lists and names.
  EXPECT_THAT(bad("[[0, -1, 0]", "[[0, -2, 0]"),
              StartsWith("cell.json: cell.fixtures[0].world_from_fixture.rotation: must be a "
                         "rotation"));
  EXPECT_THAT(bad("\"min\": [-0.5", "\"min\": [0.7"),
              StartsWith("cell.json: cell.workspace: min must not exceed max"));
  EXPECT_THAT(bad("\"frame_offset\": [0, 0]", "\"frame_offset\": [0, 0, 0]"),
              StartsWith("cell.json: cell.objects[0].frame_offset: expected 2 elements, found 3"));
  EXPECT_THAT(bad("[[0.9, 0.8, 0.1]]", "[[0.9, 1.8, 0.1]]"),
              StartsWith("cell.json: cell.objects[0].colours[0]: linear RGB must lie in [0, 1]"));
  EXPECT_THAT(bad("\"name\": \"sponge\", \"position\"", "\"name\": \"blue_cube\", \"position\""),
              StartsWith("cell.json: objects[1].name: duplicate object \"blue_cube\""));
  EXPECT_THAT(bad("\"symmetry\": 4", "\"symmetry\": 4, \"parent\": \"lid\""),
              StartsWith("cell.json: objects[0].parent: \"lid\" is no other object"));
}

TEST(CalibrationText, ReadsBackWhatCalibrationYamlWrites) {
  const sim::SceneSpec scene = sim::make_scene(Task::CookSteak, 7);
  CameraCalibration c = testing::true_calibration(scene, "side");
  c.reprojection_px = 0.4375;
  c.frames = 4;
  c.markers = 72;
  c.rejected_markers = 3;
  c.info.d = {0.0, 0.0, 0.0, 0.0, 0.0};  // perception reads rectified images only
  const CameraCalibration r = parse_calibration(calibration_yaml(c), "/perception/calibration");
  EXPECT_EQ(r.camera, c.camera);
  EXPECT_EQ(r.date, c.date);
  EXPECT_EQ(r.board, c.board);
  EXPECT_EQ(r.frames, c.frames);
  EXPECT_EQ(r.markers, c.markers);
  EXPECT_EQ(r.rejected_markers, c.rejected_markers);
  EXPECT_NEAR(r.reprojection_px, c.reprojection_px, 1e-6);  // written to 6 digits
  EXPECT_EQ(r.info.width, c.info.width);
  EXPECT_EQ(r.info.height, c.info.height);
  EXPECT_EQ(r.info.distortion_model, c.info.distortion_model);
  EXPECT_EQ(r.info.d, c.info.d);
  EXPECT_EQ(r.info.k, c.info.k);
  EXPECT_EQ(r.info.r, c.info.r);
  EXPECT_EQ(r.info.p, c.info.p);
  // The rotation travels as a quaternion: exact to its last bits, not bit for bit.
  EXPECT_TRUE(r.world_from_camera.matrix().isApprox(c.world_from_camera.matrix(), 1e-12));
  EXPECT_EQ(r.world_from_camera.translation(), c.world_from_camera.translation());
}

TEST(CalibrationText, BadTextIsRefusedNamingWhere) {
  const auto error_of = [](const std::string& text) {
    try {
      parse_calibration(text, "/perception/calibration/front");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_THAT(error_of("camera: front\n"),
              AllOf(StartsWith("/perception/calibration/front"), HasSubstr("date: missing")));
  EXPECT_THAT(error_of("camera: [front\n"),
              AllOf(StartsWith("/perception/calibration/front"), HasSubstr("not YAML")));
  const sim::SceneSpec scene = sim::make_scene(Task::Stack, 1);
  const std::string good = calibration_yaml(testing::true_calibration(scene, "front"));
  EXPECT_THAT(error_of(replaced(good, "quaternion: [", "quaternion: [0.5, ")),
              AllOf(StartsWith("/perception/calibration/front"),
                    HasSubstr("quaternion: expected 4 numbers")));
}

}  // namespace
}  // namespace narrate::perception
