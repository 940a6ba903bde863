#include "narrate/runner/perception_options.hpp"

#include <algorithm>
#include <cmath>

#include "narrate/core/error.hpp"

namespace narrate::runner {

int frame_ticks_of(const PerceptionOptions& o, double tick_period) {
  if (!(o.frame_period_s > 0.0) || !std::isfinite(o.frame_period_s))
    throw InputError("perception: the frame period must be a time > 0 s, found " +
                     std::to_string(o.frame_period_s));
  if (o.cameras.empty()) throw InputError("perception: no cameras");
  return std::max(1, static_cast<int>(std::lround(o.frame_period_s / tick_period)));
}

}  // namespace narrate::runner
