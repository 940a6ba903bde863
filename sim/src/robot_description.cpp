// URDF -> RobotDescription. Two passes: the one URDF validator (narrate/urdf/validator.hpp: every
// error names the element and its line), then urdfdom builds the model the values are taken from.

#include "narrate/sim/robot_description.hpp"

#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <filesystem>
#include <functional>
#include <map>
#include <set>

#include "mesh_io.hpp"
#include "narrate/core/error.hpp"
#include "narrate/urdf/compose.hpp"
#include "narrate/urdf/validator.hpp"

namespace narrate::sim {
namespace {

UrdfOrigin origin_of(const std::string& base_dir, const std::string& source,
                     const UrdfOptions& options) {
  UrdfOrigin o;
  o.source = source;
  o.base_dir = base_dir;
  o.package_paths = options.package_paths;
  return o;
}

// ---- conversion from urdfdom -----------------------------------------------------------------

Pose to_pose(const urdf::Pose& p) {
  Pose out;
  out.position = Vec3(p.position.x, p.position.y, p.position.z);
  out.orientation = Quat(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z).normalized();
  return out;
}

// `owner` names the shape in messages: "file:line: link 'x' visual[0]".
Shape to_shape(const urdf::GeometrySharedPtr& g, const UrdfOrigin& origin,
               const std::string& owner) {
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
      const std::string path = resolve_urdf_mesh(m.filename, origin, &looked);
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

std::vector<int> RobotSpec::arm_joints() const {
  std::vector<int> out;
  for (int j : description.movable_joints())
    if (std::find(finger_joints.begin(), finger_joints.end(),
                  description.joints[static_cast<std::size_t>(j)].name) == finger_joints.end())
      out.push_back(j);
  return out;
}

double RobotSpec::max_opening() const {
  double width = 0.0;
  for (const auto& f : finger_joints)
    if (const int j = description.joint_index(f); j >= 0)
      width += description.joints[static_cast<std::size_t>(j)].limits.upper;
  return width;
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
  const UrdfOrigin origin = origin_of(base_dir, source, options);
  const UrdfIndex index = validate_urdf(xml, origin);
  const urdf::ModelInterfaceSharedPtr model = urdf::parseURDF(std::string(xml));
  if (!model) throw InputError(index.message(0, "urdfdom rejected the description (see its log)"));

  RobotDescription d;
  d.name = model->getName();
  d.source = source;
  std::map<std::string, int> link_of;
  // Links in document order keep indices stable and readable.
  for (const UrdfElement& element : index.links) {
    const std::string& name = element.name;
    const urdf::LinkConstSharedPtr ul = model->getLink(name);
    Link link;
    link.name = name;
    const std::string owner = index.message(element.line, "link '" + name + "'");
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
      s.shape = to_shape(c->geometry, origin, owner + " collision[" + std::to_string(k++) + "]");
      link.collisions.push_back(std::move(s));
    }
    k = 0;
    for (const auto& v : ul->visual_array) {
      LinkShape s;
      s.origin = to_pose(v->origin);
      s.shape = to_shape(v->geometry, origin, owner + " visual[" + std::to_string(k++) + "]");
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
  for (const UrdfElement& j : index.joints)
    children[model->getJoint(j.name)->parent_link_name].push_back(j.name);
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
          throw InputError(
              index.message(index.joint_line(jn), "joint '" + jn + "': unsupported type"));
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
  const UrdfOrigin origin = UrdfOrigin::of_file(path, options.package_paths);
  return parse_urdf(read_text_file(path), origin.base_dir, path, options);
}

std::string robots_dir() { return NARRATE_SIM_ROBOTS_DIR; }

RobotSpec panda_spec() {
  RobotSpec spec;
  spec.urdf = read_text_file(robots_dir() + "/panda.urdf");
  spec.description = parse_urdf(spec.urdf, robots_dir(), robots_dir() + "/panda.urdf");
  spec.finger_joints = {"panda_finger_joint1", "panda_finger_joint2"};
  spec.tcp_link = "panda_hand_tcp";
  // The "ready" posture: elbow up, hand pointing down, 0.31 m in front of the base.
  spec.home = {0.0, -0.785398163, 0.0, -2.35619449, 0.0, 1.57079633, 0.785398163};
  spec.max_grasp_force = 70.0;  // Franka Hand: 70 N continuous (140 N peak)
  spec.finger_speed = 0.05;
  return spec;
}

namespace {

// The UR5e with the 85 mm parallel gripper at its flange. Home: the gripper pointing down,
// fingers closing along the world's y at yaw 0 (as the Panda's), the tool 0.49 m in front of
// the base and 0.5 m up.
RobotSpec ur5e_spec() {
  PlacedUrdf arm, gripper;
  arm.xml = read_text_file(robots_dir() + "/ur5e.urdf");
  arm.origin = UrdfOrigin::of_file(robots_dir() + "/ur5e.urdf");
  gripper.xml = read_text_file(robots_dir() + "/grippers/parallel_85.urdf");
  gripper.origin = UrdfOrigin::of_file(robots_dir() + "/grippers/parallel_85.urdf");
  RobotSpec spec;
  spec.urdf = attach_urdf(arm, "flange", gripper);
  spec.description = parse_urdf(spec.urdf, robots_dir(), "ur5e.urdf with parallel_85.urdf");
  spec.finger_joints = {"gripper_finger_joint1", "gripper_finger_joint2"};
  spec.tcp_link = "gripper_tcp";
  spec.home = {3.1415926536,  -1.5707963268, 1.5707963268,
               -1.5707963268, -1.5707963268, -1.5707963268};
  spec.max_grasp_force = 117.0;  // 235 N grip force over two fingers
  spec.finger_speed = 0.075;     // 150 mm/s closing
  return spec;
}

}  // namespace

std::vector<std::string> robot_names() {
  std::vector<std::string> names;
  for (const auto& entry : std::filesystem::directory_iterator(robots_dir()))
    if (entry.is_regular_file() && entry.path().extension() == ".urdf")
      names.push_back(entry.path().stem().string());
  std::sort(names.begin(), names.end());
  return names;
}

RobotSpec robot_spec(const std::string& name) {
  const std::vector<std::string> known = robot_names();
  if (std::find(known.begin(), known.end(), name) == known.end()) {
    std::string list;
    for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
    throw InputError("robot \"" + name + "\": no such model in " + robots_dir() + " (" + list +
                     ")");
  }
  if (name == "panda") return panda_spec();
  if (name == "ur5e") return ur5e_spec();
  const std::string path = robots_dir() + "/" + name + ".urdf";
  RobotSpec spec = generic_spec(load_urdf(path));
  spec.urdf = read_text_file(path);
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
