// Stack: every cube of the scene in one column on the query's base, the base on the table.

#include <algorithm>

#include "judges/judges.hpp"
#include "judges/support.hpp"

namespace narrate::sim::judging {
namespace {

class StackJudge : public CubeJudge {
 public:
  StackJudge(std::vector<std::string> cubes, const TaskQuery& query, const Thresholds& th)
      : CubeJudge(std::move(cubes), query, th) {
    require_cube(query_.stack_base, "the stack's base");
  }

  // Every cube but the base is carried.
  std::vector<std::string> targets() const override {
    std::vector<std::string> t;
    for (const auto& c : cubes_)
      if (c != query_.stack_base) t.push_back(c);
    return t;
  }

 private:
  void shape(const std::vector<Cube>& cubes, Verdict& v) const override {
    const double e = th_.cube_edge;
    const Cube& base = find_cube(cubes, query_.stack_base);
    // A cube half an edge below the base's centre cannot be part of a column on it.
    for (const auto& c : cubes)
      if (c.name != base.name && c.p.z() < base.p.z() - 0.5 * e)
        v.reasons.push_back(c.name + " is below the base " + base.name);
    const Measure t = limit(base.name + " on the table: |z - edge/2|", on_table_error(base.p, e),
                            kNone, th_.on_table * e);
    if (!t.ok) v.reasons.push_back(base.name + " is not on the table");
    v.measures.push_back(t);
    column(base, cubes, v);
  }

  // Builds the column from the base up: each level is the cube one edge above the top so far and
  // nearest in xy (or, when there is none, the lowest one left, which then fails its step).
  void column(const Cube& base, const std::vector<Cube>& cubes, Verdict& v) const {
    const double e = th_.cube_edge;
    std::vector<Cube> rest;
    for (const auto& c : cubes)
      if (c.name != base.name) rest.push_back(c);
    Cube below = base;
    while (!rest.empty()) {
      const auto next = next_level(below, rest);
      const Cube c = *next;
      rest.erase(next);
      const Measure xy = limit(c.name + " over " + below.name + ": xy offset",
                               (c.p - below.p).head<2>().norm(), kNone, th_.column_xy * e);
      const Measure dz = limit(c.name + " over " + below.name + ": height step",
                               c.p.z() - below.p.z(), th_.step_min * e, th_.step_max * e);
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

  // The candidate one level up (between half and one and a half edges higher) nearest in xy,
  // else the lowest cube left.
  std::vector<Cube>::iterator next_level(const Cube& below, std::vector<Cube>& rest) const {
    const double e = th_.cube_edge;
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
    return next;
  }
};

}  // namespace

std::unique_ptr<CubeJudge> make_stack_judge(std::vector<std::string> cubes, const TaskQuery& query,
                                            const Thresholds& th) {
  return std::make_unique<StackJudge>(std::move(cubes), query, th);
}

}  // namespace narrate::sim::judging
