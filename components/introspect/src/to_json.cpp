#include "to_json.hpp"

#include <algorithm>
#include <cstring>

namespace narrate::introspect {
namespace {

using nlohmann::json;

// A Vector3 or a Point.
template <class V>
json vec3(const V& v) {
  return json::array({v.x(), v.y(), v.z()});
}
json quat(const geometry_msgs::msg::Quaternion& q) {
  return json::array({q.x(), q.y(), q.z(), q.w()});
}
double stamp(const std_msgs::msg::Header& h) {
  return h.stamp().sec() + h.stamp().nanosec() * 1e-9;
}

template <class Seq>
json list(const Seq& s) {
  return json(std::vector<typename Seq::value_type>(s.begin(), s.end()));
}

// Arm `arm`'s first `n` joints of a joint array (16 per arm, as the IDL lays them out; the rest
// is padding).
template <class Joints>
json row(const Joints& r, std::size_t arm, std::size_t n) {
  constexpr std::size_t kPerArm = 16;
  const auto first = r.begin() + static_cast<long>(kPerArm * arm);
  return json(std::vector<double>(first, first + static_cast<long>(std::min(n, kPerArm))));
}

json box(const narrate_msgs::msg::BoxShape& b) {
  return {{"centre", vec3(b.centre())}, {"half_extents", vec3(b.half_extents())}};
}

json object(const narrate_msgs::msg::ObjectState& o) {
  const narrate_msgs::msg::ObjectGeometry& g = o.geometry();
  return {{"name", o.name()},
          {"position", vec3(o.position())},
          {"orientation", quat(o.orientation())},
          {"size", o.size()},
          {"yaw", o.yaw()},
          {"linear_velocity", vec3(o.linear_velocity())},
          {"parent", o.parent()},
          {"geometry",
           {{"box", box(g.box())},
            {"rim_height", g.rim_height()},
            {"floor_height", g.floor_height()},
            {"inner_radius", g.inner_radius()},
            {"outer_radius", g.outer_radius()},
            {"basin", box(g.basin())}}}};
}

json objects(const std::vector<narrate_msgs::msg::ObjectState>& v) {
  json a = json::array();
  for (const auto& o : v) a.push_back(object(o));
  return a;
}

}  // namespace

json to_json(const std_msgs::msg::String& m) { return {{"data", m.data()}}; }

json to_json(const narrate_msgs::msg::CellDescription& m) {
  json arms = json::array();
  for (const auto& a : m.arms()) {
    json joints = json::array();
    for (const auto& j : a.joints())
      joints.push_back({{"name", j.name()},
                        {"lower", j.lower()},
                        {"upper", j.upper()},
                        {"velocity", j.velocity()},
                        {"effort", j.effort()}});
    arms.push_back(
        {{"name", a.name()},
         {"model", a.model()},
         {"urdf_bytes", a.urdf().size()},
         {"base_link", a.base_link()},
         {"tool_link", a.tool_link()},
         {"base",
          {{"position", vec3(a.base().position())}, {"orientation", quat(a.base().orientation())}}},
         {"joints", joints},
         {"home_positions", list(a.home_positions())},
         {"finger_joints", list(a.finger_joints())},
         {"gripper_max_width", a.gripper_max_width()},
         {"max_grasp_force", a.max_grasp_force()},
         {"finger_speed", a.finger_speed()},
         {"hand",
          {{"centre", vec3(a.hand().centre())}, {"half_extents", vec3(a.hand().half_extents())}}}});
  }
  return {{"source", m.source()},
          {"control_period", m.control_period()},
          {"lockstep", m.lockstep()},
          {"arms", arms}};
}

json to_json(const narrate_msgs::msg::Clock& m) { return {{"tick", m.tick()}, {"t", m.t()}}; }

json to_json(const narrate_msgs::msg::RobotStates& m) {
  json arms = json::array();
  for (std::size_t i = 0; i < std::min<std::size_t>(m.arm_count(), 2); ++i) {
    const std::size_t n = m.joint_count()[i];
    arms.push_back({{"joint_positions", row(m.joint_positions(), i, n)},
                    {"joint_velocities", row(m.joint_velocities(), i, n)},
                    {"gripper_width", m.gripper_width()[i]}});
  }
  return {{"tick", m.tick()}, {"t", m.t()}, {"arms", arms}};
}

json to_json(const narrate_msgs::msg::JointCommands& m) {
  json arms = json::array();
  for (std::size_t i = 0; i < std::min<std::size_t>(m.arm_count(), 2); ++i) {
    json a = {{"torques", row(m.torques(), i, m.joint_count()[i])}};
    if (m.gripper_set()[i])
      a["gripper"] = {{"width", m.gripper_width()[i]}, {"force", m.gripper_force()[i]}};
    arms.push_back(a);
  }
  const auto& f = m.fault();
  const std::string fault(f.data(), strnlen(f.data(), f.size()));
  return {{"tick", m.tick()},
          {"arms", arms},
          {"finished", m.finished()},
          {"tracking_sq", m.tracking_sq()},
          {"tracking_samples", m.tracking_samples()},
          {"tracking_max", m.tracking_max()},
          {"fault", fault}};
}

json to_json(const narrate_msgs::msg::SceneSample& m) {
  return {{"stamp", stamp(m.header())},
          {"tick", m.tick()},
          {"source",
           m.source() == narrate_msgs::msg::SOURCE_GROUND_TRUTH ? "ground_truth" : "estimated"},
          {"objects", objects(m.objects())}};
}

json to_json(const narrate_msgs::msg::Decision& m) {
  json arms = json::array();
  for (const auto& a : m.arms()) {
    json j = {{"arm", a.arm()}, {"hold", a.hold()}, {"reason", a.reason()}};
    if (a.gripper_set())
      j["gripper"] = {{"width", a.gripper_width()}, {"force", a.gripper_force()}};
    arms.push_back(j);
  }
  json observed = json::array();
  for (const auto& o : m.observed())
    observed.push_back({{"arm", o.arm()},
                        {"position", vec3(o.position())},
                        {"psi", o.psi()},
                        {"velocity", vec3(o.velocity())},
                        {"gripper_width", o.gripper_width()}});
  json j = {{"tick", m.tick()},     {"t", m.t()},
            {"solve", m.solve()},   {"formulation_id", m.formulation_id()},
            {"arms", arms},         {"finished", m.finished()},
            {"observed", observed}, {"objects", objects(m.objects())}};
  if (m.formulation_set()) j["new_formulation_id"] = m.new_formulation_id();
  return j;
}

json to_json(const narrate_msgs::msg::Trajectory& m) {
  static const char* kStatus[] = {"optimal", "acceptable", "max_iterations", "infeasible",
                                  "failed"};
  json arms = json::array();
  for (const auto& a : m.arms()) {
    json positions = json::array(), velocities = json::array();
    for (const auto& p : a.positions()) positions.push_back(vec3(p));
    for (const auto& v : a.velocities()) velocities.push_back(vec3(v));
    arms.push_back({{"arm", a.arm()},
                    {"positions", positions},
                    {"yaws", list(a.yaws())},
                    {"velocities", velocities},
                    {"yaw_rates", list(a.yaw_rates())}});
  }
  const auto s = static_cast<std::size_t>(m.status());
  return {{"tick", m.tick()},
          {"formulation_id", m.formulation_id()},
          {"dt", m.dt()},
          {"arms", arms},
          {"objective", m.objective()},
          {"objective_delta", m.objective_delta()},
          {"status", s < 5 ? kStatus[s] : "unknown"},
          {"iterations", m.iterations()},
          {"solve_time_s", m.solve_time_s()},
          {"hold", m.hold()},
          {"stage_objective", m.stage_objective()},
          {"max_violation", m.max_violation()},
          {"message", m.message()}};
}

json to_json(const narrate_msgs::msg::EpisodeStatus& m) {
  json j = {{"source", m.source()},
            {"tick", m.tick()},
            {"t", m.t()},
            {"events", list(m.events())},
            {"steps_done", m.steps_done()},
            {"steps_total", m.steps_total()},
            {"plan_finished", m.plan_finished()},
            {"code_failure", m.code_failure()},
            {"error", m.error()},
            {"fault", m.fault()},
            {"designer", m.designer()},
            {"query", m.query()},
            {"plan", list(m.plan())},
            {"mpc_solves", m.mpc_solves()},
            {"mpc_holds", m.mpc_holds()},
            {"solve_times_ms", list(m.solve_times_ms())},
            {"over", m.over()},
            {"awaits", list(m.awaits())},
            {"writes", list(m.writes())}};
  if (!m.verdict_json().empty()) {
    try {
      j["verdict"] = json::parse(m.verdict_json());
    } catch (const json::exception&) {
      j["verdict"] = m.verdict_json();  // shown as it came
    }
  }
  return j;
}

json to_json(const narrate_msgs::msg::UserMessage& m) {
  return {{"stamp", stamp(m.header())},
          {"to", m.to_task_planner() ? "task_planner" : "optimization_designer"},
          {"text", m.text()}};
}

json to_json(const narrate_msgs::msg::Plan& m) {
  return {{"stamp", stamp(m.header())},
          {"instruction", m.instruction()},
          {"designer", m.designer()},
          {"tasks", list(m.tasks())}};
}

json to_json(const narrate_msgs::msg::Formulation& m) {
  json x0 = json::array();
  for (const auto& v : m.x0()) x0.push_back(vec3(v));
  return {{"stamp", stamp(m.header())},
          {"tick", m.tick()},
          {"formulation_id", m.formulation_id()},
          {"task_text", m.task_text()},
          {"objective", m.objective()},
          {"equality_constraints", list(m.equality_constraints())},
          {"inequality_constraints", list(m.inequality_constraints())},
          {"arms", list(m.arms())},
          {"x0", x0}};
}

// ---- camera and perception topics: the pixels and points are counted, not printed ----------

namespace {
json ros_header(const std_msgs::msg::Header& h) {
  return {{"stamp", h.stamp().sec() + h.stamp().nanosec() * 1e-9}, {"frame_id", h.frame_id()}};
}
}  // namespace

json to_json(const sensor_msgs::msg::Image& m) {
  return {{"header", ros_header(m.header())},
          {"height", m.height()},
          {"width", m.width()},
          {"encoding", m.encoding()},
          {"is_bigendian", m.is_bigendian()},
          {"step", m.step()},
          {"data_bytes", m.data().size()}};
}

json to_json(const sensor_msgs::msg::CameraInfo& m) {
  return {{"header", ros_header(m.header())},
          {"height", m.height()},
          {"width", m.width()},
          {"distortion_model", m.distortion_model()},
          {"d", list(m.d())},
          {"k", list(m.k())},
          {"r", list(m.r())},
          {"p", list(m.p())},
          {"binning_x", m.binning_x()},
          {"binning_y", m.binning_y()}};
}

json to_json(const sensor_msgs::msg::PointCloud2& m) {
  json fields = json::array();
  for (const auto& f : m.fields())
    fields.push_back({{"name", f.name()},
                      {"offset", f.offset()},
                      {"datatype", f.datatype()},
                      {"count", f.count()}});
  return {{"header", ros_header(m.header())},
          {"height", m.height()},
          {"width", m.width()},
          {"fields", fields},
          {"point_step", m.point_step()},
          {"row_step", m.row_step()},
          {"is_dense", m.is_dense()},
          {"data_bytes", m.data().size()}};
}

json to_json(const narrate_msgs::msg::MarkerDetections& m) {
  json markers = json::array();
  for (const auto& d : m.markers())
    markers.push_back({{"camera", d.camera()},
                       {"id", d.id()},
                       {"corners", list(d.corners())},
                       {"mapped", d.mapped()},
                       {"object", d.object_name()},
                       {"position", list(d.position())},
                       {"orientation", list(d.orientation())},
                       {"reprojection_px", d.reprojection_px()}});
  return {{"header", ros_header(m.header())}, {"tick", m.tick()}, {"markers", markers}};
}

json to_json(const sensor_msgs::msg::JointState& m) {
  return {{"header", ros_header(m.header())},
          {"name", list(m.name())},
          {"position", list(m.position())},
          {"velocity", list(m.velocity())},
          {"effort", list(m.effort())}};
}

json to_json(const tf2_msgs::msg::TFMessage& m) {
  json transforms = json::array();
  for (const auto& t : m.transforms())
    transforms.push_back({{"header", ros_header(t.header())},
                          {"child_frame_id", t.child_frame_id()},
                          {"translation", vec3(t.transform().translation())},
                          {"rotation", quat(t.transform().rotation())}});
  return {{"transforms", transforms}};
}

namespace {

json color(const std_msgs::msg::ColorRGBA& c) { return json::array({c.r(), c.g(), c.b(), c.a()}); }

json marker(const visualization_msgs::msg::Marker& m) {
  json points = json::array(), colors = json::array();
  for (const auto& p : m.points()) points.push_back(vec3(p));
  for (const auto& c : m.colors()) colors.push_back(color(c));
  return {
      {"header", ros_header(m.header())},
      {"ns", m.ns()},
      {"id", m.id()},
      {"type", m.type()},
      {"action", m.action()},
      {"pose",
       {{"position", vec3(m.pose().position())}, {"orientation", quat(m.pose().orientation())}}},
      {"scale", vec3(m.scale())},
      {"color", color(m.color())},
      {"lifetime", m.lifetime().sec() + m.lifetime().nanosec() * 1e-9},
      {"frame_locked", m.frame_locked()},
      {"points", points},
      {"colors", colors},
      {"text", m.text()},
      {"mesh_resource", m.mesh_resource()},
      {"texture_bytes", m.texture().data().size()},
      {"mesh_file_bytes", m.mesh_file().data().size()}};
}

}  // namespace

json to_json(const visualization_msgs::msg::MarkerArray& m) {
  json markers = json::array();
  for (const auto& k : m.markers()) markers.push_back(marker(k));
  return {{"markers", markers}};
}

}  // namespace narrate::introspect
