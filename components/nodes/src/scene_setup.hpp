#pragma once
// The task's scene for the participants that stand in for the cell's simulated parts (the
// simulator, the mock robot's arms, a simulated camera), or still read its fixtures (perception),
// or its default query (language). The MPC and tracker participants never include it: they link
// no simulator library (a build-graph test checks it).

#include "narrate/runner/in_process.hpp"
#include "narrate/sim/scenes.hpp"

namespace narrate::nodes {

/// The scene of the run's task, seed and arm model.
sim::SceneSpec scene_of(const runner::RunOptions& o);

}  // namespace narrate::nodes
