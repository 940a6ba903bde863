#pragma once
// What the judges and the contact monitor share: measures held to limits, readable numbers,
// contact predicates over a snapshot and the step clock.

#include <limits>
#include <numbers>
#include <string>
#include <string_view>

#include "narrate/sim/snapshot.hpp"
#include "narrate/sim/verdict.hpp"

namespace narrate::sim::judging {

/// "No limit" for a Measure's min or max.
inline constexpr double kNone = std::numeric_limits<double>::quiet_NaN();
inline constexpr double kDeg = std::numbers::pi / 180.0;

/// A measure held to [min, max] (kNone: unbounded on that side).
Measure limit(const std::string& name, double value, double min, double max);
/// Metres as centimetres, 3 significant digits ("1.25 cm").
std::string cm(double metres);
/// A number with 4 significant digits.
std::string num(double v);
/// Criteria met: no reason and every measure within its limits.
bool criteria_met(const Verdict& v);
/// Sets success and Pl from the criteria alone (static checks, nothing observed).
void finish(Verdict& v);

/// True when `body` touches, in the snapshot, a contact side that `pred` accepts.
template <class Pred>
bool touching(const Snapshot& s, std::string_view body, Pred&& pred) {
  for (const auto& c : s.contacts) {
    if (c.a.body == body && pred(c.b)) return true;
    if (c.b.body == body && pred(c.a)) return true;
  }
  return false;
}

/// Time since the previous observed step (0 at the first), s.
class StepClock {
 public:
  double step(double t) {
    const double dt = started_ ? t - last_ : 0.0;
    started_ = true;
    last_ = t;
    return dt;
  }

 private:
  bool started_ = false;
  double last_ = 0.0;
};

}  // namespace narrate::sim::judging
