#pragma once
// The judge's view of perception in a multi-process run: the estimate the planner was told
// (/scene/estimated) scored against the simulator's truth of the same tick, the way the
// one-process run scores it (runner::PerceptionScore), and the perception participant's own
// figures (/perception/status: frames, latency, calibration), for the verdict's "perception".

#include <map>
#include <optional>
#include <vector>

#include "narrate/core/scene.hpp"
#include "narrate/runner/scene_perception.hpp"
#include "setup.hpp"

namespace narrate::nodes {

/// Scores /scene/estimated against the truth and collects /perception/status (see the file
/// comment). The simulator calls it from its loop, one thread at a time.
class PerceptionJudge {
 public:
  /// `scene`: the objects scored (their yaw symmetries).
  PerceptionJudge(dds::Bus& bus, const sim::SceneSpec& scene);
  /// The truth at MPC tick k (sim time t); scores the estimates that arrived meanwhile.
  void at_mpc_tick(unsigned long long k, double t, std::vector<ObjectState> truth);
  /// The figures once the episode is over. `last_tick`: the last MPC tick the language
  /// participant decided at (perception had answered it: its estimate and status of that tick
  /// are waited for, up to `timeout_s`). `stale_waits`: as the language participant counted them.
  runner::PerceptionFigures figures(unsigned long long last_tick, double timeout_s,
                                    long stale_waits);

 private:
  void score(const narrate_msgs::msg::SceneSample& s);

  ScenesReader estimated_;
  StatusReader status_;
  struct Truth {
    double t = 0.0;
    std::vector<ObjectState> objects;
  };
  std::map<unsigned long long, Truth> truth_;  // by MPC tick, not yet scored
  const sim::SceneSpec& scene_;                // the truth the calibrations are judged against
  runner::PerceptionScore score_;
};

}  // namespace narrate::nodes
