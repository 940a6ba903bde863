#include "narrate/episode/episode.hpp"

#include <cmath>

namespace narrate::episode {
namespace {

std::vector<std::string> names_of(const std::vector<ArmSetup>& arms) {
  std::vector<std::string> n;
  for (const auto& a : arms) n.push_back(a.name);
  return n;
}

int ticks_per_mpc_step(double dt, double tick_period) {
  if (!(tick_period > 0.0)) throw std::invalid_argument("Episode: tick period must be > 0");
  return std::max(1, static_cast<int>(std::lround(dt / tick_period)));
}

}  // namespace

Episode::Episode(std::vector<ArmSetup> arms, mpc::MpcOptions mpc, Progression progression,
                 double tick_period)
    : names_(names_of(arms)),
      decision_(arms, progression),
      planning_(names_, mpc),
      tracking_(std::move(arms)),
      mpc_every_(ticks_per_mpc_step(mpc.dt, tick_period)) {}

Episode::~Episode() = default;
Episode::Episode(Episode&&) noexcept = default;
Episode& Episode::operator=(Episode&&) noexcept = default;

void Episode::set_plan(std::vector<Step> steps, std::shared_ptr<Designer> designer) {
  executive().set_plan(std::move(steps), std::move(designer));
}

Statistics Episode::statistics() const {
  Statistics s = tracking_.statistics();
  s.mpc = executive().statistics();
  return s;
}

std::vector<ArmOutput> Episode::tick(double t, const std::vector<ArmInput>& in,
                                     const std::function<std::vector<ObjectState>()>& objects) {
  if (in.size() != names_.size())
    throw std::invalid_argument("Episode::tick: " + std::to_string(in.size()) + " arm states for " +
                                std::to_string(names_.size()) + " arms");
  if (ticks_ % mpc_every_ == 0) {
    // An MPC tick: observe and decide, plan, hand the plans to the trackers.
    const Decision& d = decision_.decide(t, in, objects(), last_ ? &*last_ : nullptr, last_id_);
    last_ = planning_.plan(decision_.scene(), d);
    last_id_ = d.formulation_id;
    tracking_.apply(t, d, decision_.scene(), last_ ? &*last_ : nullptr, planning_.options().dt);
  }
  ++ticks_;
  return tracking_.update(t, in);
}

}  // namespace narrate::episode
