#include "perception_judge.hpp"

#include <spdlog/spdlog.h>

#include "convert.hpp"
#include "narrate/core/error.hpp"
#include "narrate/nodes/topics.hpp"
#include "narrate/runner/verdict.hpp"

namespace narrate::nodes {

using dds::TopicKind;
using namespace topic;

PerceptionJudge::PerceptionJudge(dds::Bus& bus, const sim::SceneSpec& scene)
    : estimated_(bus, kEstimated, TopicKind::Lockstep),
      status_(bus, kPerceptionStatus, TopicKind::Events),
      scene_(scene),
      score_(runner::perception_cell_of(scene).objects) {}

void PerceptionJudge::at_mpc_tick(unsigned long long k, double t, std::vector<ObjectState> truth) {
  truth_[k] = Truth{t, std::move(truth)};
  while (auto s = estimated_.poll()) score(*s);
}

void PerceptionJudge::score(const narrate_msgs::msg::SceneSample& s) {
  const auto it = truth_.find(s.tick());
  if (it == truth_.end()) return;  // scored already (a sample sent again)
  score_.add(it->second.t, from_msg(s), it->second.objects);
  truth_.erase(truth_.begin(), std::next(it));
}

runner::PerceptionFigures PerceptionJudge::figures(unsigned long long last_tick, double timeout_s,
                                                   long stale_waits) {
  runner::PerceptionFigures f;
  try {
    // Every estimate up to the last tick, in order (none is dropped on the way).
    while (truth_.count(last_tick)) {
      const auto s = estimated_.wait_for([](const narrate_msgs::msg::SceneSample&) { return true; },
                                         {}, "the perception participant", timeout_s);
      if (s) score(*s);
    }
    const auto st = status_.wait_for(
        [last_tick](const narrate_msgs::msg::EpisodeStatus& e) { return e.tick() == last_tick; },
        [last_tick](const narrate_msgs::msg::EpisodeStatus& e) { return e.tick() < last_tick; },
        "the perception participant", timeout_s);
    if (st) f = runner::perception_from_json(nlohmann::json::parse(st->verdict_json()));
  } catch (const dds::PeerLost& e) {
    spdlog::warn("sim: perception figures up to tick {} incomplete: {}", last_tick, e.what());
  } catch (const nlohmann::json::exception& e) {
    spdlog::warn("sim: the perception participant's figures are not JSON: {}", e.what());
  } catch (const InputError& e) {
    spdlog::warn("sim: {}", e.what());
  }
  score_.fill(f);
  f.calibration = runner::calibration_lines(scene_, f.cameras);
  f.stale_waits = stale_waits;
  return f;
}

}  // namespace narrate::nodes
