// L: four cubes flat on the table, three in a line and the fourth beside an end at a right angle.

#include <algorithm>
#include <cmath>
#include <limits>

#include "judges/judges.hpp"
#include "judges/support.hpp"
#include "narrate/core/error.hpp"

namespace narrate::sim::judging {
namespace {

double angle_between(const Eigen::Vector2d& u, const Eigen::Vector2d& w) {
  const double c = u.normalized().dot(w.normalized());
  return std::acos(std::clamp(c, -1.0, 1.0));
}

class LJudge : public CubeJudge {
 public:
  LJudge(std::vector<std::string> cubes, const TaskQuery& query, const Thresholds& th)
      : CubeJudge(std::move(cubes), query, th) {
    if (cubes_.size() != 4)
      throw InputError("the letter L is written with 4 cubes, the scene has " +
                       std::to_string(cubes_.size()));
  }

 private:
  void shape(const std::vector<Cube>& cubes, Verdict& v) const override {
    const double e = th_.cube_edge;
    for (const auto& c : cubes) {
      const Measure t = limit(c.name + " on the table: |z - edge/2|", on_table_error(c.p, e), kNone,
                              th_.on_table * e);
      if (!t.ok) v.reasons.push_back(c.name + " is not flat on the table");
      v.measures.push_back(t);
    }
    for (const auto& m : best_reading(cubes)) {
      if (!m.ok) v.reasons.push_back("L shape: " + m.name + " = " + num(m.value));
      v.measures.push_back(m);
    }
  }

  // Every way of reading the cubes as a line of three plus a foot; the best reading is judged.
  std::vector<Measure> best_reading(const std::vector<Cube>& cubes) const {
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
          std::vector<Measure> ms = reading(cubes[a], cubes[m], cubes[b], cubes[end], cubes[foot]);
          const double score = shortfall(ms);
          if (score < best_score) {
            best_score = score;
            best = std::move(ms);
          }
        }
      }
    }
    return best;
  }

  // The line a-m-b with the foot beside `end` (a or b).
  std::vector<Measure> reading(const Cube& a, const Cube& m, const Cube& b, const Cube& end,
                               const Cube& foot) const {
    const double e = th_.cube_edge;
    const Eigen::Vector2d pa = a.p.head<2>(), pm = m.p.head<2>(), pb = b.p.head<2>(),
                          pe = end.p.head<2>(), pf = foot.p.head<2>();
    std::vector<Measure> ms;
    ms.push_back(limit(a.name + " to " + m.name + ": centre distance", (pm - pa).norm(), kNone,
                       th_.adjacent * e));
    ms.push_back(limit(m.name + " to " + b.name + ": centre distance", (pb - pm).norm(), kNone,
                       th_.adjacent * e));
    ms.push_back(limit("line " + a.name + "-" + m.name + "-" + b.name + ": bend (deg)",
                       angle_between(pm - pa, pb - pm) / kDeg, kNone, th_.line_angle_deg));
    ms.push_back(limit(foot.name + " to " + end.name + " (end): centre distance", (pf - pe).norm(),
                       kNone, th_.adjacent * e));
    ms.push_back(limit("corner at " + end.name + " (deg)", angle_between(pm - pe, pf - pe) / kDeg,
                       th_.corner_angle_deg - th_.corner_tolerance_deg,
                       th_.corner_angle_deg + th_.corner_tolerance_deg));
    return ms;
  }

  // How far a reading is from meeting its limits: lengths in edges, angles in 15-degree units.
  double shortfall(const std::vector<Measure>& ms) const {
    const double e = th_.cube_edge;
    double score = 0.0;
    for (const auto& mm : ms) {
      const double scale = mm.name.find("deg") != std::string::npos ? 15.0 : e;
      if (!std::isnan(mm.max) && mm.value > mm.max) score += (mm.value - mm.max) / scale;
      if (!std::isnan(mm.min) && mm.value < mm.min) score += (mm.min - mm.value) / scale;
    }
    return score;
  }
};

}  // namespace

std::unique_ptr<CubeJudge> make_l_judge(std::vector<std::string> cubes, const TaskQuery& query,
                                        const Thresholds& th) {
  return std::make_unique<LJudge>(std::move(cubes), query, th);
}

}  // namespace narrate::sim::judging
