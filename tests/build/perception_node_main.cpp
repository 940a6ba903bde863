// The perception participant on its own: an executable that links only narrate_perception_nodes,
// so BuildGraph.* can see what it needs.

#include "narrate/nodes/nodes.hpp"

int main(int argc, char**) {
  // Never run (the test only inspects the executable); referenced so it is linked in.
  if (argc > 1000) return narrate::nodes::run_perception_node({}, {});
  return 0;
}
