#include "judges/support.hpp"

#include <cmath>
#include <sstream>

namespace narrate::sim::judging {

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

bool criteria_met(const Verdict& v) {
  bool ok = v.reasons.empty();
  for (const auto& m : v.measures) ok = ok && m.ok;
  return ok;
}

void finish(Verdict& v) {
  v.success = criteria_met(v);
  v.planning = !v.success;
}

}  // namespace narrate::sim::judging
