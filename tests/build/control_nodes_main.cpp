// The MPC and tracker participants on their own: an executable that links only
// narrate_control_nodes, so BuildGraph.* can see what those participants need.

#include "narrate/nodes/nodes.hpp"

int main(int argc, char**) {
  // Never run (the test only inspects the executable); referenced so both are linked in.
  if (argc > 1000)
    return narrate::nodes::run_mpc_node({}, {}) + narrate::nodes::run_tracker_node({}, {});
  return 0;
}
