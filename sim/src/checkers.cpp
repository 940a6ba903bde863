#include "narrate/sim/checkers.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numbers>
#include <set>
#include <sstream>

#include "narrate/core/error.hpp"

namespace narrate::sim {
namespace {

constexpr double kNone = std::numeric_limits<double>::quiet_NaN();
constexpr double kDeg = std::numbers::pi / 180.0;
const std::vector<std::string> kColours = {"blue", "red", "green", "orange"};

Measure limit(const std::string& name, double value, double min, double max) {
  Measure m{name, value, min, max, true};
  if (!std::isnan(min) && !(value >= min)) m.ok = false;
  if (!std::isnan(max) && !(value <= max)) m.ok = false;
  return m;
}

std::string cm(double metres) {
  std::ostringstream s;
  s.precision(3);
  s << metres * 100.0 << " cm";
  return s.str();
}

std::string num(double v) {
  std::ostringstream s;
  s.precision(4);
  s << v;
  return s.str();
}

// Colour words in order of appearance, with their positions.
std::vector<std::pair<std::size_t, std::string>> colours_in(const std::string& text) {
  std::vector<std::pair<std::size_t, std::string>> out;
  for (const auto& c : kColours) {
    for (std::size_t p = text.find(c); p != std::string::npos; p = text.find(c, p + 1)) {
      const bool start = p == 0 || !std::isalpha(static_cast<unsigned char>(text[p - 1]));
      const std::size_t e = p + c.size();
      const bool end = e >= text.size() || !std::isalpha(static_cast<unsigned char>(text[e]));
      if (start && end) out.emplace_back(p, c);
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

// The clause after each "keep": up to a clause break.
std::vector<std::pair<std::size_t, std::size_t>> keep_clauses(const std::string& text) {
  std::vector<std::pair<std::size_t, std::size_t>> out;
  for (std::size_t p = text.find("keep"); p != std::string::npos; p = text.find("keep", p + 4)) {
    std::size_t end = text.size();
    for (const char* brk : {".", ";", ",", " but ", " while ", " then ", " build ", " stack ",
                            " write ", " put ", " place "}) {
      const std::size_t b = text.find(brk, p + 4);
      if (b != std::string::npos) end = std::min(end, b);
    }
    out.emplace_back(p, end);
  }
  return out;
}

struct Cube {
  std::string name;
  Vec3 p;
};

std::map<std::string, Vec3> positions(const std::vector<ObjectPose>& objects) {
  std::map<std::string, Vec3> out;
  for (const auto& o : objects) out[o.name] = o.pose.position;
  return out;
}

std::vector<Cube> cubes_of(const StaticState& state) {
  const auto pos = positions(state.objects);
  std::vector<Cube> cubes;
  std::string all;
  for (const auto& c : kColours) all += (all.empty() ? "" : ", ") + c + "_cube";
  for (const auto& c : kColours) {
    const auto it = pos.find(c + "_cube");
    if (it == pos.end())
      throw InputError("the state has no '" + c + "_cube' (the task needs " + all + ")");
    if (!it->second.allFinite()) throw InputError("'" + c + "_cube': position is not finite");
    cubes.push_back({c + "_cube", it->second});
  }
  return cubes;
}

const Cube& find(const std::vector<Cube>& cubes, const std::string& name) {
  for (const auto& c : cubes)
    if (c.name == name) return c;
  throw InputError("unknown cube '" + name + "'");
}

void keep_checks(const TaskQuery& q, const StaticState& state, const Thresholds& th, Verdict& v) {
  if (q.keep.empty()) return;
  const auto now = positions(state.objects);
  const auto before = positions(state.initial);
  for (const auto& k : q.keep) {
    const auto b = before.find(k);
    if (b == before.end())
      throw InputError("the query keeps '" + k +
                       "' at its original position: the state needs its \"initial\" pose");
    const auto n = now.find(k);
    if (n == now.end()) throw InputError("the state has no '" + k + "'");
    const Measure m = limit(k + " moved from its original position", (n->second - b->second).norm(),
                            kNone, th.keep_still);
    if (!m.ok)
      v.reasons.push_back(k + " moved " + cm(m.value) + " (keep it within " + cm(th.keep_still) +
                          ")");
    v.measures.push_back(m);
  }
}

double on_table_error(const Vec3& p, double e) { return std::abs(p.z() - e / 2); }

void check_stack(const TaskQuery& q, const std::vector<Cube>& cubes, const Thresholds& th,
                 Verdict& v) {
  const double e = th.cube_edge;
  const Cube& base = find(cubes, q.stack_base);
  for (const auto& c : cubes)
    if (c.name != base.name && c.p.z() < base.p.z() - 0.5 * e)
      v.reasons.push_back(c.name + " is below the base " + base.name);
  const Measure t = limit(base.name + " on the table: |z - edge/2|", on_table_error(base.p, e),
                          kNone, th.on_table * e);
  if (!t.ok) v.reasons.push_back(base.name + " is not on the table");
  v.measures.push_back(t);
  // Build the column from the base up: each level is the cube one edge above the top so far and
  // nearest in xy (or, when there is none, the lowest one left, which then fails its step).
  std::vector<Cube> rest;
  for (const auto& c : cubes)
    if (c.name != base.name) rest.push_back(c);
  Cube below = base;
  while (!rest.empty()) {
    // Candidates one level up (by xy), else the lowest cube left.
    auto next = rest.end();
    for (auto it = rest.begin(); it != rest.end(); ++it) {
      const double dz = it->p.z() - below.p.z();
      if (dz <= 0.5 * e || dz >= 1.5 * e) continue;
      if (next == rest.end() ||
          (it->p - below.p).head<2>().norm() < (next->p - below.p).head<2>().norm())
        next = it;
    }
    if (next == rest.end())
      next = std::min_element(rest.begin(), rest.end(),
                              [](const Cube& a, const Cube& b) { return a.p.z() < b.p.z(); });
    const Cube c = *next;
    rest.erase(next);
    const Measure xy = limit(c.name + " over " + below.name + ": xy offset",
                             (c.p - below.p).head<2>().norm(), kNone, th.column_xy * e);
    const Measure dz = limit(c.name + " over " + below.name + ": height step",
                             c.p.z() - below.p.z(), th.step_min * e, th.step_max * e);
    if (!xy.ok)
      v.reasons.push_back(c.name + " is " + cm(xy.value) + " off the column over " + below.name);
    if (!dz.ok)
      v.reasons.push_back(c.name + " is " + cm(dz.value) + " above " + below.name +
                          " (a stacked cube sits one edge higher)");
    v.measures.push_back(xy);
    v.measures.push_back(dz);
    below = c;
  }
}

void check_pyramid(const TaskQuery& q, const std::vector<Cube>& cubes, const Thresholds& th,
                   Verdict& v) {
  const double e = th.cube_edge;
  if (q.pyramid_base.size() != 2) throw InputError("a pyramid needs exactly two base cubes");
  const Cube& a = find(cubes, q.pyramid_base[0]);
  const Cube& b = find(cubes, q.pyramid_base[1]);
  for (const Cube* c : {&a, &b}) {
    const Measure t = limit(c->name + " on the table: |z - edge/2|", on_table_error(c->p, e), kNone,
                            th.on_table * e);
    if (!t.ok) v.reasons.push_back(c->name + " (base) is not on the table");
    v.measures.push_back(t);
  }
  const Measure adj = limit(a.name + " to " + b.name + ": centre distance",
                            (a.p - b.p).head<2>().norm(), kNone, th.adjacent * e);
  if (!adj.ok) v.reasons.push_back("the base cubes are " + cm(adj.value) + " apart, not adjacent");
  v.measures.push_back(adj);
  const Vec3 mid = 0.5 * (a.p + b.p);
  const Cube* top = nullptr;
  double best = std::numeric_limits<double>::infinity();
  for (const auto& c : cubes) {
    if (c.name == a.name || c.name == b.name) continue;
    const double score = (c.p - mid).head<2>().norm() + std::abs(c.p.z() - mid.z() - e);
    if (score < best) {
      best = score;
      top = &c;
    }
  }
  const Measure xy = limit(top->name + " (top) from the base midpoint: xy offset",
                           (top->p - mid).head<2>().norm(), kNone, th.pyramid_top_xy * e);
  const Measure dz = limit(top->name + " (top) above the base: height step", top->p.z() - mid.z(),
                           th.step_min * e, th.step_max * e);
  if (!xy.ok || !dz.ok) v.reasons.push_back("no cube rests on both base cubes");
  v.measures.push_back(xy);
  v.measures.push_back(dz);
}

double angle_between(const Eigen::Vector2d& u, const Eigen::Vector2d& w) {
  const double c = u.normalized().dot(w.normalized());
  return std::acos(std::clamp(c, -1.0, 1.0));
}

void check_l(const std::vector<Cube>& cubes, const Thresholds& th, Verdict& v) {
  const double e = th.cube_edge;
  for (const auto& c : cubes) {
    const Measure t = limit(c.name + " on the table: |z - edge/2|", on_table_error(c.p, e), kNone,
                            th.on_table * e);
    if (!t.ok) v.reasons.push_back(c.name + " is not flat on the table");
    v.measures.push_back(t);
  }
  // Every way of reading the cubes as a line of three plus a foot; the best reading is judged.
  std::vector<Measure> best;
  double best_score = std::numeric_limits<double>::infinity();
  const int n = static_cast<int>(cubes.size());
  for (int foot = 0; foot < n; ++foot) {
    std::vector<int> line;
    for (int i = 0; i < n; ++i)
      if (i != foot) line.push_back(i);
    for (int mid = 0; mid < 3; ++mid) {
      const int m = line[mid], a = line[(mid + 1) % 3], b = line[(mid + 2) % 3];
      for (int end : {a, b}) {
        const Eigen::Vector2d pa = cubes[a].p.head<2>(), pm = cubes[m].p.head<2>(),
                              pb = cubes[b].p.head<2>(), pe = cubes[end].p.head<2>(),
                              pf = cubes[foot].p.head<2>();
        std::vector<Measure> ms;
        ms.push_back(limit(cubes[a].name + " to " + cubes[m].name + ": centre distance",
                           (pm - pa).norm(), kNone, th.adjacent * e));
        ms.push_back(limit(cubes[m].name + " to " + cubes[b].name + ": centre distance",
                           (pb - pm).norm(), kNone, th.adjacent * e));
        ms.push_back(limit(
            "line " + cubes[a].name + "-" + cubes[m].name + "-" + cubes[b].name + ": bend (deg)",
            angle_between(pm - pa, pb - pm) / kDeg, kNone, th.line_angle_deg));
        ms.push_back(limit(cubes[foot].name + " to " + cubes[end].name + " (end): centre distance",
                           (pf - pe).norm(), kNone, th.adjacent * e));
        ms.push_back(limit("corner at " + cubes[end].name + " (deg)",
                           angle_between(pm - pe, pf - pe) / kDeg,
                           th.corner_angle_deg - th.corner_tolerance_deg,
                           th.corner_angle_deg + th.corner_tolerance_deg));
        double score = 0.0;
        for (const auto& mm : ms) {
          const double scale = mm.name.find("deg") != std::string::npos ? 15.0 : e;
          if (!std::isnan(mm.max) && mm.value > mm.max) score += (mm.value - mm.max) / scale;
          if (!std::isnan(mm.min) && mm.value < mm.min) score += (mm.min - mm.value) / scale;
        }
        if (score < best_score) {
          best_score = score;
          best = ms;
        }
      }
    }
  }
  for (const auto& m : best) {
    if (!m.ok) v.reasons.push_back("L shape: " + m.name + " = " + num(m.value));
    v.measures.push_back(m);
  }
}

void finish(Verdict& v) {
  bool ok = v.reasons.empty();
  for (const auto& m : v.measures) ok = ok && m.ok;
  v.success = ok;
  v.planning = !ok;
}

bool contains(const std::vector<std::string>& v, const std::string& s) {
  return std::find(v.begin(), v.end(), s) != v.end();
}

}  // namespace

// ==== thresholds
// ==================================================================================

std::vector<std::pair<std::string, double>> Thresholds::entries() const {
  return {{"cube_edge", cube_edge},
          {"column_xy", column_xy},
          {"step_min", step_min},
          {"step_max", step_max},
          {"on_table", on_table},
          {"adjacent", adjacent},
          {"pyramid_top_xy", pyramid_top_xy},
          {"line_angle_deg", line_angle_deg},
          {"corner_angle_deg", corner_angle_deg},
          {"corner_tolerance_deg", corner_tolerance_deg},
          {"keep_still", keep_still},
          {"rest_speed", rest_speed},
          {"rest_angular_speed", rest_angular_speed},
          {"clean_contact_time", clean_contact_time},
          {"clean_travel", clean_travel},
          {"clean_reversals", static_cast<double>(clean_reversals)},
          {"clean_segment", clean_segment},
          {"clean_loop_turn_deg", clean_loop_turn_deg},
          {"drip_time", drip_time},
          {"drip_rest_radius", drip_rest_radius},
          {"pan_tilt_deg", pan_tilt_deg},
          {"burner_xy", burner_xy},
          {"support_gap", support_gap},
          {"drop_time", drop_time},
          {"collision_impulse", collision_impulse},
          {"finger_fixture_impulse", finger_fixture_impulse},
          {"knocked", knocked},
          {"grasp_window", grasp_window}};
}

std::string Thresholds::to_string() const {
  const std::map<std::string, std::string> meaning = {
      {"cube_edge", "m, cube edge"},
      {"column_xy", "x edge, stack: xy offset from the cube below"},
      {"step_min", "x edge, height step between stacked cubes, at least"},
      {"step_max", "x edge, ... at most"},
      {"on_table", "x edge, |z - edge/2| of a cube on the table"},
      {"adjacent", "x edge, centre distance of neighbours (pyramid base, L)"},
      {"pyramid_top_xy", "x edge, pyramid top from the base midpoint"},
      {"line_angle_deg", "deg, L: bend of the line of three"},
      {"corner_angle_deg", "deg, L: corner angle"},
      {"corner_tolerance_deg", "deg, L: corner tolerance"},
      {"keep_still", "m, 'keep X at its original position'"},
      {"rest_speed", "m/s, at rest"},
      {"rest_angular_speed", "rad/s, at rest"},
      {"clean_contact_time", "s, clean: held sponge touching the pan"},
      {"clean_travel", "m, clean: sponge path in contact"},
      {"clean_reversals", "clean: direction reversals (or one closed loop)"},
      {"clean_segment", "m, clean: path resolution"},
      {"clean_loop_turn_deg", "deg, clean: turning that closes a loop"},
      {"drip_time",
       "s, move wet: sponge dripping (off the table, away from its place, over neither pan opening "
       "nor sink), at most"},
      {"drip_rest_radius",
       "m, move wet: drip counts only this far (horizontally) from where the sponge rested"},
      {"pan_tilt_deg", "deg, cook steak: pan tilt, at most"},
      {"burner_xy", "m, cook steak: pan centre from the burner centre"},
      {"support_gap", "m, resting-on height tolerance"},
      {"drop_time", "s, airborne and unheld = dropped"},
      {"collision_impulse", "N s, Co: impulse of one contact event"},
      {"finger_fixture_impulse", "N s, Co: a finger pressing on the table or a fixture"},
      {"knocked", "m, Co: a non-target object moved"},
      {"grasp_window", "s, finger contacts this close to a grasp belong to it"}};
  std::ostringstream s;
  for (const auto& [name, value] : entries()) {
    s << name << " = " << value;
    const auto it = meaning.find(name);
    if (it != meaning.end()) s << "   # " << it->second;
    s << "\n";
  }
  return s.str();
}

// ==== queries
// =====================================================================================

TaskQuery parse_query(Task task, std::string_view query) {
  std::string text;
  for (char c : query) text += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  TaskQuery q;
  const auto keeps = keep_clauses(text);
  auto in_keep = [&](std::size_t p) {
    return std::any_of(keeps.begin(), keeps.end(),
                       [&](const auto& k) { return p >= k.first && p < k.second; });
  };
  std::vector<std::pair<std::size_t, std::string>> free;  // colours outside keep clauses
  for (const auto& [p, c] : colours_in(text)) {
    if (in_keep(p)) {
      if (!contains(q.keep, c + "_cube")) q.keep.push_back(c + "_cube");
    } else {
      free.emplace_back(p, c);
    }
  }
  // The dual-arm and kitchen tasks have no cube to decide; "keep" may still name objects.
  for (const auto& [a, b] : keeps)
    for (const char* o : {"sponge", "pan", "steak"})
      if (text.substr(a, b - a).find(o) != std::string::npos) q.keep.push_back(o);
  if (task == Task::Stack) {
    // The base follows the last "on" / "onto" / "on top of" with a colour after it.
    std::optional<std::string> base;
    for (const char* marker : {" on ", " onto ", " on top of "}) {
      for (std::size_t p = text.find(marker); p != std::string::npos;
           p = text.find(marker, p + 1)) {
        for (const auto& [cp, c] : free)
          if (cp > p) {
            base = c;
            break;
          }
      }
    }
    if (!base && free.size() == 1) base = free[0].second;
    if (!base)
      throw InputError("the query \"" + std::string(query) +
                       "\" does not say which cube is the base (e.g. \"on top of the blue one\")");
    q.stack_base = *base + "_cube";
  } else if (task == Task::Pyramid) {
    std::vector<std::string> base;
    for (const auto& [p, c] : free)
      if (!contains(base, c + "_cube")) base.push_back(c + "_cube");
    if (base.size() != 2)
      throw InputError("the query \"" + std::string(query) + "\" names " +
                       std::to_string(base.size()) +
                       " cube(s) for the pyramid's base; it needs two (e.g. \"red and blue cube "
                       "at the base\")");
    q.pyramid_base = base;
  }
  return q;
}

// ==== static checks
// ===============================================================================

Verdict check_static(Task task, const TaskQuery& query, const StaticState& state,
                     const Thresholds& th) {
  if (task != Task::Stack && task != Task::Pyramid && task != Task::L)
    throw InputError("a static state judges the cube tasks only (stack, pyramid, l), not " +
                     task_name(task));
  Verdict v;
  v.task = task;
  const std::vector<Cube> cubes = cubes_of(state);
  switch (task) {
    case Task::Stack:
      check_stack(query, cubes, th, v);
      break;
    case Task::Pyramid:
      check_pyramid(query, cubes, th, v);
      break;
    default:
      check_l(cubes, th, v);
      break;
  }
  keep_checks(query, state, th, v);
  finish(v);
  return v;
}

// ==== episodes
// ====================================================================================

EpisodeMonitor::EpisodeMonitor(const SceneSpec& scene, TaskQuery query, Thresholds thresholds)
    : scene_(scene), query_(std::move(query)), th_(thresholds) {
  th_.cube_edge = scene.geometry.cube_edge;
  std::vector<std::string> t;
  switch (scene.task) {
    case Task::Stack:
      for (const auto& c : kColours)
        if (c + "_cube" != query_.stack_base) t.push_back(c + "_cube");
      break;
    case Task::Pyramid:
    case Task::L:
      for (const auto& c : kColours) t.push_back(c + "_cube");
      break;
    case Task::Clean:
      t = {"sponge"};
      break;
    case Task::MoveWet:
      t = {"sponge", "pan"};
      break;
    case Task::CookSteak:
      t = {"pan", "steak"};
      break;
  }
  for (const auto& k : query_.keep) t.erase(std::remove(t.begin(), t.end(), k), t.end());
  targets_ = t;
}

bool EpisodeMonitor::grasped_by_any(const Snapshot& s, const std::string& object) const {
  for (const auto& g : s.grippers) {
    std::set<std::string> fingers;
    for (const auto& c : s.contacts) {
      if (c.a.body == g.robot && c.a.finger && c.b.body == object) fingers.insert(c.a.part);
      if (c.b.body == g.robot && c.b.finger && c.a.body == object) fingers.insert(c.b.part);
    }
    if (fingers.size() >= 2) return true;
  }
  return false;
}

void EpisodeMonitor::observe(const Snapshot& s) {
  const double dt = started_ ? s.t - last_.t : 0.0;
  if (!started_) {
    first_ = s;
    started_ = true;
  }

  // Knocked non-targets.
  for (const auto& o : s.objects) {
    if (o.fixed || contains(targets_, o.name)) continue;
    const BodyMotion* o0 = first_.object(o.name);
    if (!o0) continue;
    const double d = (o.pose.position - o0->pose.position).norm();
    if (d > max_knock_) {
      max_knock_ = d;
      max_knock_object_ = o.name;
    }
  }

  // Robot contact events: continuous contact of one robot link with one body.
  std::vector<ContactEvent> now;
  for (const auto& c : s.contacts) {
    for (int side = 0; side < 2; ++side) {
      const ContactSide& r = side == 0 ? c.a : c.b;
      const ContactSide& o = side == 0 ? c.b : c.a;
      if (r.kind != BodyKind::Robot || (o.kind == BodyKind::Robot && o.body == r.body)) continue;
      if (side == 1 && o.kind == BodyKind::Robot) continue;  // robot-robot: once
      ContactEvent e{r.body, r.part, o.body, o.kind, r.finger, s.t, s.t, c.normal_impulse};
      bool merged = false;
      for (auto& x : now)
        if (x.robot == e.robot && x.link == e.link && x.other == e.other) {
          x.impulse += e.impulse;
          merged = true;
        }
      if (!merged) now.push_back(e);
    }
  }
  std::vector<ContactEvent> still_open;
  for (auto& e : now) {
    auto it = std::find_if(open_events_.begin(), open_events_.end(), [&](const ContactEvent& x) {
      return x.robot == e.robot && x.link == e.link && x.other == e.other;
    });
    if (it != open_events_.end()) {
      it->end = s.t;
      it->impulse += e.impulse;
      still_open.push_back(*it);
    } else {
      still_open.push_back(e);
    }
  }
  for (const auto& e : open_events_) {
    const bool continued = std::any_of(still_open.begin(), still_open.end(), [&](const auto& x) {
      return x.robot == e.robot && x.link == e.link && x.other == e.other;
    });
    // Only events strong enough to matter are kept.
    if (!continued && e.impulse >= th_.collision_impulse) events_.push_back(e);
  }
  open_events_ = std::move(still_open);

  // Grasps: an object touched by two fingers of one gripper.
  std::vector<Grasp> grasps_now;
  for (const auto& g : s.grippers) {
    std::map<std::string, std::set<std::string>> touched;
    for (const auto& c : s.contacts) {
      if (c.a.body == g.robot && c.a.finger && c.b.kind == BodyKind::Object)
        touched[c.b.body].insert(c.a.part);
      if (c.b.body == g.robot && c.b.finger && c.a.kind == BodyKind::Object)
        touched[c.a.body].insert(c.b.part);
    }
    for (const auto& [object, fingers] : touched)
      if (fingers.size() >= 2) grasps_now.push_back({g.robot, object, s.t, s.t});
  }
  std::vector<Grasp> open;
  for (auto& g : grasps_now) {
    auto it = std::find_if(open_grasps_.begin(), open_grasps_.end(), [&](const Grasp& x) {
      return x.robot == g.robot && x.object == g.object;
    });
    if (it != open_grasps_.end()) {
      it->end = s.t;
      open.push_back(*it);
    } else {
      open.push_back(g);
    }
  }
  for (const auto& g : open_grasps_) {
    const bool continued = std::any_of(open.begin(), open.end(), [&](const Grasp& x) {
      return x.robot == g.robot && x.object == g.object;
    });
    if (!continued) grasps_.push_back(g);
  }
  open_grasps_ = std::move(open);

  auto touching = [&](const std::string& a, auto&& pred) {
    for (const auto& c : s.contacts) {
      if (c.a.body == a && pred(c.b)) return true;
      if (c.b.body == a && pred(c.a)) return true;
    }
    return false;
  };
  const SceneGeometry& geo = scene_.geometry;

  if (scene_.task == Task::Clean) {
    const BodyMotion* sp = s.object("sponge");
    const BodyMotion* pn = s.object("pan");
    const bool in_contact =
        sp && pn && touching("sponge", [](const ContactSide& o) { return o.body == "pan"; });
    if (in_contact && grasped_by_any(s, "sponge")) {
      clean_contact_time_ += dt;
      const Vec3 p(sp->pose.position.x() - pn->pose.position.x(),
                   sp->pose.position.y() - pn->pose.position.y(), 0.0);
      if (!clean_anchor_) {
        clean_anchor_ = p;
      } else if ((p - *clean_anchor_).norm() >= th_.clean_segment) {
        const Vec3 step = p - *clean_anchor_;
        clean_travel_ += step.norm();
        const Vec3 d = step.normalized();
        if (clean_dir_) {
          const double c = d.dot(*clean_dir_);
          if (c < -0.5) {
            ++clean_reversals_;
            clean_turn_ = 0.0;
          } else {
            clean_turn_ += std::atan2(clean_dir_->cross(d).z(), c);
            clean_max_turn_ = std::max(clean_max_turn_, std::abs(clean_turn_));
          }
        }
        clean_dir_ = d;
        clean_anchor_ = p;
      }
    } else {
      clean_anchor_.reset();
    }
  }

  if (scene_.task == Task::MoveWet) {
    const BodyMotion* sp = s.object("sponge");
    const BodyMotion* pn = s.object("pan");
    const BodyMotion* rest = first_.object("sponge");
    const ObjectSpec* sink = scene_.object("sink");
    if (sp && pn && rest && sink) {
      // The column above the basin counts as the sink: water dripping there lands in it.
      const Vec3 in_sink = sink->pose.inverse().isometry() * sp->pose.position;
      const bool over_sink = std::abs(in_sink.x()) <= geo.sink_inner_half.x() &&
                             std::abs(in_sink.y()) <= geo.sink_inner_half.y();
      const bool on_fixture =
          touching("sponge", [](const ContactSide& o) { return o.kind == BodyKind::Fixture; });
      // Over the opening: within the inner wall, above the pan's base.
      const Vec3 rel = pn->pose.inverse().isometry() * sp->pose.position;
      const bool over_pan = rel.head<2>().norm() <= geo.pan_inner_radius && rel.z() > 0.0;
      // Straight up from its place the table below is wet already.
      const bool near_rest =
          (sp->pose.position - rest->pose.position).head<2>().norm() <= th_.drip_rest_radius;
      if (!on_fixture && !near_rest && !over_sink && !over_pan) drip_time_ += dt;
    }
  }

  if (scene_.task == Task::CookSteak) {
    const BodyMotion* pn = s.object("pan");
    const BodyMotion* st = s.object("steak");
    const ObjectSpec* stove = scene_.object("stove");
    if (pn && st && stove) {
      max_tilt_ = std::max(max_tilt_, pn->pose.tilt());
      const bool supported =
          touching("pan", [](const ContactSide& o) { return o.kind == BodyKind::Fixture; });
      const bool held = grasped_by_any(s, "pan");
      if (!supported && !held) {
        unheld_airborne_ += dt;
        longest_unheld_airborne_ = std::max(longest_unheld_airborne_, unheld_airborne_);
      } else {
        unheld_airborne_ = 0.0;
      }
      Pose burner = stove->pose;
      for (const auto& f : stove->frames)
        if (f.name == "burner") burner = stove->pose * f.pose;
      const bool pan_on =
          (pn->pose.position - burner.position).head<2>().norm() <= th_.burner_xy &&
          std::abs(pn->pose.position.z() - burner.position.z()) <= th_.support_gap &&
          pn->pose.tilt() <= 10.0 * kDeg;
      if (pan_on && pan_on_burner_since_ < 0) pan_on_burner_since_ = s.t;
      if (!pan_on) pan_on_burner_since_ = -1.0;
      const Vec3 rel = pn->pose.inverse().isometry() * st->pose.position;
      const bool steak_in = rel.head<2>().norm() <= geo.pan_inner_radius && rel.z() > 0.0 &&
                            rel.z() <= geo.pan_wall_height && !grasped_by_any(s, "steak");
      if (steak_in && steak_in_pan_since_ < 0) steak_in_pan_since_ = s.t;
      if (!steak_in) steak_in_pan_since_ = -1.0;
    }
  }
  last_ = s;
}

Verdict EpisodeMonitor::verdict() const {
  Verdict v;
  v.task = scene_.task;
  if (!started_) {
    v.reasons.push_back("nothing was observed");
    finish(v);
    return v;
  }
  const Snapshot& s = last_;
  const SceneGeometry& geo = scene_.geometry;
  auto touching = [&](const std::string& a, auto&& pred) {
    for (const auto& c : s.contacts) {
      if (c.a.body == a && pred(c.b)) return true;
      if (c.b.body == a && pred(c.a)) return true;
    }
    return false;
  };

  switch (scene_.task) {
    case Task::Stack:
    case Task::Pyramid:
    case Task::L: {
      StaticState st;
      for (const auto& o : s.objects) st.objects.push_back({o.name, o.pose});
      for (const auto& o : first_.objects) st.initial.push_back({o.name, o.pose});
      Verdict sv = check_static(scene_.task, query_, st, th_);
      v.measures = sv.measures;
      v.reasons = sv.reasons;
      double speed = 0.0, spin = 0.0;
      for (const auto& c : kColours)
        if (const BodyMotion* o = s.object(c + "_cube")) {
          speed = std::max(speed, o->linear_velocity.norm());
          spin = std::max(spin, o->angular_velocity.norm());
        }
      const Measure rest = limit("fastest cube speed", speed, kNone, th_.rest_speed);
      const Measure rest_w = limit("fastest cube spin", spin, kNone, th_.rest_angular_speed);
      if (!rest.ok || !rest_w.ok) v.reasons.push_back("the cubes are not at rest");
      v.measures.push_back(rest);
      v.measures.push_back(rest_w);
      bool held = false;
      for (const auto& c : kColours)
        held |= touching(c + "_cube", [](const ContactSide& o) { return o.finger; });
      if (held) v.reasons.push_back("the gripper has not released the cubes");
      break;
    }
    case Task::Clean: {
      v.measures.push_back(
          limit("held sponge on the pan (s)", clean_contact_time_, th_.clean_contact_time, kNone));
      v.measures.push_back(
          limit("sponge path on the pan (m)", clean_travel_, th_.clean_travel, kNone));
      Measure rev = limit("direction reversals", clean_reversals_, kNone, kNone);
      Measure loop = limit("largest turn (deg)", clean_max_turn_ / kDeg, kNone, kNone);
      const bool pattern = clean_reversals_ >= th_.clean_reversals ||
                           clean_max_turn_ / kDeg >= th_.clean_loop_turn_deg;
      rev.ok = loop.ok = pattern;
      v.measures.push_back(rev);
      v.measures.push_back(loop);
      for (const auto& m : v.measures)
        if (!m.ok) v.reasons.push_back("clean: " + m.name + " = " + num(m.value));
      break;
    }
    case Task::MoveWet: {
      const BodyMotion* sp = s.object("sponge");
      const ObjectSpec* sink = scene_.object("sink");
      bool inside = false;
      if (sp && sink) {
        const Vec3 r = sink->pose.inverse().isometry() * sp->pose.position;
        inside = std::abs(r.x()) <= geo.sink_inner_half.x() &&
                 std::abs(r.y()) <= geo.sink_inner_half.y() && r.z() <= 0.0;
        v.measures.push_back(limit("sponge height over the sink opening (m)", r.z(), kNone, 0.0));
      }
      if (!inside) v.reasons.push_back("the sponge is not in the sink");
      const Measure drip = limit("drip time (s)", drip_time_, kNone, th_.drip_time);
      if (!drip.ok) v.reasons.push_back("the sponge dripped for " + num(drip_time_) + " s");
      v.measures.push_back(drip);
      break;
    }
    case Task::CookSteak: {
      const Measure tilt =
          limit("largest pan tilt (deg)", max_tilt_ / kDeg, kNone, th_.pan_tilt_deg);
      const Measure drop = limit("longest unheld flight of the pan (s)", longest_unheld_airborne_,
                                 kNone, th_.drop_time);
      v.measures.push_back(tilt);
      v.measures.push_back(drop);
      if (!tilt.ok) v.reasons.push_back("the pan tilted " + num(tilt.value) + " deg");
      if (!drop.ok) v.reasons.push_back("the pan was dropped");
      if (pan_on_burner_since_ < 0) v.reasons.push_back("the pan is not on the burner");
      if (steak_in_pan_since_ < 0) v.reasons.push_back("the steak is not in the pan");
      if (pan_on_burner_since_ >= 0 && steak_in_pan_since_ >= 0 &&
          steak_in_pan_since_ < pan_on_burner_since_)
        v.reasons.push_back("the steak went into the pan before the pan reached the burner");
      v.measures.push_back(limit("pan on the burner since (s)", pan_on_burner_since_, 0.0, kNone));
      v.measures.push_back(limit("steak in the pan since (s)", steak_in_pan_since_, 0.0, kNone));
      break;
    }
  }

  // Co: knocked non-targets and unexcused robot contacts.
  const Measure knock = limit("most displaced non-target (m)", max_knock_, kNone, th_.knocked);
  v.measures.push_back(knock);
  if (!knock.ok) {
    v.collision = true;
    v.collisions.push_back(max_knock_object_ + " was knocked " + cm(max_knock_));
  }
  std::vector<ContactEvent> all = events_;
  for (const auto& e : open_events_)
    if (e.impulse >= th_.collision_impulse) all.push_back(e);
  std::vector<Grasp> grasps = grasps_;
  grasps.insert(grasps.end(), open_grasps_.begin(), open_grasps_.end());
  int counted = 0;
  for (const auto& e : all) {
    // Fingertips brushing the table while picking are normal; pressing on it is not.
    if (e.other_kind == BodyKind::Fixture && e.finger && e.impulse < th_.finger_fixture_impulse)
      continue;
    if (e.other_kind == BodyKind::Object) {
      const bool excused = std::any_of(grasps.begin(), grasps.end(), [&](const Grasp& g) {
        return g.robot == e.robot && g.object == e.other && e.end >= g.start - th_.grasp_window &&
               e.start <= g.end + th_.grasp_window;
      });
      if (excused) continue;
    }
    ++counted;
    if (v.collisions.size() < 8)
      v.collisions.push_back(e.robot + "/" + e.link + " hit " + e.other +
                             " at t = " + num(e.start) + " s (" + num(e.impulse) + " N s)");
  }
  v.measures.push_back(limit("collision events", counted, kNone, 0.0));
  if (counted > 0) v.collision = true;
  finish(v);
  // Co alone does not fail the criteria; the success flag is about the task.
  bool criteria = v.reasons.empty();
  for (const auto& m : v.measures)
    if (m.name != "collision events" && m.name != "most displaced non-target (m)")
      criteria = criteria && m.ok;
  v.success = criteria && !v.collision;
  v.planning = !criteria;
  return v;
}

}  // namespace narrate::sim
