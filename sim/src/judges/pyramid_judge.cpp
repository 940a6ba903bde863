// Pyramid: the query's two base cubes on the table side by side, a third cube resting on both.

#include <limits>

#include "judges/judges.hpp"
#include "judges/support.hpp"
#include "narrate/core/error.hpp"

namespace narrate::sim::judging {
namespace {

class PyramidJudge : public CubeJudge {
 public:
  PyramidJudge(std::vector<std::string> cubes, const TaskQuery& query, const Thresholds& th)
      : CubeJudge(std::move(cubes), query, th) {
    if (query_.pyramid_base.size() != 2)
      throw InputError("a pyramid needs exactly two base cubes, the query names " +
                       std::to_string(query_.pyramid_base.size()));
    for (const auto& b : query_.pyramid_base) require_cube(b, "a base of the pyramid");
    if (query_.pyramid_base[0] == query_.pyramid_base[1])
      throw InputError("the pyramid's two base cubes are both " + query_.pyramid_base[0]);
    if (cubes_.size() < 3)
      throw InputError("a pyramid needs three cubes, the scene has " +
                       std::to_string(cubes_.size()));
  }

 private:
  void shape(const std::vector<Cube>& cubes, Verdict& v) const override {
    const double e = th_.cube_edge;
    const Cube& a = find_cube(cubes, query_.pyramid_base[0]);
    const Cube& b = find_cube(cubes, query_.pyramid_base[1]);
    for (const Cube* c : {&a, &b}) {
      const Measure t = limit(c->name + " on the table: |z - edge/2|", on_table_error(c->p, e),
                              kNone, th_.on_table * e);
      if (!t.ok) v.reasons.push_back(c->name + " (base) is not on the table");
      v.measures.push_back(t);
    }
    const Measure adj = limit(a.name + " to " + b.name + ": centre distance",
                              (a.p - b.p).head<2>().norm(), kNone, th_.adjacent * e);
    if (!adj.ok)
      v.reasons.push_back("the base cubes are " + cm(adj.value) + " apart, not adjacent");
    v.measures.push_back(adj);
    const Vec3 mid = 0.5 * (a.p + b.p);
    const Cube& top = top_of(cubes, a, b, mid);
    const Measure xy = limit(top.name + " (top) from the base midpoint: xy offset",
                             (top.p - mid).head<2>().norm(), kNone, th_.pyramid_top_xy * e);
    const Measure dz = limit(top.name + " (top) above the base: height step", top.p.z() - mid.z(),
                             th_.step_min * e, th_.step_max * e);
    if (!xy.ok || !dz.ok) v.reasons.push_back("no cube rests on both base cubes");
    v.measures.push_back(xy);
    v.measures.push_back(dz);
  }

  // The other cube nearest to where a top would rest: over the base midpoint, one edge up.
  const Cube& top_of(const std::vector<Cube>& cubes, const Cube& a, const Cube& b,
                     const Vec3& mid) const {
    const double e = th_.cube_edge;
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
    return *top;
  }
};

}  // namespace

std::unique_ptr<CubeJudge> make_pyramid_judge(std::vector<std::string> cubes,
                                              const TaskQuery& query, const Thresholds& th) {
  return std::make_unique<PyramidJudge>(std::move(cubes), query, th);
}

}  // namespace narrate::sim::judging
