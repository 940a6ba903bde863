#include "setup.hpp"

#include <algorithm>
#include <cmath>

namespace narrate::nodes {

Setup setup_of(const episode::CellDescription& cell, const runner::RunOptions& o) {
  Setup s;
  s.cell = cell;
  s.arms = episode::arm_setups(cell);
  for (const auto& a : s.arms) s.names.push_back(a.name), s.dofs.push_back(a.model.dof());
  s.tick = cell.control_period;
  s.lockstep = cell.lockstep;
  s.mpc = o.mpc;
  if (s.lockstep)  // never wall-clock bound; a robot on its own clock does not wait for it
    s.mpc.max_solve_time_s = std::max(s.mpc.max_solve_time_s, 5.0);
  s.every = std::max(1, static_cast<int>(std::lround(s.mpc.dt / s.tick)));
  return s;
}

dds::BusOptions bus_options(const NodeOptions& n, const std::string& name) {
  dds::BusOptions b;
  b.domain = n.domain;
  b.partition = n.partition;
  b.name = "narrate_" + name;
  b.drop_stream_every = n.drop_stream_every;
  return b;
}

}  // namespace narrate::nodes
