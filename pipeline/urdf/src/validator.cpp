// The URDF validator: tinyxml2 reads the text with line numbers, then the structure (which
// elements stand where), the values (numbers, masses, inertias, limits, shapes, meshes) and the
// tree (one root, every link reached, no loop) are checked in document order.

#include "narrate/urdf/validator.hpp"

#include <tinyxml2.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <initializer_list>
#include <map>
#include <set>
#include <sstream>

#include "narrate/core/error.hpp"

namespace narrate {
namespace {

namespace fs = std::filesystem;
using tinyxml2::XMLElement;

std::string fmt(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

// "source:line: what", the form of every message about a URDF.
std::string located(const std::string& source, int line, std::string_view what) {
  std::string m = source;
  if (line > 0) m += ":" + std::to_string(line);
  m += ": ";
  m += what;
  return m;
}

// An extension element (gazebo:..., xacro:...) is the business of whoever defines it.
bool namespaced(const char* name) { return std::string_view(name).find(':') != std::string::npos; }

// The elements the URDF format has inside each element this validator knows.
using Allowed = std::initializer_list<const char*>;
constexpr Allowed kRobotChildren = {"link",         "joint",  "material",
                                    "transmission", "gazebo", "ros2_control"};
constexpr Allowed kLinkChildren = {"inertial", "visual", "collision"};
constexpr Allowed kJointChildren = {"origin", "parent",      "child",
                                    "axis",   "calibration", "dynamics",
                                    "limit",  "mimic",       "safety_controller"};
constexpr Allowed kInertialChildren = {"origin", "mass", "inertia"};
constexpr Allowed kVisualChildren = {"origin", "geometry", "material"};
constexpr Allowed kCollisionChildren = {"origin", "geometry"};
constexpr Allowed kMaterialChildren = {"color", "texture"};

class Validator {
 public:
  explicit Validator(const UrdfOrigin& origin) : origin_(origin) {}

  UrdfIndex run(const tinyxml2::XMLDocument& doc) {
    const XMLElement* robot = doc.FirstChildElement("robot");
    if (!robot) fail(doc.FirstChildElement(), "the root element must be <robot>");
    if (!robot->Attribute("name")) fail(robot, "<robot> lacks a name");
    check_children(robot, kRobotChildren, "<robot>");
    for (const XMLElement* m = robot->FirstChildElement("material"); m;
         m = m->NextSiblingElement("material"))
      check_children(m, kMaterialChildren, "<material>");
    index_.origin = origin_;
    check_links(robot);
    check_joints(robot);
    check_tree(robot);
    return std::move(index_);
  }

 private:
  [[noreturn]] void fail(const XMLElement* at, const std::string& what) const {
    throw InputError(located(origin_.source, at ? at->GetLineNum() : 0, what));
  }

  void check_children(const XMLElement* e, Allowed allowed, const std::string& owner) const {
    for (const XMLElement* c = e->FirstChildElement(); c; c = c->NextSiblingElement()) {
      const std::string_view name = c->Name();
      if (namespaced(c->Name()) ||
          std::any_of(allowed.begin(), allowed.end(), [&](const char* a) { return name == a; }))
        continue;
      std::string expected;
      for (const char* a : allowed) expected += (expected.empty() ? "" : ", ") + std::string(a);
      fail(c, owner + ": unknown element <" + std::string(name) + "> (expected " + expected + ")");
    }
  }

  // Numbers separated by spaces, exactly `n` of them, all finite.
  std::vector<double> numbers(const XMLElement* e, const char* attribute, std::size_t n,
                              const std::string& owner) const {
    const char* text = e->Attribute(attribute);
    if (!text) fail(e, owner + ": <" + e->Name() + "> lacks the attribute '" + attribute + "'");
    std::istringstream in(text);
    std::vector<double> values;
    std::string token;
    while (in >> token) {
      char* end = nullptr;
      const double v = std::strtod(token.c_str(), &end);
      if (end == token.c_str() || *end != '\0' || !std::isfinite(v))
        fail(e, owner + ": <" + e->Name() + " " + attribute + "=\"" + text +
                    "\">: expected numbers, found '" + token + "'");
      values.push_back(v);
    }
    if (values.size() != n)
      fail(e, owner + ": <" + e->Name() + " " + attribute + "=\"" + text + "\">: expected " +
                  std::to_string(n) + " number(s), found " + std::to_string(values.size()));
    return values;
  }

  double number(const XMLElement* e, const char* attribute, const std::string& owner) const {
    return numbers(e, attribute, 1, owner)[0];
  }

  void check_origin(const XMLElement* parent, const std::string& owner) const {
    if (const XMLElement* o = parent->FirstChildElement("origin")) {
      if (o->Attribute("xyz")) numbers(o, "xyz", 3, owner);
      if (o->Attribute("rpy")) numbers(o, "rpy", 3, owner);
    }
  }

  void check_inertial(const XMLElement* inertial, const std::string& owner) const {
    check_children(inertial, kInertialChildren, owner + " <inertial>");
    check_origin(inertial, owner);
    const XMLElement* mass = inertial->FirstChildElement("mass");
    if (!mass) fail(inertial, owner + ": <inertial> has no <mass>");
    const double m = number(mass, "value", owner);
    if (!(m > 0.0)) fail(mass, owner + ": inertial mass must be > 0, found " + fmt(m));
    const XMLElement* in = inertial->FirstChildElement("inertia");
    if (!in) fail(inertial, owner + ": <inertial> has no <inertia>");
    Eigen::Matrix3d I;
    const double ixx = number(in, "ixx", owner), iyy = number(in, "iyy", owner),
                 izz = number(in, "izz", owner), ixy = number(in, "ixy", owner),
                 ixz = number(in, "ixz", owner), iyz = number(in, "iyz", owner);
    I << ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz;
    const Eigen::Vector3d p = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(I).eigenvalues();
    if (!(p.minCoeff() > 0.0))
      fail(in, owner + ": inertia must be positive definite; principal moments " + fmt(p[0]) +
                   ", " + fmt(p[1]) + ", " + fmt(p[2]));
    // A rigid body's principal moments obey the triangle inequality (small slack for rounding).
    const double slack = 1e-6 * p.sum();
    if (p[0] + p[1] < p[2] - slack)
      fail(in, owner + ": inertia is not physical: principal moments " + fmt(p[0]) + " + " +
                   fmt(p[1]) + " < " + fmt(p[2]));
  }

  void check_shape(const XMLElement* shape, const std::string& owner) const {
    const std::string kind = shape->Name();
    if (kind == "box") {
      for (double v : numbers(shape, "size", 3, owner))
        if (!(v > 0.0)) fail(shape, owner + ": box size must be > 0, found " + fmt(v));
    } else if (kind == "cylinder") {
      for (const char* a : {"radius", "length"})
        if (!(number(shape, a, owner) > 0.0))
          fail(shape, owner + ": cylinder " + a + " must be > 0");
    } else if (kind == "sphere") {
      if (!(number(shape, "radius", owner) > 0.0))
        fail(shape, owner + ": sphere radius must be > 0");
    } else if (kind == "mesh") {
      const char* file = shape->Attribute("filename");
      if (!file) fail(shape, owner + ": <mesh> lacks 'filename'");
      if (shape->Attribute("scale")) numbers(shape, "scale", 3, owner);
      std::string looked;
      if (resolve_urdf_mesh(file, origin_, &looked).empty())
        fail(shape, owner + ": mesh '" + file + "' not found (looked for " + looked + ")");
    } else {
      fail(shape, owner + ": unsupported geometry <" + kind + "> (box, cylinder, sphere, mesh)");
    }
  }

  void check_geometry(const XMLElement* holder, Allowed allowed, const std::string& owner) const {
    check_children(holder, allowed, owner);
    check_origin(holder, owner);
    if (const XMLElement* m = holder->FirstChildElement("material"))
      check_children(m, kMaterialChildren, owner + " <material>");
    const XMLElement* g = holder->FirstChildElement("geometry");
    if (!g) fail(holder, owner + ": <" + holder->Name() + "> has no <geometry>");
    const XMLElement* shape = g->FirstChildElement();
    if (!shape) fail(g, owner + ": <geometry> is empty");
    if (shape->NextSiblingElement())
      fail(shape->NextSiblingElement(), owner + ": <geometry> holds more than one shape");
    check_shape(shape, owner);
  }

  void check_links(const XMLElement* robot) {
    for (const XMLElement* l = robot->FirstChildElement("link"); l;
         l = l->NextSiblingElement("link")) {
      const char* name = l->Attribute("name");
      if (!name || !*name) fail(l, "a <link> lacks a name");
      if (!links_.emplace(name, l).second)
        fail(l, std::string("link '") + name + "' is defined twice");
      index_.links.push_back({name, l->GetLineNum()});
      const std::string owner = std::string("link '") + name + "'";
      check_children(l, kLinkChildren, owner);
      if (const XMLElement* in = l->FirstChildElement("inertial")) check_inertial(in, owner);
      int k = 0;
      for (const XMLElement* v = l->FirstChildElement("visual"); v;
           v = v->NextSiblingElement("visual"), ++k)
        check_geometry(v, kVisualChildren, owner + " visual[" + std::to_string(k) + "]");
      k = 0;
      for (const XMLElement* c = l->FirstChildElement("collision"); c;
           c = c->NextSiblingElement("collision"), ++k)
        check_geometry(c, kCollisionChildren, owner + " collision[" + std::to_string(k) + "]");
    }
    if (links_.empty()) fail(robot, "the robot has no <link>");
  }

  void check_limit(const XMLElement* j, const std::string& type, const std::string& owner) const {
    const XMLElement* lim = j->FirstChildElement("limit");
    if (!lim) {
      if (type == "revolute" || type == "prismatic")
        fail(j, owner + ": a " + type + " joint needs a <limit>");
      return;
    }
    const double lo = lim->Attribute("lower") ? number(lim, "lower", owner) : 0.0;
    const double hi = lim->Attribute("upper") ? number(lim, "upper", owner) : 0.0;
    if (lo > hi) fail(lim, owner + ": limit lower " + fmt(lo) + " > upper " + fmt(hi));
    if (number(lim, "effort", owner) < 0.0) fail(lim, owner + ": limit effort must be >= 0");
    if (number(lim, "velocity", owner) < 0.0) fail(lim, owner + ": limit velocity must be >= 0");
  }

  // The joint's type after checking it is one a serial arm can have.
  std::string check_type(const XMLElement* j, const std::string& owner) const {
    const char* type = j->Attribute("type");
    if (!type) fail(j, owner + " lacks a type");
    const std::string t = type;
    if (t == "floating" || t == "planar")
      fail(j, owner + ": joint type '" + t +
                  "' is not supported (revolute, continuous, prismatic, fixed)");
    if (t != "revolute" && t != "continuous" && t != "prismatic" && t != "fixed")
      fail(j, owner + ": unknown joint type '" + t + "'");
    return t;
  }

  void check_ends(const XMLElement* j, const std::string& name, const std::string& owner) {
    std::string ends[2];
    const char* tags[2] = {"parent", "child"};
    for (int e = 0; e < 2; ++e) {
      const XMLElement* x = j->FirstChildElement(tags[e]);
      if (!x || !x->Attribute("link")) fail(j, owner + " has no <" + tags[e] + " link=\"...\">");
      ends[e] = x->Attribute("link");
      if (!links_.count(ends[e]))
        fail(x, owner + ": " + tags[e] + " link '" + ends[e] + "' is not defined");
    }
    if (ends[0] == ends[1]) fail(j, owner + " connects link '" + ends[0] + "' to itself");
    const auto [it, fresh] = parent_joint_of_.emplace(ends[1], name);
    if (!fresh)
      fail(j, owner + ": link '" + ends[1] + "' already has a parent joint '" + it->second + "'");
    below_[ends[0]].push_back(ends[1]);
  }

  void check_joints(const XMLElement* robot) {
    std::set<std::string> names;
    for (const XMLElement* j = robot->FirstChildElement("joint"); j;
         j = j->NextSiblingElement("joint")) {
      const char* name = j->Attribute("name");
      if (!name || !*name) fail(j, "a <joint> lacks a name");
      const std::string owner = std::string("joint '") + name + "'";
      if (!names.insert(name).second) fail(j, owner + " is defined twice");
      check_children(j, kJointChildren, owner);
      const std::string type = check_type(j, owner);
      check_origin(j, owner);
      check_ends(j, name, owner);
      if (const XMLElement* axis = j->FirstChildElement("axis")) {
        const auto a = numbers(axis, "xyz", 3, owner);
        if (std::hypot(a[0], a[1], a[2]) < 1e-9) fail(axis, owner + ": axis must not be zero");
      }
      check_limit(j, type, owner);
      index_.joints.push_back({name, j->GetLineNum()});
    }
  }

  // Exactly one root; every other link hangs from a joint (a missing joint leaves a link loose)
  // and is reached from the root (a loop elsewhere would leave some unreached).
  void check_tree(const XMLElement* robot) {
    std::vector<std::string> roots;
    for (const UrdfElement& l : index_.links)
      if (!parent_joint_of_.count(l.name)) roots.push_back(l.name);
    if (roots.empty()) fail(robot, "the links form a loop: no root link");
    if (roots.size() > 1) {
      // Name the loose links in document order; the first link is the likely root.
      const std::string& root = index_.links.front().name;
      if (!parent_joint_of_.count(root)) {
        for (const auto& r : roots)
          if (r != root)
            fail(links_.at(r), "link '" + r + "' is not connected: no joint has it as child " +
                                   "(a missing joint?); only the root '" + root +
                                   "' may lack a parent joint");
      }
      fail(links_.at(roots[1]),
           "two root links, '" + roots[0] + "' and '" + roots[1] + "': a joint is missing");
    }
    std::set<std::string> reached{roots[0]};
    std::vector<std::string> todo{roots[0]};
    while (!todo.empty()) {
      const std::string l = todo.back();
      todo.pop_back();
      for (const auto& c : below_[l])
        if (reached.insert(c).second) todo.push_back(c);
    }
    for (const UrdfElement& l : index_.links)
      if (!reached.count(l.name))
        fail(links_.at(l.name), "link '" + l.name + "' is part of a joint loop, not of the tree " +
                                    "under '" + roots[0] + "'");
    index_.root_link = roots[0];
  }

  const UrdfOrigin& origin_;
  UrdfIndex index_;
  std::map<std::string, const XMLElement*> links_;
  std::map<std::string, std::string> parent_joint_of_;     // child link -> joint
  std::map<std::string, std::vector<std::string>> below_;  // parent link -> child links
};

bool exists_file(const fs::path& p) {
  std::error_code ec;
  return fs::is_regular_file(p, ec);
}

std::vector<fs::path> mesh_candidates(const std::string& filename, const UrdfOrigin& origin) {
  if (filename.rfind("package://", 0) == 0) {
    const std::string rest = filename.substr(10);
    const auto slash = rest.find('/');
    const std::string package = rest.substr(0, slash);
    const std::string inside = slash == std::string::npos ? "" : rest.substr(slash + 1);
    std::vector<fs::path> candidates;
    for (fs::path dir = fs::absolute(origin.base_dir); !dir.empty(); dir = dir.parent_path()) {
      if (dir.filename() == package) candidates.push_back(dir / inside);
      if (dir == dir.parent_path()) break;
    }
    for (const auto& p : origin.package_paths) candidates.push_back(fs::path(p) / package / inside);
    return candidates;
  }
  if (filename.rfind("file://", 0) == 0) return {filename.substr(7)};
  if (fs::path(filename).is_absolute()) return {filename};
  return {fs::path(origin.base_dir) / filename};
}

}  // namespace

UrdfOrigin UrdfOrigin::of_file(const std::string& path, std::vector<std::string> package_paths) {
  UrdfOrigin o;
  o.source = path;
  const std::string dir = fs::path(path).parent_path().string();
  o.base_dir = dir.empty() ? "." : dir;
  o.package_paths = std::move(package_paths);
  return o;
}

int UrdfIndex::link_line(std::string_view name) const {
  for (const auto& l : links)
    if (l.name == name) return l.line;
  return 0;
}

int UrdfIndex::joint_line(std::string_view name) const {
  for (const auto& j : joints)
    if (j.name == name) return j.line;
  return 0;
}

std::string UrdfIndex::message(int line, std::string_view what) const {
  return located(origin.source, line, what);
}

UrdfIndex validate_urdf(std::string_view xml, const UrdfOrigin& origin) {
  tinyxml2::XMLDocument doc;
  if (doc.Parse(xml.data(), xml.size()) != tinyxml2::XML_SUCCESS)
    throw InputError(located(origin.source, doc.ErrorLineNum(),
                             std::string("not well-formed XML: ") + doc.ErrorStr()));
  return Validator(origin).run(doc);
}

std::string resolve_urdf_mesh(const std::string& filename, const UrdfOrigin& origin,
                              std::string* looked) {
  std::string tried;
  for (const auto& c : mesh_candidates(filename, origin)) {
    if (exists_file(c)) return c.string();
    tried += (tried.empty() ? "" : ", ") + c.string();
  }
  if (looked) *looked = tried.empty() ? "nothing: no package directory named in it" : tried;
  return "";
}

}  // namespace narrate
