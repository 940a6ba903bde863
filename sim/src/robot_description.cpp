// URDF -> RobotDescription. Two passes: a structural check of the XML (so every error can name
// the element and its line), then urdfdom builds the model the values are taken from.

#include "narrate/sim/robot_description.hpp"

#include <tinyxml2.h>
#include <urdf_parser/urdf_parser.h>
#include <Eigen/Eigenvalues>

#include <cmath>
#include <filesystem>
#include <functional>
#include <map>
#include <set>
#include <sstream>

#include "mesh_io.hpp"
#include "narrate/core/error.hpp"

namespace narrate::sim {
namespace {

namespace fs = std::filesystem;
using tinyxml2::XMLElement;

// ---- structural pass -------------------------------------------------------------------------

class Checker {
 public:
  Checker(const std::string& source, const std::string& base_dir, const UrdfOptions& options)
      : source_(source), base_dir_(base_dir), options_(options) {}

  [[noreturn]] void fail(const XMLElement* at, const std::string& what) const {
    std::ostringstream s;
    s << source_;
    if (at) s << ":" << at->GetLineNum();
    s << ": " << what;
    throw InputError(s.str());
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
    const Vec3 p = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(I).eigenvalues();
    if (!(p.minCoeff() > 0.0))
      fail(in, owner + ": inertia must be positive definite; principal moments " + fmt(p[0]) +
                   ", " + fmt(p[1]) + ", " + fmt(p[2]));
    // A rigid body's principal moments obey the triangle inequality (small slack for rounding).
    const double slack = 1e-6 * p.sum();
    if (p[0] + p[1] < p[2] - slack)
      fail(in, owner + ": inertia is not physical: principal moments " + fmt(p[0]) + " + " +
                   fmt(p[1]) + " < " + fmt(p[2]));
  }

  void check_geometry(const XMLElement* holder, const std::string& owner) const {
    check_origin(holder, owner);
    const XMLElement* g = holder->FirstChildElement("geometry");
    if (!g) fail(holder, owner + ": <" + holder->Name() + "> has no <geometry>");
    const XMLElement* shape = g->FirstChildElement();
    if (!shape) fail(g, owner + ": <geometry> is empty");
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
      if (resolve_mesh(file, base_dir_, options_, &looked).empty())
        fail(shape, owner + ": mesh '" + file + "' not found (looked for " + looked + ")");
    } else {
      fail(shape, owner + ": unsupported geometry <" + kind + "> (box, cylinder, sphere, mesh)");
    }
  }

  static std::string fmt(double v) {
    std::ostringstream s;
    s << v;
    return s.str();
  }

