// Sub-task sentences -> formulations. The sentences are those the offline Task Planner writes
// (and close variants a person would type); each shape has one formulation pattern.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <regex>
#include <set>
#include <sstream>

#include <Eigen/Geometry>

#include "offline/rules.hpp"

namespace narrate::language::offline {
namespace {

std::string z_offset(double dz) { return "np.array([0, 0, " + num(dz) + "])"; }

std::vector<std::string> words_of(const std::string& s, char sep = ' ') {
  std::vector<std::string> w;
  std::stringstream in(s);
  for (std::string item; std::getline(in, item, sep);)
    if (!item.empty()) w.push_back(item);
  return w;
}

bool starts_with(const std::string& s, const std::string& p) { return s.rfind(p, 0) == 0; }

bool is_cube(const std::string& name) {
  return name.size() > 5 && name.compare(name.size() - 5, 5, "_cube") == 0;
}

std::string object_list(const SceneText& scene) {
  std::string s;
  for (const auto& o : scene.objects) s += (s.empty() ? "" : ", ") + o.name;
  return s.empty() ? "none" : s;
}

}  // namespace

/// A noun phrase ("the red cube", "the left handle of the pan", "burner") -> object name.
std::string resolve_object(const std::string& phrase, const SceneText& scene) {
  std::vector<std::string> want;
  for (std::string w : words_of(phrase)) {
    if (w == "the" || w == "of" || w == "a" || w == "an" || w == "its") continue;
    if (w.size() > 2 && w.compare(w.size() - 2, 2, "'s") == 0) w.resize(w.size() - 2);
    if (w == "one") w = "cube";
    want.push_back(w);
  }
  if (want.empty()) throw NotUnderstood("no object named in \"" + phrase + "\"");
  const std::multiset<std::string> want_set(want.begin(), want.end());
  std::vector<std::string> partial;
  for (const auto& o : scene.objects) {
    const auto parts = words_of(o.name, '_');
    const std::multiset<std::string> have(parts.begin(), parts.end());
    if (have == want_set) return o.name;
    if (std::includes(have.begin(), have.end(), want_set.begin(), want_set.end()))
      partial.push_back(o.name);
  }
  if (!partial.empty()) {
    std::sort(partial.begin(), partial.end(),
              [](const std::string& a, const std::string& b) { return a.size() < b.size(); });
    return partial.front();
  }
  throw NotUnderstood("there is no \"" + phrase +
                      "\" in the scene (objects: " + object_list(scene) + ")");
}

namespace {

// Where a carried object comes to rest: on a cube, on two cubes, or on the table next to one.
struct Place {
  std::string rest;   // expression of the resting position of the carried object's centre
  std::string yaw;    // the yaw term's target expression, "" for the faces of `faces`
  std::string faces;  // a cube whose faces the gripper aligns with (quarter turns)
  std::vector<std::string> refs;  // cubes the place is defined by
  bool beside = false;            // on the table next to refs[0] (which is then avoided)
  Vec3 at = Vec3::Zero();         // `rest` in the scene as it is now
};

// "in front of the blue cube" -> direction (x, y) and the reference phrase.
bool parse_direction(const std::string& s, double& dx, double& dy, std::string& ref) {
  static const std::vector<std::tuple<std::string, double, double>> dirs = {
      {"in front of ", 1, 0}, {"behind ", -1, 0},          {"to the left of ", 0, 1},
      {"left of ", 0, 1},     {"to the right of ", 0, -1}, {"right of ", 0, -1}};
  for (const auto& [p, x, y] : dirs) {
    const auto at = s.find(p);
    if (at == std::string::npos) continue;
    dx = x, dy = y;
    ref = s.substr(at + p.size());
    return true;
  }
  return false;
}

// Next to a cube, the sphere the gripper keeps around that cube is a little smaller than the
// place's distance (kBeside): with their faces aligned the cubes end 1 cm apart, and the held one
// cannot come down on the other's edge. (With the usual 1.5 edges around it the gripper stopped
// short of the place, and the funnel's raised height let the cube drop 2 cm.)
constexpr double kBesideClearance = 1.2;

Place parse_place(std::string s, const SceneText& scene) {
  Place p;
  for (const char* lead :
       {"on top of ", "onto ", "on ", "the spot ", "a spot ", "the table ", "the place "})
    if (starts_with(s, lead)) s = s.substr(std::string(lead).size());
  for (const char* lead : {"on top of ", "on ", "the table ", "the spot "})
    if (starts_with(s, lead)) s = s.substr(std::string(lead).size());
  double dx = 0, dy = 0;
  std::string ref;
  if (parse_direction(s, dx, dy, ref)) {
    const std::string b = resolve_object(ref, scene);
    p.beside = true;
    p.refs = {b};
    std::string off = "np.array([" + num(dx * kBeside) + " * " + b + ".size, " + num(dy * kBeside) +
                      " * " + b + ".size, 0])";
    // The fingers close across the line to the neighbour, so they never touch it.
    p.rest = b + ".position + " + off;
    p.yaw = dx != 0.0 ? b + ".psi" : b + ".psi + np.pi / 2";
    if (const TextObject* o = scene.find(b))
      p.at = o->position + kBeside * o->size * Vec3(dx, dy, 0);
    return p;
  }
  const auto middle = s.find(" and ");
  if (middle != std::string::npos) {
    std::string first = s.substr(0, middle), second = s.substr(middle + 5);
    if (starts_with(first, "the middle of ")) first = first.substr(14);
    const std::string a = resolve_object(first, scene), b = resolve_object(second, scene);
    p.refs = {a, b};
    p.rest = "(" + a + ".position + " + b + ".position) / 2 + np.array([0, 0, " + a + ".size])";
    p.yaw = "ca.atan2(" + b + ".position[1] - " + a + ".position[1], " + b + ".position[0] - " + a +
            ".position[0])";
    const TextObject *oa = scene.find(a), *ob = scene.find(b);
    if (oa && ob) p.at = (oa->position + ob->position) / 2 + Vec3(0, 0, oa->size);
    return p;
  }
  const std::string b = resolve_object(s, scene);
  p.refs = {b};
  const TextObject* o = scene.find(b);
  p.rest = b + ".position + np.array([0, 0, " + b + ".size])";
  if (o && !is_cube(b)) p.rest = b + ".position + np.array([0, 0, " + b + ".size / 2])";
  if (o) p.at = o->position + Vec3(0, 0, is_cube(b) ? o->size : o->size / 2);
  if (is_cube(b))
    p.faces = b;
  else
    p.yaw = b + ".psi";
  return p;
}

// Cubes under `cube` (the column it stands on), by position.
std::vector<std::string> supports(const std::string& cube, const SceneText& scene) {
  std::vector<std::string> out;
  const TextObject* c = scene.find(cube);
  if (!c) return out;
  for (const auto& o : scene.objects)
    if (is_cube(o.name) && o.name != cube &&
        (o.position - c->position).head<2>().norm() < 0.75 * std::max(o.size, c->size) &&
        o.position.z() < c->position.z())
      out.push_back(o.name);
  return out;
}

// One arm's part of a sub-task, as formulation terms.
struct Terms {
  std::vector<std::string> objective, eq, ineq;
  bool keep_distance = false;
  bool avoid_other_arm = false;
};

struct ArmSentence {
  std::string suffix;  // "", "_left", "_right"
  std::string text;    // normalized
};

// The sphere kept around an object to avoid, in its sizes from its centre.
constexpr double kAvoidEdges = 1.5;

void add_avoid(Terms& t, const std::string& x, const std::vector<std::string>& names) {
  for (const auto& n : names)
    t.ineq.push_back(num(kAvoidEdges) + " * " + n + ".size - ca.norm_2(" + x + " - " + n +
                     ".position)");
}

// `weight` scales the term with the position terms it goes with (100 with an approach), so the
// wrist has turned before the fingers come down (it turned 0.13 rad in the last centimetre and a
// finger hit the neighbouring cube).
std::string yaw_term(const std::string& psi, const Place& p, double weight = 1.0) {
  const std::string w = num(0.01 * weight);
  if (!p.faces.empty()) return w + " * ca.sin(2 * (" + psi + " - " + p.faces + ".psi))**2";
  return w + " * ca.sin(" + psi + " - (" + p.yaw + "))**2";
}

// The wrist's yaw for a grasp. A cube can be taken across either pair of faces, most things
// across either side (sin^2: the nearest of two yaws half a turn apart). The steak leaves the
// open fingers 2.5 mm a side, and after the pan the nearest of its two yaws may lie past the
// Panda's last joint limit (the wrist stopped 0.3 rad short and the fingers landed on the steak,
// 6 runs in 50): its yaw is the one facing forward (|yaw| <= pi/2, mid-range for an arm facing
// the table), with a single minimum and a pull that still turns the wrist from the far side.
std::string grasp_yaw(const std::string& psi, const std::string& obj, const SceneText& scene,
                      double weight = 1.0) {
  constexpr double kPi = 3.14159265358979323846;
  const std::string w = num(0.01 * weight);
  if (is_cube(obj)) return w + " * ca.sin(2 * (" + psi + " - " + obj + ".psi))**2";
  const TextObject* o = scene.find(obj);
  const auto single = [&](double turns) {
    const std::string target =
        turns == 0.0 ? obj + ".psi" : "(" + obj + ".psi + " + num(turns * kPi) + ")";
    return num(0.1 * weight) + " * (1 - ca.cos(" + psi + " - " + target + "))";
  };
  if (obj == "steak" && o) return single(-std::round(o->psi / kPi));
  // The wet sponge's pan: the handle's yaw whose gripper x axis points where the pan will be
  // carried, to the sponge. Carried across the table the arm's base joint turns ~1.3 rad, and
  // with the other yaw the wrist met its limit and the pan swung 0.37 rad off (its centre 7 cm).
  const TextObject *pan = scene.find("pan"), *sponge = scene.find("sponge");
  if (obj == "pan_handle" && o && pan && sponge) {
    const Vec3 d = sponge->position - pan->position;
    const double towards = std::cos(o->psi - std::atan2(d.y(), d.x()));
    const double turns = towards >= 0 ? 0.0 : (o->psi > 0 ? -1.0 : 1.0);
    return single(turns);
  }
  return w + " * ca.sin(" + psi + " - " + obj + ".psi)**2";
}

const TextRobot* robot_of(const std::string& suffix, const SceneText& scene) {
  const std::string name = suffix.empty() ? "" : suffix.substr(1);
  for (const auto& r : scene.robots)
    if (r.name == name) return &r;
  return scene.robots.size() == 1 ? &scene.robots.front() : nullptr;
}

std::string vec3(const Vec3& v) {
  return "np.array([" + num(v.x()) + ", " + num(v.y()) + ", " + num(v.z()) + "])";
}

// Gripper minus held object, from the scene as it is when the sub-task starts.
Vec3 grasp_offset(const std::string& suffix, const std::string& held, const SceneText& scene) {
  const TextRobot* r = robot_of(suffix, scene);
  const TextObject* o = scene.find(held);
  if (!r || !o) return Vec3::Zero();
  return r->position - o->position;
}

// A grasp or a set-down goes straight at its target and comes down on it at the end: the
// target's height is raised by up to `hover`, by hover * d^2 / (d^2 + r^2) at a horizontal
// distance d from it. The collision constraints around the other objects do the avoiding on
// the way (no first stop above the target); the raised height keeps the fingers, or the held
// cube, off the target's sides and the table while they travel. Smooth, so the MPC does not
// chatter between coming down and going up (with a kink at d = r it did, for a second).
constexpr double kApproachRadius = 0.015;  // m: half the hover 1.5 cm out, the fingers clear
// Between the cubes on the table the gripper travels 2 cm over the spheres it keeps around them
// (kAvoidEdges from their centres): lower, the spheres bent the path down and round them, the
// solver's answers jumped from one side of a sphere to the other, and in a row of cubes it found
// no way through (a finger hit one). At least:
constexpr double kOverSpheres = 0.02;   // m
constexpr double kGraspHover = 0.05;    // m, the fingertips 2 cm over a 4 cm cube's top
constexpr double kSetDownHover = 0.03;  // m, a held cube's underside over its support

std::string approach(const std::string& x, const std::string& target, double hover) {
  const std::string t = "(" + target + ")";
  const std::string d2 = "ca.sumsqr(" + x + "[:2] - " + t + "[:2])";
  // Weighted 10 (100 in xy): the sub-task ends (J <= eps1) within 5 mm of the target in height
  // and 1.5 mm across, not 1.4 cm above it, where a set-down would drop what it holds, and not
  // 5 mm aside, which bent the letter L past its 15 degrees.
  return "10 * ca.sumsqr(" + x + " - (" + t + " + np.array([0, 0, " + num(hover) + " * " + d2 +
         " / (" + d2 + " + " + num(kApproachRadius * kApproachRadius) + ")]))) + 90 * " + d2;
}

// Over a column, the gripper stays at least `height` high: within `radius` (horizontally) of
// `centre` it may not be lower, and farther out the bound falls off with slope k, chosen so the
// bound holds where the sub-task starts, at the gripper's finger points too (the MPC evaluates a
// norm of x there), and steep enough that the gripper can reach `goal`. `centre_at` and
// `height_at` are their values in the scene now.
constexpr double kFingerReach = 0.04;  // m: the finger points' offset from the tool centre

void stay_over(Terms& t, const std::string& x, const std::string& centre, const Vec3& centre_at,
               const std::string& height, double height_at, double radius, const Vec3& goal,
               const std::string& suffix, const SceneText& scene) {
  const TextRobot* r = robot_of(suffix, scene);
  if (!r) return;
  const double d_now = (r->position - centre_at).head<2>().norm() - kFingerReach;
  radius = std::min(radius, d_now - 0.005);
  if (radius < 0.01) return;  // starting over the column already
  const double deficit = height_at - r->position.z();
  double k = std::max(2.0, 1.3 * deficit / (d_now - radius));
  const double d_goal = (goal - centre_at).head<2>().norm();
  if (d_goal > radius) k = std::max(k, 1.5 * (height_at - goal.z()) / (d_goal - radius));
  const std::string c = "(" + centre + ")";
  t.ineq.push_back(height + " - " + x + "[2] - " + num(k) + " * ca.fmax(0, ca.norm_2(" + x +
                   "[:2] - " + c + "[:2]) - " + num(radius) + ")");
}

// Onto a support, the held object comes from above: within kOntoRadius of the target's column
// (the two footprints could overlap) the gripper stays at the target's height or higher. Without
// it the held cube rose on a diagonal and swept the top cube off a stack.
constexpr double kOntoRadius = 0.045;  // m: two cubes with aligned faces 5 mm apart

void onto_from_above(Terms& t, const std::string& x, const std::string& target, const Vec3& at,
                     const std::string& suffix, const SceneText& scene) {
  constexpr double slack = 0.005;
  stay_over(t, x, target, at, "(" + target + ")[2] - " + num(slack), at.z() - slack, kOntoRadius,
            at, suffix, scene);
}

// Next to a cube, the held cube's underside stays 5 mm over that cube's top while it is
// horizontally within an edge of it: it comes down beside it, not on its edge (a sphere around
// the cube let it in on the diagonal, and it landed on the neighbour's edge).
void beside_from_above(Terms& t, const std::string& x, const std::string& ref, double dz,
                       const Vec3& goal, const std::string& suffix, const SceneText& scene) {
  const TextObject* o = scene.find(ref);
  if (!o) return;
  const double over = dz + 0.005;
  stay_over(t, x, ref + ".position", o->position,
            ref + ".position[2] + " + ref + ".size + " + num(over),
            o->position.z() + o->size + over, o->size, goal, suffix, scene);
}

// "10 cm" at the start of s -> metres (and the rest of s); false when s does not start so.
bool leading_distance(std::string& s, double& metres) {
  static const std::regex re(
      R"(^(-?[0-9]+(?:\.[0-9]+)?) ?(cm|mm|m|centimeters|centimetres|millimeters|meters|metres)\b ?)");
  std::smatch m;
  if (!std::regex_search(s, m, re)) return false;
  const double v = std::stod(m[1]);
  const std::string u = m[2];
  if (u[0] == 'c')
    metres = v / 100.0;
  else if (u == "mm" || starts_with(u, "milli"))
    metres = v / 1000.0;
  else
    metres = v;
  s = m.suffix();
  return true;
}

// The avoid clause: "the other cubes", "the blue cube, the green cube and the orange cube".
std::vector<std::string> parse_avoid(const std::string& clause, const SceneText& scene,
                                     const std::set<std::string>& exclude, Terms& t) {
  std::vector<std::string> out;
  // Items are separated by "and" (commas are gone after normalizing) or start with "the".
  std::string s;
  for (const auto& w : words_of(clause)) {
    if (w == "and" || w == "or" || w == "nor") {
      s += "|";
      continue;
    }
    if (w == "the" && !s.empty() && s.back() != '|') s += "|";
    s += (s.empty() || s.back() == '|' ? "" : " ") + w;
  }
  for (const std::string& item : words_of(s, '|')) {
    std::string it = item;
    if (starts_with(it, "the ")) it = it.substr(4);
    if (it == "other cubes" || it == "the other cubes" || it == "cubes" || it == "all cubes" ||
        it == "other objects" || it == "objects" || it == "obstacles") {
      // Other cubes: every cube that is not handled, not the place and not under it. Other
      // objects are not guessed (a fixture must not become a sphere to avoid): name them.
      if (scene.cubes().empty())
        throw NotUnderstood("\"" + it +
                            "\": name the objects to avoid (objects: " + object_list(scene) + ")");
      for (const auto& c : scene.cubes())
        if (!exclude.count(c)) out.push_back(c);
      continue;
    }
    if (it == "other robot" || it == "other arm" || it == "other gripper") {
      t.avoid_other_arm = true;
      continue;
    }
    // A named object the motion goes to or onto is not avoided (it is the target).
    const std::string n = resolve_object(it, scene);
    if (!exclude.count(n) && std::find(out.begin(), out.end(), n) == out.end()) out.push_back(n);
  }
  return out;
}

// ---- Kitchen objects (Clean, Move Wet, Cook Steak) -------------------------------------------
// Containers and supports are not cubes: a held thing goes "above" or "onto/into" them by their
// frame (the pan's is the underside of its base, the burner's its top), and the gripper keeps the
// offset it has to what it holds (a pan is held by a handle, not at its centre).

// Their geometry comes from the scene description. A rule that needs a value the description
// does not give says so: a constant copied from the simulator would silently disagree with a
// scene that is not the simulator's.
double told(double v, const std::string& what, const std::string& name) {
  if (!(v > 0.0))
    throw NotUnderstood("the scene description tells no " + what + " of the " + name +
                        ", which the offline planner needs for this motion");
  return v;
}

const TextObject& object_named(const std::string& name, const SceneText& scene) {
  const TextObject* o = scene.find(name);
  if (!o) throw NotUnderstood("there is no " + name + " in the scene");
  return *o;
}

// How far the underside of a thing lies below its frame: the bottom of its box (a pan's frame is
// already its underside, its box starts there).
double bottom_below_frame(const TextObject& o) {
  const Box& b = o.geometry.box;
  return told(b.half_extents.z(), "half extents", o.name) - b.centre.z();
}

// Height of the surface a thing rests on in the place, above the place's frame: a container's
// floor (the pan's base), else the frame itself (the burner's top).
double surface_above_frame(const TextObject& place) { return place.geometry.floor_height; }

// Height of the edge a thing set down in the place must come over, above the place's frame (a
// container's rim; 0 for a plate).
double edge_above_frame(const TextObject& place) { return place.geometry.rim_height; }

// ---- Move Wet: a pan held under a sponge ------------------------------------------------------
// The paper's strategy: the sponge goes straight up from its place (the table there is wet
// already), the other arm brings the pan beneath it, both travel to the sink with the grippers'
// offset fixed, the pan backs out from under the sponge over the sink, and the sponge is let go
// into the basin. Where the other arm holds the pan, the pan's centre is written through that
// gripper (x_other - grasp offset): the MPC then predicts pan and sponge together over its
// horizon instead of seeing a pan that stands still.

// Sponge centre above the pan's frame while it is over the pan: the rim, the foam below the
// centre, 8 mm.
double carry_above(const TextObject& pan, const TextObject& sponge) {
  return told(pan.geometry.rim_height, "rim height", pan.name) + bottom_below_frame(sponge) + 0.008;
}
// The sponge's centre this far inside the basin's walls when it is let go: it falls into the
// basin whatever way it tumbles (its half-diagonal is 5.4 cm).
constexpr double kSinkMargin = 0.05;

double pan_radius(const TextObject& pan) {
  return told(pan.geometry.outer_radius, "outer radius", pan.name);
}

// The pan's wall: from its inside to its outside radius.
double pan_inner_radius(const TextObject& pan) {
  return told(pan.geometry.inner_radius, "inner radius", pan.name);
}

std::string other_arm(const std::string& suffix) { return suffix == "_left" ? "_right" : "_left"; }

// The pan's centre as an expression: through a gripper that holds the pan.
struct PanRef {
  std::string base;           // an expression in the holding gripper's position
  Vec3 minus = Vec3::Zero();  // pan centre = base - minus
};

// The pan held by its handle in the gripper `suffix`: its centre through that gripper, at the
// offset they have when the sub-task starts.
PanRef held_pan(const std::string& suffix, const SceneText& scene) {
  return {"x" + suffix, grasp_offset(suffix, "pan", scene)};
}

// Half the sponge's extent along unit direction u (xy): its box, x along its yaw (its length),
// y across (its width, where the fingers close).
double half_extent(const TextObject& sponge, const Vec3& u) {
  const Vec3& h = sponge.geometry.box.half_extents;
  const double along = told(h.x(), "half extents", sponge.name), across = h.y();
  const double c = std::cos(sponge.psi), s = std::sin(sponge.psi);
  return along * std::abs(u.x() * c + u.y() * s) + across * std::abs(-u.x() * s + u.y() * c);
}

// Unit xy vector from the pan's centre to the sponge's, from the scene at the sub-task's start.
Vec3 pan_to_sponge(const SceneText& scene) {
  const TextObject *p = scene.find("pan"), *sp = scene.find("sponge");
  Vec3 u = sp->position - p->position;
  u.z() = 0;
  return u.norm() > 1e-6 ? Vec3(u / u.norm()) : Vec3(1, 0, 0);
}

// How far from the pan's centre, along u, the sponge's centre may lie with all of it over the
// pan's opening (its far corners inside the wall), 5 mm to spare.
double covered_offset(const TextObject& sponge, const Vec3& u, const TextObject& pan) {
  const Vec3 across(-u.y(), u.x(), 0);
  const double inner = pan_inner_radius(pan), side = half_extent(sponge, across);
  return std::sqrt(std::max(0.0, inner * inner - side * side)) - half_extent(sponge, u) - 0.005;
}

// The sponge's underside stays above the rim while any of it is over the pan. Along u (pan ->
// sponge) the sponge's centre lies s = u . (sponge - pan) from the pan's centre; below s_touch
// part of it is over the wall, so its centre must be at least `above` over the pan's frame. The
// bound relaxes steeply outside s_touch (slope k, chosen so the state the sub-task starts from
// satisfies it): no disjunction, and no norm, so the MPC evaluates it at the tool centre only.
// `x` is the sponge's gripper, `hold` its offset from the sponge's centre.
void add_rim_clearance(Terms& t, const std::string& x, const Vec3& hold, const PanRef& pan,
                       const Vec3& u, double s_touch, double above, const SceneText& scene) {
  const TextObject *p = scene.find("pan"), *sp = scene.find("sponge");
  const Vec3 c = hold - pan.minus;  // x - base - c = sponge centre - pan centre
  const std::string& b = pan.base;
  const std::string s = num(u.x()) + " * (" + x + "[0] - " + b + "[0] - " + num(c.x()) + ") + " +
                        num(u.y()) + " * (" + x + "[1] - " + b + "[1] - " + num(c.y()) + ")";
  const double s_now = u.dot(sp->position - p->position);
  const double deficit = p->position.z() + above - sp->position.z();
  // A sponge lower than the bound at the start would make the sub-task start infeasible: the
  // bound then starts just inside the sponge's position and tightens as the pan comes closer.
  double k = 4.0;
  if (deficit > 0) {
    s_touch = std::min(s_touch, s_now - 0.005);
    k = std::max(k, 1.3 * deficit / (s_now - s_touch));
  }
  t.ineq.push_back("(" + b + "[2] + " + num(c.z() + above) + ") - " + x + "[2] - " + num(k) +
                   " * ca.fmax(0, " + s + " - " + num(s_touch) + ")");
}

// The pan arm keeps its yaw: without a yaw term the pan's weight on its one handle turns the
// gripper (tried: 0.14-0.23 rad per move), which swings the pan off its target.
void hold_yaw(Terms& t, const std::string& suffix, const SceneText& scene) {
  if (const TextRobot* r = robot_of(suffix, scene))
    t.objective.push_back("10 * ca.sin(psi" + suffix + " - " + num(r->yaw) + ")**2");
}

// The point over the sink's basin nearest to p (in xy), kSinkMargin inside its walls: the
// basin is a box in the sink's frame (x along its yaw).
Vec3 into_sink(const Vec3& p, const TextObject& sink) {
  const Box& basin = sink.geometry.basin;
  told(basin.half_extents.x(), "basin", sink.name);
  const Eigen::Rotation2Dd yaw(sink.psi);
  const Eigen::Vector2d centre = sink.position.head<2>() + yaw * basin.centre.head<2>();
  Eigen::Vector2d local = yaw.inverse() * (p.head<2>() - centre);
  for (int i = 0; i < 2; ++i) {
    const double half = std::max(0.0, basin.half_extents[i] - kSinkMargin);
    local[i] = std::clamp(local[i], -half, half);
  }
  Vec3 q = p;
  q.head<2>() = centre + yaw * local;
  return q;
}

bool wet_motion(const ArmSentence& a, const std::string& s, const SceneText& scene, Terms& t) {
  if (!scene.find("pan") || !scene.find("sponge") || a.suffix.empty()) return false;
  const std::string x = "x" + a.suffix, x0 = "x0" + a.suffix;
  const std::string o = other_arm(a.suffix), xo = "x" + o;
  const TextObject* sp = scene.find("sponge");
  const TextObject* pn = scene.find("pan");
  const double r = pan_radius(*pn);
  // Pan arm: "move the pan under the sponge" the other arm holds up: the pan's centre to where
  // all of the sponge is over its opening, on the pan's side of the sponge, at the pan's height.
  // The target is fixed where the sponge is when the sub-task starts (towards the other gripper
  // the objective would pull the sponge to meet the pan, out of the column above its place). On
  // the way the sponge's underside keeps over the rim (the bound tightens as the pan comes).
  if (s == "move the pan under the sponge" || s == "bring the pan under the sponge") {
    const Vec3 u = pan_to_sponge(scene);
    const PanRef pan = held_pan(a.suffix, scene);
    const Vec3 goal = -u * covered_offset(*sp, u, *pn);  // pan centre - sponge centre
    t.objective.push_back("ca.sumsqr(" + pan.base + "[:2] - (sponge.position + " +
                          vec3(pan.minus + goal) + ")[:2])");
    t.objective.push_back("(" + x + "[2] - " + x0 + "[2])**2");
    hold_yaw(t, a.suffix, scene);
    add_rim_clearance(t, xo, grasp_offset(o, "sponge", scene), pan, u,
                      r + half_extent(*sp, u) + 0.01, carry_above(*pn, *sp), scene);
    return true;
  }
  // Pan arm: "keep the pan under the sponge": the pan's centre keeps its xy offset from the other
  // gripper (an equality, so the sponge never leaves the pan's cover however the other arm
  // moves), the pan its height.
  if (s == "keep the pan under the sponge") {
    const PanRef pan = held_pan(a.suffix, scene);
    const TextRobot* sponge_arm = robot_of(o, scene);
    if (!sponge_arm) return false;
    const Vec3 k = pn->position + pan.minus - sponge_arm->position;  // at the start: base - xo
    for (int i = 0; i < 2; ++i) {
      const std::string e = "[" + std::to_string(i) + "]";
      t.eq.push_back(pan.base + e + " - " + xo + e + " - " + num(k[i]));
    }
    t.objective.push_back("(" + x + "[2] - " + x0 + "[2])**2");
    hold_yaw(t, a.suffix, scene);
    return true;
  }
  // Sponge arm: "carry the sponge over the sink": at its height to the nearest point over the
  // sink's opening it can be let go from.
  if (s == "carry the sponge over the sink" || s == "move the sponge over the sink") {
    const TextObject* sink = scene.find("sink");
    if (!sink) return false;
    const Vec3 goal = into_sink(sp->position, *sink) + grasp_offset(a.suffix, "sponge", scene);
    t.objective.push_back("ca.sumsqr(" + x + "[:2] - " + vec3(goal) + "[:2])");
    t.objective.push_back("(" + x + "[2] - " + x0 + "[2])**2");
    return true;
  }
  // Pan arm: "move the pan away from the sponge": straight back from under it, at its height,
  // until the rim is clear of the sponge — never lower: the solver would trade the pan's
  // height for speed, and a finger hit the table.
  if (s == "move the pan away from the sponge") {
    const Vec3 u = pan_to_sponge(scene);
    const double out = r + half_extent(*sp, u) + 0.01 - u.dot(sp->position - pn->position);
    t.objective.push_back("ca.norm_2(" + x + " - (" + x0 + " + " + vec3(-u * std::max(0.0, out)) +
                          "))**2");
    t.ineq.push_back(x0 + "[2] - 0.003 - " + x + "[2]");
    hold_yaw(t, a.suffix, scene);
    return true;
  }
  return false;
}

bool kitchen_motion(const ArmSentence& a, const std::string& s, const SceneText& scene, Terms& t) {
  const std::string x = "x" + a.suffix;
  std::smatch m;
  if (wet_motion(a, s, scene, t)) return true;
  // "move the sponge 10 cm above the pan", "move the pan 10 cm above the burner".
  static const std::regex above(
      R"(^(?:move|bring|carry) the ([a-z_ ]+?)(?: ([0-9.]+ ?(?:cm|mm|m)))? (?:above|over) the ([a-z_ ]+)$)");
  // "lower the sponge onto the pan", "lower the pan onto the burner", "lower the steak into the
  // pan".
  static const std::regex onto(
      R"(^(?:lower|put|place|set) the ([a-z_ ]+?)(?: down)? (?:onto|into|in|on) the ([a-z_ ]+)$)");
  // "scrub the pan with the sponge towards its left side".
  static const std::regex scrub(
      R"(^(?:scrub|wipe|clean) the ([a-z_ ]+?) with the ([a-z_ ]+?) (?:towards|to) (?:its|the) (left|right|front|back)(?: side)?$)");
  if (std::regex_match(s, m, above) || std::regex_match(s, m, onto)) {
    const bool is_above = m.size() == 4;
    if (m[1] == "gripper" || m[1] == "grippers") return false;
    // Only kitchen things: cubes and places like "the table to the left of the blue cube" keep the
    // cube rules below (an unresolved phrase is theirs to report).
    std::string held, place;
    try {
      held = resolve_object(m[1], scene);
      if (is_cube(held)) return false;
      place = resolve_object(m[is_above ? 3 : 2], scene);
    } catch (const NotUnderstood&) {
      return false;
    }
    if (is_cube(place)) return false;
    Vec3 off = grasp_offset(a.suffix, held, scene);
    double dz = 0.10;
    if (is_above && m[2].matched) {
      std::string dist = m[2];
      leading_distance(dist, dz);
    }
    // The held thing's frame this high above the place's frame: set down just clear of the
    // surface (a release from 4 mm does not bounce), or hovering.
    const TextObject &held_obj = object_named(held, scene), &place_obj = object_named(place, scene);
    const double h =
        is_above ? dz : surface_above_frame(place_obj) + bottom_below_frame(held_obj) + 0.004;
    off.z() += h;
    const std::string target = place + ".position + " + vec3(off);
    if (is_above) {
      t.objective.push_back("ca.norm_2(" + x + " - (" + target + "))**2");
    } else {
      // Straight there, its underside 1 cm over the place's edge (a pan's rim) until it is over
      // the place.
      const double over = edge_above_frame(place_obj) + 0.01 - (h - bottom_below_frame(held_obj));
      t.objective.push_back(approach(x, target, std::max(kSetDownHover, over)));
    }
    return true;
  }
  if (std::regex_match(s, m, scrub)) {
    const std::string surface = resolve_object(m[1], scene), tool = resolve_object(m[2], scene);
    const std::string side = m[3];
    const int axis = side == "left" || side == "right" ? 1 : 0;
    const double sign = side == "left" || side == "front" ? 1.0 : -1.0;
    // Strokes end where the tool's end is 2 cm from the wall.
    const TextObject &surface_obj = object_named(surface, scene),
                     &tool_obj = object_named(tool, scene);
    const double reach = pan_inner_radius(surface_obj) -
                         told(tool_obj.geometry.box.half_extents.x(), "half extents", tool) - 0.02;
    const Vec3 off = grasp_offset(a.suffix, tool, scene);
    // Press the tool's underside 1 mm into the surface: enough for steady contact, and the
    // friction stays well below what slides the pan over the table. The weak weight lets the
    // strokes lead.
    const double press =
        surface_above_frame(surface_obj) + bottom_below_frame(tool_obj) + off.z() - 0.001;
    const std::string ax = std::to_string(axis);
    Vec3 goal = Vec3::Zero();
    goal[axis] = sign * 2 * reach;
    t.objective.push_back("ca.sumsqr(" + x + "[:2] - (" + surface + ".position[:2] + np.array([" +
                          num(goal.x()) + ", " + num(goal.y()) + "])))");
    t.objective.push_back("0.003 * (" + x + "[2] - (" + surface + ".position[2] + " + num(press) +
                          "))**2");
    t.ineq.push_back(x + "[" + ax + "] - (" + surface + ".position[" + ax + "] + " + num(reach) +
                     ")");
    t.ineq.push_back("(" + surface + ".position[" + ax + "] - " + num(reach) + ") - " + x + "[" +
                     ax + "]");
    return true;
  }
  return false;
}

Terms formulate_arm(const ArmSentence& a, const SceneText& scene) {
  Terms t;
  const std::string x = "x" + a.suffix, psi = "psi" + a.suffix, x0 = "x0" + a.suffix;
  std::string s = a.text;
  for (const char* lead : {"then ", "now ", "and ", "please "})
    if (starts_with(s, lead)) s = s.substr(std::string(lead).size());

  if (s.empty() || s == "do nothing" || s == "nothing" || starts_with(s, "stay") ||
      starts_with(s, "wait") || starts_with(s, "hold") || s == "stop" ||
      starts_with(s, "keep still") || starts_with(s, "remain")) {
    t.objective.push_back("ca.sumsqr(" + x + " - " + x0 + ")");
    return t;
  }
  for (const char* keep :
       {" keeping the distance between the grippers", " keeping their distance",
        " keeping the distance between the robots", " keeping the grippers' distance"}) {
    const auto at = s.find(keep);
    if (at != std::string::npos) {
      t.keep_distance = true;
      s.erase(at, std::string(keep).size());
    }
  }
  std::string avoid_clause;
  if (const auto at = s.find(" avoiding "); at != std::string::npos) {
    avoid_clause = s.substr(at + 10);
    s = s.substr(0, at);
  } else if (const auto at2 = s.find(" while avoiding "); at2 != std::string::npos) {
    avoid_clause = s.substr(at2 + 16);
    s = s.substr(0, at2);
  }
  std::set<std::string> exclude;
  auto finish = [&](const std::vector<std::string>& refs) {
    if (avoid_clause.empty()) return;
    for (const auto& r : refs) exclude.insert(r);
    add_avoid(t, x, parse_avoid(avoid_clause, scene, exclude, t));
  };
  // How far over `target_z` the gripper travels to stay 2 cm over the spheres it will keep
  // around the objects to avoid (but `least`). Not over the column it starts above (a stack it
  // has just built): it leaves that downhill, the spheres keep it clear.
  const TextRobot* start = robot_of(a.suffix, scene);
  auto travel_over = [&](double target_z, double least, std::set<std::string> skip) {
    if (avoid_clause.empty()) return least;
    Terms scratch;
    skip.insert(exclude.begin(), exclude.end());
    double top = -1e9;
    for (const auto& n : parse_avoid(avoid_clause, scene, skip, scratch))
      if (const TextObject* o = scene.find(n))
        if (!start || (start->position - o->position).head<2>().norm() > 0.75 * o->size)
          top = std::max(top, o->position.z() + kAvoidEdges * o->size);
    return std::max(least, top + kOverSpheres - target_z);
  };
  if (kitchen_motion(a, s, scene, t)) {
    finish({});
    return t;
  }

  // Up: "move the gripper 10 cm up", "lift the red cube by 10 cm", "raise the pan by 5 cm".
  {
    static const std::regex up(
        R"(^(?:move|lift|raise|bring) (?:the gripper|up|the [a-z_' ]+?)(?: by)?(?: ([0-9.]+ ?(?:cm|mm|m)))?(?: up| upwards)?$)");
    std::smatch m;
    const bool lift = starts_with(s, "lift ") || starts_with(s, "raise ");
    if (std::regex_match(s, m, up) && (lift || s.find(" up") != std::string::npos)) {
      double d = 0.10;
      if (m[1].matched) {
        std::string dist = m[1];
        leading_distance(dist, d);
      }
      t.objective.push_back("ca.norm_2(" + x + " - (" + x0 + " + " + z_offset(d) + "))**2");
      finish({});
      return t;
    }
  }
  // The gripper to an object: "move the gripper 10 cm above the red cube", "... down to the ...".
  if (starts_with(s, "move the gripper ") || starts_with(s, "move gripper ") ||
      starts_with(s, "go ")) {
    std::string r = starts_with(s, "move the gripper ") ? s.substr(17)
                    : starts_with(s, "move gripper ")   ? s.substr(13)
                                                        : s.substr(3);
    double d = 0.0;
    const bool has_d = leading_distance(r, d);
    if (starts_with(r, "above ") || starts_with(r, "over ")) {
      const std::string obj = resolve_object(r.substr(r.find(' ') + 1), scene);
      if (!has_d) d = 0.10;
      t.objective.push_back("ca.norm_2(" + x + " - (" + obj + ".position + " + z_offset(d) +
                            "))**2");
      t.objective.push_back(grasp_yaw(psi, obj, scene));
      finish({obj});
      return t;
    }
    for (const char* lead : {"down to ", "down onto ", "onto ", "to "}) {
      if (!starts_with(r, lead)) continue;
      const std::string obj = resolve_object(r.substr(std::string(lead).size()), scene);
      if (starts_with(lead, "down")) {
        // Already over it: straight down (a raised target there pushed the gripper sideways,
        // and the steak leaves the fingers 2.5 mm a side).
        t.objective.push_back("ca.norm_2(" + x + " - " + obj + ".position)**2");
        t.objective.push_back("10 * ca.sumsqr(" + x + "[:2] - " + obj + ".position[:2])");
      } else {
        const TextObject* o = scene.find(obj);
        const double hover = o ? travel_over(o->position.z(), kGraspHover, {obj}) : kGraspHover;
        t.objective.push_back(approach(x, obj + ".position", hover));
      }
      t.objective.push_back(grasp_yaw(psi, obj, scene, starts_with(lead, "down") ? 1.0 : 100.0));
      finish({obj});
      return t;
    }
  }
  // A held object to a place: "move the red cube 8 cm above the blue cube", "move the red cube
  // down until it rests on the blue cube", "lower the pan onto the burner".
  for (const char* verb :
       {"move the ", "carry the ", "bring the ", "lower the ", "put the ", "place the "}) {
    if (!starts_with(s, verb)) continue;
    std::string r = s.substr(std::string(verb).size());
    const bool lower =
        starts_with(s, "lower ") || starts_with(s, "put ") || starts_with(s, "place ");
    std::size_t cut = std::string::npos;
    std::string rest;
    for (const char* key : {" down until it rests ", " until it rests ", " above ", " over ",
                            " onto ", " on top of ", " on ", " to "}) {
      const auto at = r.find(key);
      if (at != std::string::npos && at < cut) {
        cut = at;
        rest = r.substr(at);
      }
    }
    // "move the red cube 8 cm above ...": the distance sits between the object and "above".
    static const std::regex dist_re(R"( ([0-9.]+ ?(?:cm|mm|m))$)");
    std::string subject = cut == std::string::npos ? r : r.substr(0, cut);
    double d = 0.0;
    bool has_d = false;
    std::smatch m;
    if (std::regex_search(subject, m, dist_re)) {
      std::string dist = m[1];
      has_d = leading_distance(dist, d);
      subject = m.prefix();
    }
    if (cut == std::string::npos) break;
    const std::string held = resolve_object(subject, scene);
    std::string place_text;
    bool above = false;
    if (starts_with(rest, " down until it rests ") || starts_with(rest, " until it rests ")) {
      place_text = rest.substr(rest.find("rests ") + 6);
    } else if (starts_with(rest, " above ") || starts_with(rest, " over ")) {
      place_text = rest.substr(rest.find(' ', 1) + 1);
      above = true;
    } else {
      place_text = rest.substr(1);
      above = !lower;
      if (!lower && !has_d) d = 0.0;
    }
    const Place p = parse_place(place_text, scene);
    std::string target = p.rest;
    if (above) {
      target = target + " + " + z_offset(has_d ? d : 0.08);
      t.objective.push_back("ca.norm_2(" + x + " - (" + target + "))**2");
    } else {
      // Set down, not pressed into the support (2 mm over it), the gripper where it is from the
      // held object's centre (it holds the object off centre by a few millimetres).
      const Vec3 off = grasp_offset(a.suffix, held, scene) + Vec3(0, 0, 0.002);
      const double dz = off.z();
      target = target + " + " + vec3(off);
      // Over the spheres around the cubes standing on the table.
      std::set<std::string> skip = {held};
      if (!p.beside) skip.insert(p.refs.begin(), p.refs.end());
      const double hover = travel_over(p.at.z() + dz, kSetDownHover, skip);
      t.objective.push_back(approach(x, target, hover));
      if (p.beside)
        beside_from_above(t, x, p.refs[0], dz, p.at + off, a.suffix, scene);
      else
        onto_from_above(t, x, target, p.at + Vec3(0, 0, dz), a.suffix, scene);
    }
    t.objective.push_back(yaw_term(psi, p, above ? 1.0 : 100.0));
    exclude.insert(held);
    std::vector<std::string> refs = p.refs;
    if (p.beside && !avoid_clause.empty())
      t.ineq.push_back(num(kBesideClearance) + " * " + p.refs[0] + ".size - ca.norm_2(" + x +
                       " - " + p.refs[0] + ".position)");
    for (const auto& ref : p.refs)
      if (!p.beside)
        for (const auto& under : supports(ref, scene)) refs.push_back(under);
    finish(refs);
    return t;
  }
  throw NotUnderstood("the offline planner does not know how to formulate \"" + a.text + "\"");
}

// "left robot: A. right robot: B" -> the two parts; a single-arm sentence is one part.
std::vector<ArmSentence> split_arms(const std::string& sub_task, const SceneText& scene) {
  std::vector<ArmSentence> out;
  static const std::regex tag(R"((left|right) (?:robot|arm)\s*:)", std::regex::icase);
  auto begin = std::sregex_iterator(sub_task.begin(), sub_task.end(), tag);
  std::vector<std::pair<std::string, std::size_t>> marks;
  std::vector<std::size_t> starts;
  for (auto it = begin; it != std::sregex_iterator(); ++it) {
    std::string arm = (*it)[1];
    std::transform(arm.begin(), arm.end(), arm.begin(),
                   [](unsigned char c) { return std::tolower(c); });
    marks.emplace_back(arm, static_cast<std::size_t>(it->position() + it->length()));
    starts.push_back(static_cast<std::size_t>(it->position()));
  }
  if (marks.empty()) {
    if (scene.two_arms())
      throw NotUnderstood(
          "a sub-task for two robots names each: \"left robot: ... right robot: ...\"");
    out.push_back({"", normalize(sub_task)});
    return out;
  }
  for (std::size_t i = 0; i < marks.size(); ++i) {
    const std::size_t end = i + 1 < marks.size() ? starts[i + 1] : sub_task.size();
    out.push_back(
        {"_" + marks[i].first, normalize(sub_task.substr(marks[i].second, end - marks[i].second))});
  }
  return out;
}

}  // namespace

dialect::OdAnswer formulate_motion(const std::string& sub_task, const SceneText& scene) {
  dialect::OdAnswer a;
  bool keep = false, apart = false;
  std::vector<std::string> objective;
  for (const ArmSentence& s : split_arms(sub_task, scene)) {
    Terms t = formulate_arm(s, scene);
    objective.insert(objective.end(), t.objective.begin(), t.objective.end());
    a.equality_constraints.insert(a.equality_constraints.end(), t.eq.begin(), t.eq.end());
    a.inequality_constraints.insert(a.inequality_constraints.end(), t.ineq.begin(), t.ineq.end());
    keep = keep || t.keep_distance;
    apart = apart || t.avoid_other_arm;
  }
  if (keep)
    a.equality_constraints.push_back("ca.norm_2(x0_left - x0_right) - ca.norm_2(x_left - x_right)");
  if (apart) a.inequality_constraints.push_back("0.15 - ca.norm_2(x_left - x_right)");
  for (const auto& term : objective) a.objective += (a.objective.empty() ? "" : " + ") + term;
  return a;
}

}  // namespace narrate::language::offline
