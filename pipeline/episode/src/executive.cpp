#include "narrate/episode/executive.hpp"

#include <cctype>
#include <cmath>
#include <cstdio>
#include <limits>

#include "narrate/core/error.hpp"

namespace narrate::episode {

std::string describe(const Event& e, int steps_total) {
  const std::string n = "step " + std::to_string(e.step + 1) + "/" + std::to_string(steps_total);
  using K = Event::Kind;
  switch (e.kind) {
    case K::StepStarted:
      return n + ": " + e.text;
    case K::StepEnded:
      return n + " done (" + e.text + ")";
    case K::Formulated:
      return n + " formulation: " + e.text;
    case K::Revised:
      return n + ": formulation rejected, asking again: " + e.text;
    case K::Feedback:
      return n + ": " + e.text;
    case K::CodeFailure:
      return n + ": no usable formulation: " + e.text;
    case K::SolveHold:
      return n + ": MPC holds: " + e.text;
    case K::Waiting:
      return n + ": " + e.text;
    case K::Finished:
      return "plan finished";
  }
  return n;
}

// ---- Formulated ----------------------------------------------------------------------------

Formulated compiled_by(CompiledBy by, dialect::OdAnswer answer, const SceneState& scene) {
  Formulated f;
  f.answer = std::move(answer);
  if (by != CompiledBy::Designer) return f;
  try {
    f.compiled = std::make_shared<const dialect::Formulation>(
        dialect::compile(f.answer, dialect::Environment::from_scene(scene)));
  } catch (const InputError& e) {
    f.compile_error = e.what();
  }
  return f;
}

// ---- ScriptedDesigner ----------------------------------------------------------------------

Formulated ScriptedDesigner::design(const StepContext& ctx) {
  if (!ctx.step.od) throw InputError("step \"" + ctx.step.task.text + "\" has no formulation");
  return compiled_by(by_, *ctx.step.od, ctx.scene);
}

Formulated ScriptedDesigner::revise(const StepContext& ctx, const std::string& problem) {
  // A plan file has one answer per step: the MPC tries it again (it may have started from a
  // state that violated a constraint); the attempt limit turns a persistent problem into Cd.
  if (!ctx.step.od) throw InputError(problem);
  return compiled_by(by_, *ctx.step.od, ctx.scene);
}

Formulated ScriptedDesigner::feedback(const StepContext&, const std::string&) {
  throw InputError("a scripted plan takes no feedback: run with a language backend (--llm)");
}

// ---- Executive -----------------------------------------------------------------------------

Executive::Executive(std::vector<std::string> arms, std::vector<tracker::GripperConfig> grippers,
                     Progression progression)
    : arms_(std::move(arms)), commanded_(arms_.size(), false), progression_(progression) {
  if (arms_.empty()) throw std::invalid_argument("Executive: no arm");
  if (grippers.size() != arms_.size())
    throw std::invalid_argument("Executive: one gripper configuration per arm");
  for (const auto& g : grippers) monitors_.emplace_back(g);
  x0_.assign(arms_.size(), Vec3::Zero());
  progression_.design_attempts = std::max(1, progression_.design_attempts);
}

void Executive::set_plan(std::vector<Step> steps, std::shared_ptr<Designer> designer) {
  if (!designer) throw std::invalid_argument("Executive::set_plan: no designer");
  steps_ = std::move(steps);
  designer_ = std::move(designer);
  step_ = 0;
  started_ = false;
  finished_ = false;
  motion_ = false;
}

void Executive::replace_remaining(std::vector<Step> steps) { replacement_ = std::move(steps); }

void Executive::feedback(std::string text) { feedback_.push_back(std::move(text)); }

std::vector<Event> Executive::take_events() {
  std::vector<Event> out;
  out.swap(events_);
  return out;
}

std::vector<std::string> Executive::gripper_facts(const SceneState& scene) const {
  std::vector<std::string> facts;
  for (std::size_t i = 0; i < arms_.size(); ++i) {
    const tracker::GripperMonitor& m = monitors_[i];
    if (m.state() == tracker::GraspState::Holding) {
      // The object between the fingers: the nearest one to the tool centre point.
      std::string what = "an object";
      double best = 0.08;
      const ArmState* a = i < scene.arms.size() ? &scene.arms[i] : nullptr;
      for (const auto& o : scene.objects) {
        if (!a) break;
        const double d = (o.position - a->position).norm();
        if (d < best) best = d, what = o.name;
      }
      facts.push_back("holding " + what);
    } else if (m.closing()) {
      facts.push_back(m.state() == tracker::GraspState::Empty ? "closed, empty" : "closing");
    } else {
      facts.push_back("open");
    }
  }
  return facts;
}

StepContext Executive::context(const SceneState& scene) const {
  return StepContext{steps_[step_], done_, scene, gripper_facts(scene)};
}

void Executive::end_step(double t, const std::string& why) {
  events_.push_back({Event::Kind::StepEnded, t, done_, why});
  ++step_;
  ++done_;
}

void Executive::fail(double t, const std::string& why, Decision& d) {
  // No usable formulation (the paper's Cd): the arms hold, the episode ends.
  code_failure_ = true;
  finished_ = true;
  motion_ = false;
  events_.push_back({Event::Kind::CodeFailure, t, done_, why});
  for (auto& a : d.arms) a.hold = true, a.reason = "no usable formulation";
  d.finished = true;
}

void Executive::formulate(double t, Formulated f, Decision& d) {
  FormulationChange change;
  static_cast<Formulated&>(change) = std::move(f);
  change.id = ++formulation_id_;
  change.task = steps_[step_].task.text;
  change.x0 = x0_;
  steps_[step_].od = change.answer;
  events_.push_back({Event::Kind::Formulated, t, done_, dialect::to_json(change.answer)});
  d.formulation = std::move(change);
  motion_ = true;
  first_solve_pending_ = true;
}

void Executive::begin_step(double t, const SceneState& scene, Decision& d) {
  motion_ = false;
  if (step_ >= static_cast<int>(steps_.size())) {
    finished_ = true;
    d.finished = true;
    for (auto& a : d.arms) a.hold = true, a.reason = "plan finished";
    events_.push_back({Event::Kind::Finished, t, done_, "plan finished"});
    return;
  }
  const Step& step = steps_[step_];
  if (const Stale stale = stale_objects(scene); !stale.names.empty()) {
    pending_begin_ = true;  // it begins when the estimates are fresh again
    wait(t, stale, d);
    return;
  }
  step_t0_ = t;
  small_delta_ = 0;
  revisions_ = 0;
  for (std::size_t i = 0; i < arms_.size(); ++i) x0_[i] = scene.arms[i].position;
  events_.push_back({Event::Kind::StepStarted, t, done_, language::describe(step.task)});
  if (step.task.gripper) {
    for (std::size_t i = 0; i < arms_.size(); ++i) {
      d.arms[i].hold = true;
      d.arms[i].reason = "gripper action";
      const auto it = step.task.actions.find(arms_[i]);
      commanded_[i] = it != step.task.actions.end();
      if (commanded_[i]) d.arms[i].gripper = monitors_[i].command(it->second);
    }
    return;
  }
  try {
    formulate(t, designer_->design(context(scene)), d);
  } catch (const InputError& e) {
    fail(t, e.what(), d);
  }
}

void Executive::revise(double t, const SceneState& scene, const std::string& problem, Decision& d) {
  // The paper's retry, for formulations the MPC cannot use: infeasible, or (the planning stage
  // is where an answer is compiled) not compilable.
  if (++revisions_ >= progression_.design_attempts) {
    fail(t, problem, d);
    return;
  }
  events_.push_back({Event::Kind::Revised, t, done_, problem});
  try {
    formulate(t, designer_->revise(context(scene), problem), d);
  } catch (const InputError& e) {
    fail(t, problem + " | " + e.what(), d);
  }
}

void Executive::take_feedback(double t, const SceneState& scene, Decision& d) {
  for (const std::string& text : feedback_) {
    try {
      formulate(t, designer_->feedback(context(scene), text), d);
      step_t0_ = t;  // the sub-task starts over with the new formulation
      small_delta_ = 0;
      events_.push_back({Event::Kind::Feedback, t, done_, "reformulated after: " + text});
    } catch (const InputError& e) {
      events_.push_back(
          {Event::Kind::Feedback, t, done_, "feedback ignored: " + std::string(e.what())});
    }
  }
  feedback_.clear();
}

void Executive::settle_gripper_step(double t, const SceneState& scene, Decision& d) {
  // A gripper step ends when every commanded gripper has settled.
  bool settled = true;
  for (std::size_t i = 0; i < arms_.size(); ++i)
    settled = settled && (!commanded_[i] || monitors_[i].state() != tracker::GraspState::Unknown);
  const double elapsed = t - step_t0_;
  if ((settled && elapsed >= progression_.gripper_min_time) ||
      elapsed >= progression_.gripper_max_time) {
    end_step(t, settled ? "gripper settled" : "gripper time out");
    begin_step(t, scene, d);
  }
}

void Executive::progress(double t, const SceneState& scene, const mpc::MpcSolution& sol,
                         Decision& d) {
  const double elapsed = t - step_t0_;
  if (!sol.hold && sol.objective <= progression_.objective_epsilon) {
    end_step(t, "J <= eps1");
  } else if (!sol.hold && elapsed >= progression_.min_time &&
             std::fabs(sol.objective_delta) <= progression_.delta_epsilon &&
             ++small_delta_ >= progression_.delta_steps) {
    end_step(t, "dJ <= eps2");
  } else if (elapsed >= progression_.max_time) {
    end_step(t, "t - t0 >= t_max");
  } else {
    if (sol.hold || std::fabs(sol.objective_delta) > progression_.delta_epsilon) small_delta_ = 0;
    return;
  }
  begin_step(t, scene, d);
}

namespace {

// What the designer is told when the MPC could not use a formulation on its first solve.
std::string problem_of(const mpc::MpcSolution& sol) {
  if (sol.status == mpc::SolveStatus::Infeasible)
    return "the MPC found no feasible solution: " + sol.message;
  return sol.message.empty() ? std::string("the MPC failed") : sol.message;
}

}  // namespace

namespace {

// The object's name as words ("red_cube" -> "red cube"), to find it in a sub-task's text.
std::string spoken(std::string name) {
  for (char& c : name)
    if (c == '_') c = ' ';
  return name;
}

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

}  // namespace

Executive::Stale Executive::stale_objects(const SceneState& scene) const {
  if (step_ >= static_cast<int>(steps_.size()) || steps_[step_].task.gripper) return {};
  const std::string text = lower(steps_[step_].task.text);
  std::string names;
  double oldest = 0.0;
  for (const auto& o : scene.objects) {
    if (!o.stale) continue;
    const bool named = text.find(spoken(o.name)) != std::string::npos ||
                       (!o.parent.empty() && text.find(spoken(o.parent)) != std::string::npos);
    if (!named) continue;
    names += (names.empty() ? "" : ", ") + o.name;
    oldest = std::max(oldest, scene.t - o.stamp);
  }
  if (names.empty()) return {};
  char age[32];
  std::snprintf(age, sizeof age, "%.1f", oldest);
  return {names,
          "holding: the estimate of " + names + " is stale (not observed for " + age + " s)"};
}

void Executive::wait(double t, const Stale& stale, Decision& d) {
  // One event when the wait starts or its objects change, not one per tick as the age grows.
  if (stale.names != waiting_for_) events_.push_back({Event::Kind::Waiting, t, done_, stale.why});
  waiting_for_ = stale.names;
  for (auto& a : d.arms) a.hold = true, a.reason = stale.why;
  d.solve = false;
  d.formulation_id = formulation_id_;
}

void Executive::resume(double t) {
  events_.push_back({Event::Kind::Waiting, t, done_, "resumed: the estimates are fresh again"});
  waiting_for_.clear();
}

Decision Executive::decide(double t, const SceneState& scene, const mpc::MpcSolution* last,
                           int solved_with) {
  if (scene.arms.size() != arms_.size())
    throw std::invalid_argument("Executive::decide: " + std::to_string(scene.arms.size()) +
                                " arm states for " + std::to_string(arms_.size()) + " arms");
  Decision d;
  d.arms.resize(arms_.size());
  for (std::size_t i = 0; i < arms_.size(); ++i)
    monitors_[i].update(t, scene.arms[i].gripper_width);
  if (!designer_) throw std::logic_error("Executive::decide before set_plan");

  if (finished_) {
    d.finished = true;
    for (auto& a : d.arms)
      a.hold = true, a.reason = code_failure_ ? "no usable formulation" : "plan finished";
    return d;
  }
  if (pending_begin_) {
    // A step waits to begin until the objects it names are observed again.
    if (const Stale stale = stale_objects(scene); !stale.names.empty()) {
      wait(t, stale, d);
      return d;
    }
    resume(t);
    pending_begin_ = false;
    begin_step(t, scene, d);
  } else if (!started_) {
    started_ = true;
    begin_step(t, scene, d);
  } else if (replacement_) {
    // The Task Planner re-planned: what remains is replaced from the current state on.
    events_.push_back({Event::Kind::StepEnded, t, done_, "re-planned"});
    steps_ = std::move(*replacement_);
    replacement_.reset();
    step_ = 0;
    begin_step(t, scene, d);
  } else {
    const bool reported = motion_ && last && solved_with == formulation_id_;
    if (reported) {
      ++stats_.solves;
      stats_.solve_times.push_back(last->solve_time_s);
      if (last->hold) {
        ++stats_.holds;
        events_.push_back({Event::Kind::SolveHold, t, done_, last->message});
      }
    }
    const bool unusable =
        reported && first_solve_pending_ && last->hold &&
        (last->status == mpc::SolveStatus::Infeasible || last->status == mpc::SolveStatus::Failed);
    if (reported) first_solve_pending_ = false;
    if (unusable) {
      revise(t, scene, problem_of(*last), d);
    } else if (motion_ && !feedback_.empty()) {
      take_feedback(t, scene, d);
    } else if (motion_) {
      if (reported) {
        progress(t, scene, *last, d);
      } else if (t - step_t0_ >= progression_.max_time) {
        end_step(t, "t - t0 >= t_max");
        begin_step(t, scene, d);
      }
    } else {
      settle_gripper_step(t, scene, d);
    }
  }
  if (finished_) {
    d.finished = true;
    for (auto& a : d.arms)
      a.hold = true, a.reason = code_failure_ ? "no usable formulation" : "plan finished";
    return d;
  }
  d.solve = motion_;
  d.formulation_id = formulation_id_;
  for (auto& a : d.arms)
    if (!motion_) a.hold = true, a.reason = a.reason.empty() ? "gripper action" : a.reason;
  return d;
}

}  // namespace narrate::episode