  // Returns the joint names in document order, after checking the whole tree.
  std::vector<std::string> check(const tinyxml2::XMLDocument& doc) const {
    const XMLElement* robot = doc.FirstChildElement("robot");
    if (!robot) fail(doc.FirstChildElement(), "the root element must be <robot>");
    if (!robot->Attribute("name")) fail(robot, "<robot> lacks a name");

    std::map<std::string, const XMLElement*> links;
    for (const XMLElement* l = robot->FirstChildElement("link"); l;
         l = l->NextSiblingElement("link")) {
      const char* name = l->Attribute("name");
      if (!name || !*name) fail(l, "a <link> lacks a name");
      if (!links.emplace(name, l).second)
        fail(l, std::string("link '") + name + "' is defined twice");
      const std::string owner = std::string("link '") + name + "'";
      if (const XMLElement* in = l->FirstChildElement("inertial")) check_inertial(in, owner);
      int k = 0;
      for (const XMLElement* v = l->FirstChildElement("visual"); v;
           v = v->NextSiblingElement("visual"), ++k)
        check_geometry(v, owner + " visual[" + std::to_string(k) + "]");
      k = 0;
      for (const XMLElement* c = l->FirstChildElement("collision"); c;
           c = c->NextSiblingElement("collision"), ++k)
        check_geometry(c, owner + " collision[" + std::to_string(k) + "]");
    }
    if (links.empty()) fail(robot, "the robot has no <link>");

    std::vector<std::string> joint_order;
    std::set<std::string> joint_names;
    std::map<std::string, std::string> parent_joint_of;  // child link -> joint
    for (const XMLElement* j = robot->FirstChildElement("joint"); j;
         j = j->NextSiblingElement("joint")) {
      const char* name = j->Attribute("name");
      if (!name || !*name) fail(j, "a <joint> lacks a name");
      const std::string owner = std::string("joint '") + name + "'";
      if (!joint_names.insert(name).second) fail(j, owner + " is defined twice");
      const char* type = j->Attribute("type");
      if (!type) fail(j, owner + " lacks a type");
      const std::string t = type;
      if (t == "floating" || t == "planar")
        fail(j, owner + ": joint type '" + t +
                    "' is not supported (revolute, continuous, prismatic, fixed)");
      if (t != "revolute" && t != "continuous" && t != "prismatic" && t != "fixed")
        fail(j, owner + ": unknown joint type '" + t + "'");
      check_origin(j, owner);
      std::string ends[2];
      const char* tags[2] = {"parent", "child"};
      for (int e = 0; e < 2; ++e) {
        const XMLElement* x = j->FirstChildElement(tags[e]);
        if (!x || !x->Attribute("link")) fail(j, owner + " has no <" + tags[e] + " link=\"...\">");
        ends[e] = x->Attribute("link");
        if (!links.count(ends[e]))
          fail(x, owner + ": " + tags[e] + " link '" + ends[e] + "' is not defined");
      }
      if (ends[0] == ends[1]) fail(j, owner + " connects link '" + ends[0] + "' to itself");
      const auto [it, fresh] = parent_joint_of.emplace(ends[1], name);
      if (!fresh)
        fail(j, owner + ": link '" + ends[1] + "' already has a parent joint '" + it->second + "'");
      if (const XMLElement* axis = j->FirstChildElement("axis")) {
        const auto a = numbers(axis, "xyz", 3, owner);
        if (std::hypot(a[0], a[1], a[2]) < 1e-9) fail(axis, owner + ": axis must not be zero");
      }
      if (t == "revolute" || t == "prismatic") {
        const XMLElement* lim = j->FirstChildElement("limit");
        if (!lim) fail(j, owner + ": a " + t + " joint needs a <limit>");
        const double lo = lim->Attribute("lower") ? number(lim, "lower", owner) : 0.0;
        const double hi = lim->Attribute("upper") ? number(lim, "upper", owner) : 0.0;
        if (lo > hi) fail(lim, owner + ": limit lower " + fmt(lo) + " > upper " + fmt(hi));
        if (number(lim, "effort", owner) < 0.0) fail(lim, owner + ": limit effort must be >= 0");
        if (number(lim, "velocity", owner) < 0.0)
          fail(lim, owner + ": limit velocity must be >= 0");
      }
      joint_order.push_back(name);
    }

    // Exactly one root; every other link hangs from a joint (a missing joint leaves a link loose).
    std::vector<std::string> roots;
    for (const auto& [name, element] : links)
      if (!parent_joint_of.count(name)) roots.push_back(name);
    if (roots.empty()) fail(robot, "the links form a loop: no root link");
    if (roots.size() > 1) {
      // Name the loose links in document order; the first link is the likely root.
      std::string root = robot->FirstChildElement("link")->Attribute("name");
      if (!parent_joint_of.count(root)) {
        for (const auto& r : roots)
          if (r != root)
            fail(links.at(r), "link '" + r + "' is not connected: no joint has it as child " +
                                  "(a missing joint?); only the root '" + root +
                                  "' may lack a parent joint");
      }
      fail(links.at(roots[1]),
           "two root links, '" + roots[0] + "' and '" + roots[1] + "': a joint is missing");
    }
    // Every link reachable from the root (a loop elsewhere would leave some unreachable).
    std::map<std::string, std::vector<std::string>> below;
    for (const auto& [child, joint] : parent_joint_of) {
      const XMLElement* j = robot->FirstChildElement("joint");
      while (j && std::string(j->Attribute("name")) != joint) j = j->NextSiblingElement("joint");
      below[j->FirstChildElement("parent")->Attribute("link")].push_back(child);
    }
    std::set<std::string> reached{roots[0]};
    std::vector<std::string> todo{roots[0]};
    while (!todo.empty()) {
      const std::string l = todo.back();
      todo.pop_back();
      for (const auto& c : below[l])
        if (reached.insert(c).second) todo.push_back(c);
    }
    for (const auto& [name, element] : links)
      if (!reached.count(name))
        fail(element, "link '" + name + "' is part of a joint loop, not of the tree under '" +
                          roots[0] + "'");
    return joint_order;
  }

