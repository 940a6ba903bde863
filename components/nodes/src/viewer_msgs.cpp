#include "viewer_msgs.hpp"

#include <array>

#include "ros_time.hpp"

namespace narrate::nodes {
namespace {

using visualization_msgs::msg::Marker;
namespace kind = visualization_msgs::msg::Marker_Constants;

// Drawing sizes (m): viewers need some extent for what has none of its own.
constexpr double kFlat = 0.004;        // a round plate without a box: a thin disc
constexpr double kPoint = 0.01;        // an object of no size
constexpr double kTextHeight = 0.025;  // a label's letters
constexpr double kLabelGap = 0.02;     // between an object's top and its label
constexpr double kLineWidth = 0.004;   // a plan's strip
constexpr double kGripperPoint = 0.015;

// One colour; a ROS colour's components are floats.
std_msgs::msg::ColorRGBA rgba(double r, double g, double b, double a) {
  std_msgs::msg::ColorRGBA c;
  c.r(static_cast<float>(r));
  c.g(static_cast<float>(g));
  c.b(static_cast<float>(b));
  c.a(static_cast<float>(a));
  return c;
}

// An object in the colour its name says ("blue_cube"), else grey; a frame of an object paler.
std_msgs::msg::ColorRGBA colour_of(const ObjectState& o) {
  struct Named {
    const char* word;
    double r, g, b;
  };
  static constexpr std::array<Named, 5> kNamed = {{{"red", 0.85, 0.15, 0.15},
                                                   {"green", 0.2, 0.7, 0.25},
                                                   {"blue", 0.2, 0.35, 0.9},
                                                   {"orange", 0.95, 0.55, 0.1},
                                                   {"yellow", 0.95, 0.85, 0.2}}};
  const double a = o.parent.empty() ? 0.9 : 0.5;
  for (const Named& n : kNamed)
    if (o.name.find(n.word) != std::string::npos) return rgba(n.r, n.g, n.b, a);
  return rgba(0.6, 0.6, 0.62, a);
}

geometry_msgs::msg::Quaternion quaternion_msg(const Eigen::Quaterniond& q) {
  geometry_msgs::msg::Quaternion m;
  m.x(q.x());
  m.y(q.y());
  m.z(q.z());
  m.w(q.w());
  return m;
}

geometry_msgs::msg::Point point_of(const Vec3& p) {
  geometry_msgs::msg::Point m;
  m.x(p.x());
  m.y(p.y());
  m.z(p.z());
  return m;
}

geometry_msgs::msg::Vector3 vector_of(const Vec3& v) {
  geometry_msgs::msg::Vector3 m;
  m.x(v.x());
  m.y(v.y());
  m.z(v.z());
  return m;
}

// An object's orientation (stored x, y, z, w), normalised.
Eigen::Quaterniond orientation_of(const ObjectState& o) {
  const Eigen::Vector4d& q = o.orientation;
  Eigen::Quaterniond r(q[3], q[0], q[1], q[2]);
  if (r.squaredNorm() == 0.0) return Eigen::Quaterniond::Identity();
  return r.normalized();
}

// A marker of the world frame at t with the pose's orientation the identity.
Marker marker(double t, const std::string& ns, int id, int type) {
  Marker m;
  m.header(header_of(t, kWorldFrame));
  m.ns(ns);
  m.id(id);
  m.type(type);
  m.action(kind::ADD);
  m.pose().orientation().w(1.0);
  return m;
}

// An object's solid in its own frame: its type, centre and extent.
struct Solid {
  int type = kind::CUBE;
  Vec3 centre = Vec3::Zero();
  Vec3 scale = Vec3::Zero();
};

// A round object's cylinder (as high as its box), else its box, else a cube of its size.
Solid solid_of(const ObjectState& o) {
  const ObjectGeometry& g = o.geometry;
  if (g.outer_radius > 0.0) {
    const double d = 2.0 * g.outer_radius;
    if (g.box.described())
      return {kind::CYLINDER, Vec3(0.0, 0.0, g.box.centre.z()),
              Vec3(d, d, 2.0 * g.box.half_extents.z())};
    return {kind::CYLINDER, Vec3::Zero(), Vec3(d, d, kFlat)};
  }
  if (g.box.described()) return {kind::CUBE, g.box.centre, 2.0 * g.box.half_extents};
  const double s = o.size > 0.0 ? o.size : kPoint;
  return {kind::CUBE, Vec3::Zero(), Vec3(s, s, s)};
}

// The solid and the label of object `o`, the `id`th.
std::array<Marker, 2> object_pair(double t, const ObjectState& o, int id) {
  const Solid s = solid_of(o);
  const Eigen::Quaterniond q = orientation_of(o);
  const Vec3 centre = o.position + q * s.centre;
  Marker solid = marker(t, "objects", id, s.type);
  solid.pose().position(point_of(centre));
  solid.pose().orientation(quaternion_msg(q));
  solid.scale(vector_of(s.scale));
  solid.color(colour_of(o));
  solid.text(o.name);
  Marker label = marker(t, "labels", id, kind::TEXT_VIEW_FACING);
  label.pose().position(point_of(centre + Vec3(0.0, 0.0, s.scale.z() / 2.0 + kLabelGap)));
  label.scale().z(kTextHeight);
  label.color(rgba(1.0, 1.0, 1.0, 1.0));
  label.text(o.name);
  return {solid, label};
}

// An arm's colour: the right arm's apart from the others.
std_msgs::msg::ColorRGBA arm_colour(const std::string& arm, double a) {
  return arm == "right" ? rgba(0.9, 0.3, 0.8, a) : rgba(0.2, 0.8, 0.9, a);
}

}  // namespace

geometry_msgs::msg::Transform to_transform(const Eigen::Isometry3d& t) {
  geometry_msgs::msg::Transform m;
  m.translation(vector_of(t.translation()));
  m.rotation(quaternion_msg(Eigen::Quaterniond(t.rotation())));
  return m;
}

Eigen::Isometry3d from_transform(const geometry_msgs::msg::Transform& t) {
  const auto& q = t.rotation();
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.linear() = Eigen::Quaterniond(q.w(), q.x(), q.y(), q.z()).normalized().toRotationMatrix();
  out.translation() = Vec3(t.translation().x(), t.translation().y(), t.translation().z());
  return out;
}

tf2_msgs::msg::TFMessage object_frames(double t, const std::vector<ObjectState>& objects,
                                       const std::string& prefix) {
  tf2_msgs::msg::TFMessage out;
  const std_msgs::msg::Header h = header_of(t, kWorldFrame);
  for (const ObjectState& o : objects) {
    geometry_msgs::msg::TransformStamped f;
    f.header(h);
    f.child_frame_id(prefix + o.name);
    f.transform().translation(vector_of(o.position));
    f.transform().rotation(quaternion_msg(orientation_of(o)));
    out.transforms().push_back(std::move(f));
  }
  return out;
}

std::string arm_label(const std::string& arm) { return arm.empty() ? "arm" : arm; }

std::vector<Marker> object_markers(double t, const std::vector<ObjectState>& objects) {
  std::vector<Marker> out;
  for (std::size_t i = 0; i < objects.size(); ++i)
    for (Marker& m : object_pair(t, objects[i], static_cast<int>(i))) out.push_back(std::move(m));
  return out;
}

std::vector<Marker> plan_markers(double t, const std::vector<mpc::ArmPlan>& plan) {
  std::vector<Marker> out;
  for (const mpc::ArmPlan& a : plan) {
    Marker m = marker(t, "plan/" + arm_label(a.arm), 0, kind::LINE_STRIP);
    m.scale().x(kLineWidth);
    m.color(arm_colour(a.arm, 1.0));
    for (const Vec3& p : a.positions) m.points().push_back(point_of(p));
    out.push_back(std::move(m));
  }
  return out;
}

std::vector<Marker> gripper_markers(double t, const std::vector<ArmState>& arms,
                                    const std::vector<Eigen::Vector3d>& points) {
  std::vector<Marker> out;
  for (const ArmState& a : arms) {
    const Eigen::AngleAxisd yaw(a.psi, Vec3::UnitZ());  // the MPC turns the points by psi
    for (std::size_t i = 0; i < points.size(); ++i) {
      Marker m = marker(t, "gripper/" + arm_label(a.name), static_cast<int>(i), kind::SPHERE);
      m.pose().position(point_of(a.position + yaw * points[i]));
      m.scale(vector_of(Vec3::Constant(kGripperPoint)));
      m.color(arm_colour(a.name, 0.9));
      out.push_back(std::move(m));
    }
  }
  return out;
}

std::vector<Marker> keep_out_markers(double t, const std::vector<dialect::KeepOutSphere>& spheres) {
  std::vector<Marker> out;
  for (std::size_t i = 0; i < spheres.size(); ++i) {
    const dialect::KeepOutSphere& s = spheres[i];
    Marker m = marker(t, "keep_out", static_cast<int>(i), kind::SPHERE);
    m.pose().position(point_of(s.centre));
    m.scale(vector_of(Vec3::Constant(2.0 * s.radius)));
    m.color(rgba(0.95, 0.2, 0.15, 0.25));
    m.text(s.field + (s.arm.empty() ? "" : " (" + s.arm + ")"));
    out.push_back(std::move(m));
  }
  return out;
}

visualization_msgs::msg::MarkerArray MarkerUpdates::next(std::vector<Marker> markers) {
  std::set<std::pair<std::string, int>> now;
  for (const Marker& m : markers) now.emplace(m.ns(), m.id());
  visualization_msgs::msg::MarkerArray out;
  const double t = markers.empty() ? 0.0 : from_time(markers.front().header().stamp());
  for (const auto& [ns, id] : shown_)
    if (!now.count({ns, id})) {
      Marker gone = marker(t, ns, id, kind::CUBE);
      gone.action(kind::DELETE);
      markers.push_back(std::move(gone));
    }
  shown_ = std::move(now);
  out.markers(std::move(markers));
  return out;
}

}  // namespace narrate::nodes
