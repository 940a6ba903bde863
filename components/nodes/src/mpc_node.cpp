// The MPC participant: the Trajectory Generator, and over DDS the one compiler of the
// formulations (a compile error goes back to the executive as the solve's outcome).

#include <narrate_msgs/VisualizationPubSubTypes.h>
#include <spdlog/spdlog.h>

#include "convert.hpp"
#include "description.hpp"
#include "narrate/core/error.hpp"
#include "narrate/nodes/nodes.hpp"
#include "narrate/nodes/topics.hpp"
#include "narrate/stop_signal/stop_signal.hpp"
#include "ready.hpp"
#include "viewer_msgs.hpp"
#include "waits.hpp"

namespace narrate::nodes {
namespace {

using dds::PeerLost;
using dds::TopicKind;
using namespace topic;

// The MPC's answer to a decision it could not take: the arms hold, the executive is told.
mpc::MpcSolution refused(unsigned long long tick, const std::string& why) {
  spdlog::error("mpc: tick {}: {}", tick, why);
  mpc::MpcSolution sol;
  sol.message = why;
  sol.status = mpc::SolveStatus::Failed;
  return sol;
}

// Plans at one decision: with its new formulation (waited for on /language/formulation and
// compiled here) when it has one. nullopt: no solve asked for, or the wait was told to stop (the
// next wait for a decision is told so too).
std::optional<mpc::MpcSolution> plan_at(const narrate_msgs::msg::Decision& m, const Setup& s,
                                        episode::PlanningStage& planning,
                                        FormulationReader& formulations, double timeout_s,
                                        KeepWaiting& go) {
  episode::Decision d = decision_from_msg(m);
  try {
    if (m.formulation_set()) {
      const auto f = formulations.wait_for(at_tick<narrate_msgs::msg::Formulation>(m.tick()),
                                           before_tick<narrate_msgs::msg::Formulation>(m.tick()),
                                           "the language participant", timeout_s, go);
      if (!f) return std::nullopt;
      if (f->formulation_id() != m.new_formulation_id())
        throw InputError("/language/formulation tick " + std::to_string(m.tick()) +
                         ": formulation " + std::to_string(f->formulation_id()) +
                         ", the decision applies " + std::to_string(m.new_formulation_id()));
      d.formulation = formulation_from_msg(*f, s.names);
    }
    return planning.plan(scene_from_msg(m), d);  // a compile error comes back as a hold
  } catch (const InputError& e) {
    if (!d.solve) return std::nullopt;
    return refused(m.tick(), e.what());
  }
}

// What the MPC participant draws for viewers at each decision: each arm's gripper points where
// the decision observed it and, when it solved, the plan it sent and the keep-out spheres of
// the formulation it solved with. No one waits for it.
class PlanDrawing {
 public:
  PlanDrawing(dds::Bus& bus, const Setup& s)
      : s_(s), writer_(bus, kSceneMarkers, TopicKind::Latched) {}

  // A decision brought a new formulation: its keep-out spheres (none in the ablation that
  // drops the constraints, or when it could not be used).
  void adopted(const episode::PlanningStage& planning) {
    shapes_.reset();
    if (const dialect::Formulation* f = planning.formulation(); f && !s_.mpc.objective_only)
      shapes_.emplace(*f);
  }

  // `solved`: the solution sent for this decision, or null.
  void draw(const narrate_msgs::msg::Decision& m, const episode::PlanningStage& planning,
            const mpc::MpcSolution* solved) {
    SceneState scene = scene_from_msg(m);
    auto markers = gripper_markers(m.t(), scene.arms, s_.mpc.gripper_points);
    if (solved) append(markers, plan_markers(m.t(), solved->arms));
    if (solved && shapes_) {
      for (std::size_t i = 0; i < scene.arms.size() && i < planning.x0().size(); ++i)
        scene.arms[i].x0 = planning.x0()[i];  // the formulation's x0, as the MPC solved with it
      append(markers, keep_out_markers(m.t(), shapes_->at(scene)));
    }
    auto out = updates_.next(std::move(markers));
    writer_.write(out);
  }

 private:
  static void append(std::vector<visualization_msgs::msg::Marker>& to,
                     std::vector<visualization_msgs::msg::Marker> more) {
    to.insert(to.end(), std::make_move_iterator(more.begin()), std::make_move_iterator(more.end()));
  }

  const Setup& s_;
  dds::Writer<visualization_msgs::msg::MarkerArray, visualization_msgs::msg::MarkerArrayPubSubType>
      writer_;
  std::optional<dialect::KeepOutShapes> shapes_;
  MarkerUpdates updates_;
};

}  // namespace

// With --scene estimated too it reads neither scene topic: it plans on the scene the decision
// carries, the one the language participant decided on.
int run_mpc_node(const runner::RunOptions& options, const NodeOptions& node) {
  StopSignal::install().clear();
  dds::Bus bus(bus_options(node, "mpc"));
  const Setup s = await_setup(bus, options, node.join_timeout_s, "mpc");
  episode::PlanningStage planning(s.names, s.mpc);
  DecisionReader decisions(bus, kDecision, TopicKind::Lockstep);
  FormulationReader formulations(bus, kFormulation, TopicKind::Lockstep);
  StatusReader verdicts(bus, kVerdict, TopicKind::Events);
  dds::Writer<narrate_msgs::msg::Trajectory, narrate_msgs::msg::TrajectoryPubSubType> trajectories(
      bus, kTrajectory, TopicKind::Lockstep);
  ReadyWriter ready(bus, kReady, TopicKind::Events);
  PlanDrawing drawing(bus, s);
  KeepWaiting go(verdicts);
  try {
    wait_for_peers(
        [&] {
          return Lacking()
              .readers_of(trajectories, 2)
              .writers_of(decisions, 1)
              .writers_of(formulations, 1);
        },
        node.join_timeout_s, "tracker and language participants");
    announce_ready(ready, "mpc");
    for (;;) {
      const auto m = decisions.wait_for([](const narrate_msgs::msg::Decision&) { return true; }, {},
                                        "the language participant", node.wait_timeout_s, go);
      if (!m) break;
      const auto sol = plan_at(*m, s, planning, formulations, node.wait_timeout_s, go);
      const bool solved = sol && m->solve();
      if (solved) {
        auto out =
            to_msg(m->tick(), static_cast<int>(m->formulation_id()), s.mpc.dt, s.names, *sol);
        trajectories.write(out);
      }
      if (m->formulation_set()) drawing.adopted(planning);
      drawing.draw(*m, planning, solved ? &*sol : nullptr);
    }
  } catch (const PeerLost& e) {
    spdlog::error("mpc: {}", e.what());
    return kNodeVanished;
  }
  return kNodeOk;
}

}  // namespace narrate::nodes