 private:
  std::string source_, base_dir_;
  const UrdfOptions& options_;
};

// ---- conversion from urdfdom -----------------------------------------------------------------

Pose to_pose(const urdf::Pose& p) {
  Pose out;
  out.position = Vec3(p.position.x, p.position.y, p.position.z);
  out.orientation = Quat(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z).normalized();
  return out;
}

Shape to_shape(const urdf::GeometrySharedPtr& g, const std::string& base_dir,
               const UrdfOptions& options, const std::string& owner) {
  switch (g->type) {
    case urdf::Geometry::BOX: {
      const auto& b = static_cast<const urdf::Box&>(*g);
      return Shape::box(Vec3(b.dim.x, b.dim.y, b.dim.z));
    }
    case urdf::Geometry::CYLINDER: {
      const auto& c = static_cast<const urdf::Cylinder&>(*g);
      return Shape::cylinder(c.radius, c.length);
    }
    case urdf::Geometry::SPHERE:
      return Shape::sphere(static_cast<const urdf::Sphere&>(*g).radius);
    case urdf::Geometry::MESH: {
      const auto& m = static_cast<const urdf::Mesh&>(*g);
      std::string looked;
      const std::string path = resolve_mesh(m.filename, base_dir, options, &looked);
      Shape s;
      s.kind = ShapeKind::Mesh;
      s.mesh_file = m.filename;
      s.scale = Vec3(m.scale.x, m.scale.y, m.scale.z);
      s.mesh = std::make_shared<const Mesh>(read_mesh(path, owner));
      return s;
    }
  }
  throw InputError(owner + ": unsupported geometry");
}

}  // namespace

int RobotDescription::link_index(std::string_view link) const {
  for (std::size_t i = 0; i < links.size(); ++i)
    if (links[i].name == link) return static_cast<int>(i);
  return -1;
}

int RobotDescription::joint_index(std::string_view joint) const {
  for (std::size_t i = 0; i < joints.size(); ++i)
    if (joints[i].name == joint) return static_cast<int>(i);
  return -1;
}

std::vector<int> RobotDescription::movable_joints() const {
  std::vector<int> out;
  for (std::size_t i = 0; i < joints.size(); ++i)
    if (joints[i].movable()) out.push_back(static_cast<int>(i));
  return out;
}

std::vector<int> RobotDescription::path_to(int link) const {
  std::vector<int> path;
  while (link >= 0 && links[link].parent_joint >= 0) {
    path.insert(path.begin(), links[link].parent_joint);
    link = joints[links[link].parent_joint].parent_link;
  }
  return path;
}

Pose RobotDescription::link_pose(int link, const std::vector<double>& q) const {
  const std::vector<int> movable = movable_joints();
  Iso3 t = Iso3::Identity();
  for (int j : path_to(link)) {
    const Joint& joint = joints[j];
    t = t * joint.origin.isometry();
    if (!joint.movable()) continue;
    const auto it = std::find(movable.begin(), movable.end(), j);
    const auto k = static_cast<std::size_t>(it - movable.begin());
    const double v = k < q.size() ? q[k] : 0.0;
    if (joint.type == JointType::Prismatic)
      t.translate(joint.axis * v);
    else
      t.rotate(Eigen::AngleAxisd(v, joint.axis));
  }
  return Pose::from(t);
}

