// Task scenes. Layout: world z up, table top at z = 0; the single arm stands at x = -0.45 facing
// +x, two arms stand side by side at x = -0.4, y = +-0.3 ("left" on +y). Objects lie 0.3-0.7 m
// from the bases that need them, where a Panda reaches down comfortably (its limit with the hand
// pointing down is about 0.8 m).

#include "narrate/sim/scenes.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <numbers>

#include "narrate/core/error.hpp"
#include "narrate/sim/bounds.hpp"

namespace narrate::sim {
namespace {

constexpr double kPi = std::numbers::pi;

// splitmix64: a tiny generator whose output is fixed by the standard integer arithmetic, so a
// seed gives the same scene with every compiler and library (std distributions do not promise).
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : state_(seed ^ 0x6a09e667f3bcc908ull) {}
  std::uint64_t next() {
    std::uint64_t z = (state_ += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  }
  double uniform(double lo, double hi) {
    return lo + (hi - lo) * static_cast<double>(next() >> 11) * 0x1.0p-53;
  }

 private:
  std::uint64_t state_;
};

Quat yaw_quat(double yaw) { return Quat(Eigen::AngleAxisd(yaw, Vec3::UnitZ())); }
Pose at(double x, double y, double z, double yaw = 0.0) { return {Vec3(x, y, z), yaw_quat(yaw)}; }

ObjectPart part(const std::string& name, const Shape& shape, const Pose& pose, const Rgba& colour,
                int marker = -1, bool collides = true) {
  ObjectPart p;
  p.name = name;
  p.shape = shape;
  p.pose = pose;
  p.appearance.colour = colour;
  p.appearance.marker_id = marker;
  p.collides = collides;
  return p;
}

const Rgba kTableTop{0.76, 0.62, 0.45, 1.0};
const Rgba kTableLeg{0.45, 0.33, 0.22, 1.0};
const Rgba kFloor{0.55, 0.56, 0.58, 1.0};
const Rgba kSteel{0.72, 0.74, 0.77, 1.0};
const Rgba kPanBody{0.18, 0.18, 0.20, 1.0};
const Rgba kHandle{0.08, 0.08, 0.08, 1.0};

// Table top 1.2 x 1.5 m (x from -0.7 to 0.5), 4 cm thick, legs to the floor 0.76 m below; an
// optional rectangular opening (for a sink) is left by building the top from four boards.
ObjectSpec table(const Vec3* hole_min = nullptr, const Vec3* hole_max = nullptr) {
  ObjectSpec t;
  t.name = "table";
  t.mass = 0.0;
  t.size = 1.2;
  t.material.friction = 0.5;
  const double x0 = -0.7, x1 = 0.5, y0 = -0.75, y1 = 0.75, th = 0.04;
  auto board = [&](const std::string& name, double ax, double bx, double ay, double by) {
    if (bx - ax <= 1e-6 || by - ay <= 1e-6) return;
    t.parts.push_back(part(name, Shape::box(Vec3(bx - ax, by - ay, th)),
                           at(0.5 * (ax + bx), 0.5 * (ay + by), -th / 2), kTableTop));
  };
  if (hole_min && hole_max) {
    board("top", x0, hole_min->x(), y0, y1);
    board("top", hole_max->x(), x1, y0, y1);
    board("top", hole_min->x(), hole_max->x(), y0, hole_min->y());
    board("top", hole_min->x(), hole_max->x(), hole_max->y(), y1);
  } else {
    board("top", x0, x1, y0, y1);
  }
  const double leg_h = 0.72;
  for (double x : {x0 + 0.05, x1 - 0.05})
    for (double y : {y0 + 0.05, y1 - 0.05})
      t.parts.push_back(part("leg", Shape::box(Vec3(0.05, 0.05, leg_h)), at(x, y, -th - leg_h / 2),
                             kTableLeg, -1, false));
  t.parts.push_back(part("floor", Shape::box(Vec3(6.0, 6.0, 0.01)), at(0, 0, -th - leg_h - 0.005),
                         kFloor, -1, false));
  // The table's shade on the floor (shadows are cast only above the table top).
  t.parts.push_back(part("shade", Shape::box(Vec3(x1 - x0 + 0.1, y1 - y0 + 0.1, 0.001)),
                         at(0.5 * (x0 + x1) - 0.08, 0.5 * (y0 + y1) + 0.1, -th - leg_h + 0.0005),
                         Rgba{0.40, 0.41, 0.43, 1.0}, -1, false));
  return t;
}

ObjectSpec cube(const std::string& colour_name, const Rgba& colour, int marker, const Pose& pose,
                double edge) {
  ObjectSpec c;
  c.name = colour_name + "_cube";
  c.mass = 0.05;
  c.size = edge;
  c.material.friction = 0.8;
  c.material.spinning_friction = 0.001;
  c.parts.push_back(part("", Shape::box(Vec3::Constant(edge)), Pose{}, colour, marker));
  c.pose = pose;
  return c;
}

// A frying pan, frame at the centre of the underside of its base: a 6 mm base disc, a 4.5 cm
// wall of 24 staves, and one handle along -x of the pan or two along +-y.
ObjectSpec pan(const Pose& pose, bool two_handles, SceneGeometry& g) {
  ObjectSpec p;
  p.name = "pan";
  p.mass = two_handles ? 0.9 : 1.2;  // a 24 cm steel frying pan with one handle weighs ~1.2 kg
  const double r = 0.12, base = 0.006, wall_h = 0.045, wall_t = 0.006;
  p.size = 2 * r;
  p.material.friction = 0.6;
  p.material.spinning_friction = 0.1;
  p.parts.push_back(part("base", Shape::cylinder(r, base), at(0, 0, base / 2), kPanBody));
  const int staves = 24;
  const double stave_len = 2 * r * std::tan(kPi / staves) + 0.002;
  for (int i = 0; i < staves; ++i) {
    const double a = 2 * kPi * i / staves;
    const double rc = r - wall_t / 2;
    p.parts.push_back(part("wall", Shape::box(Vec3(wall_t, stave_len, wall_h)),
                           at(rc * std::cos(a), rc * std::sin(a), base + wall_h / 2, a), kPanBody));
  }
  const double handle_len = 0.13, handle_w = 0.022, handle_t = 0.024, handle_z = 0.03;
  auto handle = [&](const std::string& name, double angle) {
    const double c = r + handle_len / 2 - 0.004;
    p.parts.push_back(part(name, Shape::box(Vec3(handle_len, handle_w, handle_t)),
                           at(c * std::cos(angle), c * std::sin(angle), handle_z, angle), kHandle));
    // Grasp point: the middle of the handle's outer half, gripper yaw across the handle.
    const double gp = r + 0.6 * handle_len;
    ObjectFrame f;
    f.name = name;
    f.pose = at(gp * std::cos(angle), gp * std::sin(angle), handle_z, angle);
    f.size = handle_w;
    p.frames.push_back(f);
  };
  if (two_handles) {
    handle("handle_left", kPi / 2);
    handle("handle_right", -kPi / 2);
  } else {
    handle("handle", kPi);
  }
  p.pose = pose;
  p.geometry.rim_height = base + wall_h;
  p.geometry.floor_height = base;
  p.geometry.inner_radius = r - wall_t;
  p.geometry.outer_radius = r;
  g.pan_inner_radius = r - wall_t;
  g.pan_outer_radius = r;
  g.pan_wall_height = base + wall_h;
  g.pan_base_thickness = base;
  return p;
}

ObjectSpec sponge(const Pose& pose) {
  ObjectSpec s;
  s.name = "sponge";
  s.mass = 0.06;  // soaked
  s.size = 0.09;
  // Wet foam: water between the sponge and a pan or the table makes it slippery (Bullet multiplies
  // the pair: 0.42 on the pan, 0.35 on the table). At 1.0 (dry rubber) scrubbing dragged the 1.2 kg
  // pan 2-5 cm with a press of a few N, far below the ~12 N a steady slide needs: the rigid box
  // seemingly tips in the grasp and digs in, which a real, compliant sponge does not.
  s.material.friction = 0.7;
  s.material.spinning_friction = 0.05;
  s.parts.push_back(part("foam", Shape::box(Vec3(0.09, 0.06, 0.026)), at(0, 0, -0.004),
                         Rgba{0.98, 0.85, 0.25, 1.0}));
  s.parts.push_back(part("scrub", Shape::box(Vec3(0.09, 0.06, 0.008)), at(0, 0, 0.013),
                         Rgba{0.15, 0.55, 0.25, 1.0}));
  s.pose = pose;
  return s;
}

ObjectSpec steak(const Pose& pose) {
  ObjectSpec s;
  s.name = "steak";
  s.mass = 0.25;
  s.size = 0.12;
  s.material.friction = 0.9;
  s.material.spinning_friction = 0.05;
  s.parts.push_back(part("", Shape::box(Vec3(0.106, 0.075, 0.022)), at(-0.007, 0, 0),
                         Rgba{0.62, 0.16, 0.14, 1.0}));
  s.parts.push_back(part("fat", Shape::box(Vec3(0.014, 0.075, 0.022)), at(0.053, 0, 0),
                         Rgba{0.93, 0.86, 0.80, 1.0}));
  s.pose = pose;
  return s;
}

// A stove plate (3 cm) with a burner disc on top; frame "burner" at the burner's top centre.
ObjectSpec stove(const Pose& pose, SceneGeometry& g) {
  ObjectSpec s;
  s.name = "stove";
  s.mass = 0.0;
  s.size = 0.26;
  s.material.friction = 0.6;
  const double h = 0.03, burner_r = 0.09, burner_h = 0.005;
  s.parts.push_back(
      part("plate", Shape::box(Vec3(0.26, 0.26, h)), at(0, 0, h / 2), Rgba{0.12, 0.12, 0.13, 1.0}));
  s.parts.push_back(part("burner", Shape::cylinder(burner_r, burner_h), at(0, 0, h + burner_h / 2),
                         Rgba{0.55, 0.08, 0.05, 1.0}));
  s.frames.push_back({"burner", at(0, 0, h + burner_h), 2 * burner_r, {}});
  s.frames.back().geometry.outer_radius = burner_r;
  s.pose = pose;
  g.burner_radius = burner_r;
  return s;
}

// A basin set into the table; frame at the centre of its opening (z = 0), frame "basin" at the
// centre of its floor.
ObjectSpec sink(const Pose& pose, const Vec3& outer_half, double depth, SceneGeometry& g) {
  ObjectSpec s;
  s.name = "sink";
  s.mass = 0.0;
  s.size = 2 * outer_half.x();
  s.material.friction = 0.5;
  const double t = 0.01;
  s.parts.push_back(part("floor", Shape::box(Vec3(2 * outer_half.x(), 2 * outer_half.y(), t)),
                         at(0, 0, -depth - t / 2), kSteel));
  for (int side : {-1, 1}) {
    s.parts.push_back(part("wall", Shape::box(Vec3(t, 2 * outer_half.y(), depth)),
                           at(side * (outer_half.x() - t / 2), 0, -depth / 2), kSteel));
    s.parts.push_back(part("wall", Shape::box(Vec3(2 * outer_half.x() - 2 * t, t, depth)),
                           at(0, side * (outer_half.y() - t / 2), -depth / 2), kSteel));
  }
  s.parts.push_back(part("drain", Shape::cylinder(0.02, 0.001), at(0, 0, -depth + 0.0005),
                         Rgba{0.3, 0.3, 0.32, 1.0}, -1, false));
  s.frames.push_back({"basin", at(0, 0, -depth), 2 * outer_half.x(), {}});
  s.pose = pose;
  g.sink_inner_half = Vec3(outer_half.x() - t, outer_half.y() - t, depth / 2);
  s.geometry.basin = {Vec3(0, 0, -depth / 2), g.sink_inner_half};
  g.sink_depth = depth;
  return s;
}

// Jitters the movable objects around their nominal poses; retries a draw that would overlap
// (footprints as circles).
void jitter(std::vector<ObjectSpec>& objects, const std::vector<double>& radius, Rng& rng,
            double dxy, double dyaw) {
  const std::vector<Pose> nominal = [&] {
    std::vector<Pose> n;
    for (const auto& o : objects) n.push_back(o.pose);
    return n;
  }();
  for (std::size_t i = 0; i < objects.size(); ++i) {
    for (int attempt = 0; attempt < 200; ++attempt) {
      Pose p = nominal[i];
      p.position.x() += rng.uniform(-dxy, dxy);
      p.position.y() += rng.uniform(-dxy, dxy);
      p.orientation = yaw_quat(nominal[i].yaw() + rng.uniform(-dyaw, dyaw));
      bool clear = true;
      for (std::size_t j = 0; j < i; ++j) {
        const double d = (p.position - objects[j].pose.position).head<2>().norm();
        clear = clear && d >= radius[i] + radius[j] + 0.01;
      }
      if (clear) {
        objects[i].pose = p;
        break;
      }
    }
  }
}

// Colour streams of the two RGB-D cameras at 640x480, square pixels, principal point centred.
// RealSense publishes its 4:3 colour modes by keeping the sensor's vertical field and cropping
// the sides, so the vertical field of the published figures is kept:
// - D435i colour 69 x 42 deg at 1920x1080: fy = 240 / tan(21 deg) = 625 px, horizontal 54 deg
//   (Intel's factory calibrations of the 640x480 colour mode give fx ~ 615);
// - D455 colour 90 x 65 deg at 1280x800: fy = 240 / tan(32.5 deg) = 377 px, horizontal 81 deg.
Intrinsics d435i_color_640x480() {
  return Intrinsics::from_vertical_fov(640, 480, 42.0 * kPi / 180);
}
Intrinsics d455_color_640x480() {
  return Intrinsics::from_vertical_fov(640, 480, 65.0 * kPi / 180);
}

// "viewer" frames the whole scene for people (closer for one arm, wider for two); "front" and
// "side" are RGB-D cameras on stands like the hardware setup's, at right angles so that every
// object shows two sides, about 37 deg down; "top" looks straight down. One arm's cell (the
// cubes' 2.6 cm markers) has them close: the D435i 0.69 m and the wider D455 0.54 m from the
// work area's centre (markers 20-28 px wide); two arms' cell spreads over 0.9 m and has them
// farther: 0.93 and 0.73 m.
std::vector<Camera> cameras_for(const Vec3& centre, bool dual) {
  const Vec3 front = dual ? Vec3(0.75, 0.0, 0.55) : Vec3(0.55, 0.0, 0.42);
  const Vec3 side = dual ? Vec3(0.05, 0.57, 0.45) : Vec3(0.0, 0.43, 0.33);
  return {
      dual ? look_at("viewer", centre + Vec3(1.0, -0.9, 0.95), centre + Vec3(-0.2, 0, 0.2), 640,
                     480, 50.0)
           : look_at("viewer", centre + Vec3(0.8, -0.72, 0.85), centre + Vec3(-0.17, 0, 0.26), 640,
                     480, 50.0),
      Camera::look_at("front", d435i_color_640x480(), centre + front, centre),
      Camera::look_at("side", d455_color_640x480(), centre + side, centre),
      look_at("top", centre + Vec3(0, 0, 1.25), centre, 640, 480, 45.0, Vec3::UnitX()),
  };
}

}  // namespace

// ==== cameras
// =====================================================================================

Camera look_at(const std::string& name, const Vec3& eye, const Vec3& target, int width, int height,
               double fov_y_deg, const Vec3& up) {
  return Camera::look_at(
      name, Intrinsics::from_vertical_fov(width, height, fov_y_deg * kPi / 180.0), eye, target, up);
}

// ==== tasks
// =======================================================================================

const ObjectSpec* SceneSpec::object(std::string_view name) const {
  for (const auto& o : objects)
    if (o.name == name) return &o;
  return nullptr;
}

const Camera& SceneSpec::camera(std::string_view name) const {
  for (const auto& c : cameras)
    if (c.name == name) return c;
  std::string valid;
  for (const auto& c : cameras) valid += (valid.empty() ? "" : ", ") + c.name;
  throw InputError("unknown camera '" + std::string(name) + "' (cameras: " + valid + ")");
}

SceneSpec make_scene(Task task, std::uint64_t seed, const std::string& robot) {
  SceneSpec s;
  s.task = task;
  s.seed = seed;
  s.query = default_query(task);
  Rng rng(seed * 0x100000001b3ull + static_cast<std::uint64_t>(task) + 1);

  const RobotSpec arm = robot_spec(robot);
  if (is_dual_arm(task)) {
    s.robots.push_back({"left", arm, at(-0.4, 0.3, 0.0), arm.home});
    s.robots.push_back({"right", arm, at(-0.4, -0.3, 0.0), arm.home});
  } else {
    s.robots.push_back({robot, arm, at(-0.45, 0.0, 0.0), arm.home});
  }

  std::vector<ObjectSpec> movable;
  std::vector<double> radius;
  std::vector<ObjectSpec> fixtures;
  switch (task) {
    case Task::Stack:
    case Task::Pyramid:
    case Task::L: {
      const double e = s.geometry.cube_edge;
      movable.push_back(cube("blue", {0.10, 0.30, 0.90, 1}, 1, at(0.00, -0.12, e / 2), e));
      movable.push_back(cube("red", {0.85, 0.10, 0.10, 1}, 2, at(0.00, 0.12, e / 2), e));
      movable.push_back(cube("green", {0.10, 0.70, 0.20, 1}, 3, at(0.14, -0.10, e / 2), e));
      movable.push_back(cube("orange", {1.00, 0.55, 0.00, 1}, 4, at(0.14, 0.10, e / 2), e));
      radius.assign(4, e * 0.7072);
      fixtures.push_back(table());
      jitter(movable, radius, rng, 0.03, 0.35);
      s.time_limit = task == Task::Pyramid ? 90.0 : 120.0;
      break;
    }
    case Task::Clean: {
      movable.push_back(pan(at(0.12, -0.06, 0.0, 0.0), false, s.geometry));
      movable.push_back(sponge(at(-0.02, 0.22, 0.0175, kPi / 2)));
      radius = {0.13, 0.06};
      fixtures.push_back(table());
      jitter(movable, radius, rng, 0.025, 0.2);
      s.time_limit = 60.0;
      break;
    }
    case Task::MoveWet: {
      const Vec3 sink_half(0.15, 0.17, 0.0);
      const Vec3 sink_centre(0.2, 0.0, 0.0);
      const Vec3 hole_min = sink_centre - sink_half, hole_max = sink_centre + sink_half;
      movable.push_back(sponge(at(-0.05, 0.32, 0.0175, 0.0)));
      movable.push_back(pan(at(-0.04, -0.33, 0.0, kPi / 2), false, s.geometry));
      radius = {0.06, 0.13};
      fixtures.push_back(table(&hole_min, &hole_max));
      fixtures.push_back(
          sink(at(sink_centre.x(), sink_centre.y(), 0.0), sink_half, 0.15, s.geometry));
      jitter(movable, radius, rng, 0.02, 0.15);
      s.time_limit = 90.0;
      break;
    }
    case Task::CookSteak: {
      movable.push_back(pan(at(-0.1, 0.0, 0.0, 0.0), true, s.geometry));
      movable.push_back(steak(at(0.06, -0.36, 0.011, 0.0)));
      radius = {0.13, 0.07};
      fixtures.push_back(table());
      // The stove is jittered too (it stands on the table); the pan's handles keep clear of it.
      Pose stove_pose = at(0.2, 0.0, 0.0);
      stove_pose.position.x() += rng.uniform(-0.02, 0.02);
      stove_pose.position.y() += rng.uniform(-0.02, 0.02);
      fixtures.push_back(stove(stove_pose, s.geometry));
      jitter(movable, radius, rng, 0.02, 0.12);
      s.time_limit = 120.0;
      break;
    }
  }
  s.objects = fixtures;
  s.objects.insert(s.objects.end(), movable.begin(), movable.end());
  for (auto& o : s.objects) o.geometry.box = parts_box(o.parts);  // told to the planner
  s.cameras = cameras_for(Vec3(0.05, 0.0, 0.0), is_dual_arm(task));
  return s;
}

ObjectSpec marker_board(const std::string& name, const std::vector<MarkerTile>& tiles) {
  ObjectSpec b;
  b.name = name;
  b.mass = 0.0;
  double extent = 0.0;
  for (const MarkerTile& t : tiles) {
    if (!(t.edge > 0.0 && t.thickness > 0.0))
      throw InputError("marker board '" + name + "': tile " + std::to_string(t.id) +
                       " needs edge and thickness > 0");
    // The marker is printed on every face of a box; the tile's thin sides are too small to read.
    Pose centre = t.pose;
    centre.position -= t.pose.orientation * Vec3(0, 0, t.thickness / 2);
    b.parts.push_back(part("tile_" + std::to_string(t.id),
                           Shape::box(Vec3(t.edge, t.edge, t.thickness)), centre,
                           Rgba{0.97, 0.97, 0.97, 1.0}, t.id, false));
    extent = std::max(extent, t.pose.position.head<2>().norm() + t.edge);
  }
  b.size = 2 * extent;
  return b;
}

World build_world(const SceneSpec& scene, const WorldOptions& options) {
  World w(options);
  for (const auto& r : scene.robots) w.add_robot(r.name, r.spec, r.base, r.q0);
  for (const auto& o : scene.objects) w.add_object(o);
  return w;
}

}  // namespace narrate::sim