RobotDescription parse_urdf(std::string_view xml, const std::string& base_dir,
                            const std::string& source, const UrdfOptions& options) {
  tinyxml2::XMLDocument doc;
  const std::string text(xml);
  if (doc.Parse(text.c_str(), text.size()) != tinyxml2::XML_SUCCESS) {
    throw InputError(source + ":" + std::to_string(doc.ErrorLineNum()) +
                     ": not well-formed XML: " + doc.ErrorStr());
  }
  const Checker checker(source, base_dir, options);
  const std::vector<std::string> joint_order = checker.check(doc);

  const urdf::ModelInterfaceSharedPtr model = urdf::parseURDF(text);
  if (!model) throw InputError(source + ": urdfdom rejected the description (see its log)");

  RobotDescription d;
  d.name = model->getName();
  d.source = source;
  std::map<std::string, int> link_of;
  // Links in document order keep indices stable and readable.
  for (const XMLElement* l = doc.FirstChildElement("robot")->FirstChildElement("link"); l;
       l = l->NextSiblingElement("link")) {
    const std::string name = l->Attribute("name");
    const urdf::LinkConstSharedPtr ul = model->getLink(name);
    Link link;
    link.name = name;
    const std::string owner = "link '" + name + "'";
    if (ul->inertial) {
      const auto& in = *ul->inertial;
      Inertial inertial;
      inertial.mass = in.mass;
      const Pose o = to_pose(in.origin);
      inertial.com = o.position;
      Eigen::Matrix3d I;
      I << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
      const Eigen::Matrix3d R = o.orientation.toRotationMatrix();
      inertial.inertia = R * I * R.transpose();  // into link axes
      link.inertial = inertial;
    }
    int k = 0;
    for (const auto& c : ul->collision_array) {
      LinkShape s;
      s.origin = to_pose(c->origin);
      s.shape = to_shape(c->geometry, base_dir, options,
                         owner + " collision[" + std::to_string(k++) + "]");
      link.collisions.push_back(std::move(s));
    }
    k = 0;
    for (const auto& v : ul->visual_array) {
      LinkShape s;
      s.origin = to_pose(v->origin);
      s.shape =
          to_shape(v->geometry, base_dir, options, owner + " visual[" + std::to_string(k++) + "]");
      if (v->material)
        s.appearance.colour = {v->material->color.r, v->material->color.g, v->material->color.b,
                               v->material->color.a};
      link.visuals.push_back(std::move(s));
    }
    link_of[name] = static_cast<int>(d.links.size());
    d.links.push_back(std::move(link));
  }

  // Joints depth-first from the root, siblings in document order.
  std::map<std::string, std::vector<std::string>> children;  // parent link -> joints
  for (const auto& jn : joint_order) children[model->getJoint(jn)->parent_link_name].push_back(jn);
  d.root_link = link_of.at(model->getRoot()->name);
  std::function<void(const std::string&)> visit = [&](const std::string& link_name) {
    for (const auto& jn : children[link_name]) {
      const urdf::JointConstSharedPtr uj = model->getJoint(jn);
      Joint j;
      j.name = jn;
      switch (uj->type) {
        case urdf::Joint::REVOLUTE:
          j.type = JointType::Revolute;
          break;
        case urdf::Joint::CONTINUOUS:
          j.type = JointType::Continuous;
          break;
        case urdf::Joint::PRISMATIC:
          j.type = JointType::Prismatic;
          break;
        case urdf::Joint::FIXED:
          j.type = JointType::Fixed;
          break;
        default:
          throw InputError(source + ": joint '" + jn + "': unsupported type");
      }
      j.parent_link = link_of.at(uj->parent_link_name);
      j.child_link = link_of.at(uj->child_link_name);
      j.origin = to_pose(uj->parent_to_joint_origin_transform);
      j.axis = Vec3(uj->axis.x, uj->axis.y, uj->axis.z);
      if (j.axis.norm() < 1e-9) j.axis = Vec3::UnitX();  // urdfdom's default
      j.axis.normalize();
      if (uj->limits) {
        j.limits.lower = uj->limits->lower;
        j.limits.upper = uj->limits->upper;
        j.limits.effort = uj->limits->effort;
        j.limits.velocity = uj->limits->velocity;
      }
      j.limits.bounded = j.type == JointType::Revolute || j.type == JointType::Prismatic;
      if (uj->dynamics) j.damping = uj->dynamics->damping;
      const int index = static_cast<int>(d.joints.size());
      d.links[j.parent_link].child_joints.push_back(index);
      d.links[j.child_link].parent_joint = index;
      d.joints.push_back(std::move(j));
      visit(uj->child_link_name);
    }
  };
  visit(model->getRoot()->name);
  return d;
}

RobotDescription load_urdf(const std::string& path, const UrdfOptions& options) {
  const std::string text = read_text_file(path);
  const std::string base = fs::path(path).parent_path().string();
  return parse_urdf(text, base.empty() ? "." : base, path, options);
}

std::string robots_dir() { return NARRATE_SIM_ROBOTS_DIR; }

RobotSpec panda_spec() {
  RobotSpec spec;
  spec.description = load_urdf(robots_dir() + "/panda.urdf");
  spec.finger_joints = {"panda_finger_joint1", "panda_finger_joint2"};
  spec.tcp_link = "panda_hand_tcp";
  // The "ready" posture: elbow up, hand pointing down, 0.31 m in front of the base.
  spec.home = {0.0, -0.785398163, 0.0, -2.35619449, 0.0, 1.57079633, 0.785398163};
  spec.max_grasp_force = 70.0;  // Franka Hand: 70 N continuous (140 N peak)
  spec.finger_speed = 0.05;
  return spec;
}

RobotSpec generic_spec(RobotDescription description) {
  RobotSpec spec;
  std::set<int> fingers;
  for (int j : description.movable_joints()) {
    const Joint& joint = description.joints[j];
    if (joint.type == JointType::Prismatic && joint.name.find("finger") != std::string::npos) {
      spec.finger_joints.push_back(joint.name);
      fingers.insert(j);
    }
  }
  std::size_t deepest = 0;
  for (std::size_t l = 0; l < description.links.size(); ++l) {
    const auto path = description.path_to(static_cast<int>(l));
    const bool under_finger =
        std::any_of(path.begin(), path.end(), [&](int j) { return fingers.count(j) > 0; });
    if (!under_finger && path.size() >= deepest) {
      deepest = path.size();
      spec.tcp_link = description.links[l].name;
    }
  }
  for (int j : description.movable_joints()) {
    if (fingers.count(j)) continue;
    const JointLimits& lim = description.joints[j].limits;
    const bool zero_inside = !lim.bounded || (lim.lower <= 0.0 && 0.0 <= lim.upper);
    spec.home.push_back(zero_inside ? 0.0 : 0.5 * (lim.lower + lim.upper));
  }
  spec.description = std::move(description);
  return spec;
}

}  // namespace narrate::sim
