#pragma once
// The episode executive: which sub-task runs, with which formulation, and when it ends (the
// paper's progression, eq. 8). It decides at every MPC tick from the measured scene and the
// outcome of the previous MPC solve, and knows neither the MPC's solver nor the trackers nor
// any transport: the in-process loop and the DDS participants call it the same way.

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "narrate/core/scene.hpp"
#include "narrate/dialect/formulation.hpp"
#include "narrate/episode/step.hpp"
#include "narrate/mpc/trajectory_generator.hpp"
#include "narrate/tracker/gripper.hpp"

namespace narrate::episode {

/// When a sub-task ends (thresholds of eq. 8, plus what makes them robust in closed loop).
struct Progression {
  double objective_epsilon = 2e-4;  ///< eps1 on J (the MPC cost over the horizon)
  double delta_epsilon = 1e-5;      ///< eps2 on |dJ| ...
  int delta_steps = 4;              ///< ... for this many consecutive MPC steps
  double min_time = 0.3;            ///< s before dJ may end a sub-task (the arm must get going)
  double max_time = 8.0;            ///< t_max, s
  double gripper_min_time = 0.15;   ///< s a gripper action lasts at least
  double gripper_max_time = 1.2;    ///< s at most, settled or not
  /// Formulations per sub-task the MPC may reject (infeasible, or not compilable).
  int design_attempts = 2;
};

/// What a designer is told about the motion step it formulates.
struct StepContext {
  const Step& step;
  int index;                          ///< 0-based position in the current plan
  const SceneState& scene;            ///< arms (x0 = where they are now) and objects
  std::vector<std::string> grippers;  ///< per arm: "open", "closed, empty", "holding red_cube"
};

/// Who compiles an OD answer, exactly once per formulation. In one process the designer does,
/// and the compiled formulation travels to the Trajectory Generator as it is; over DDS the MPC
/// participant's planning stage is the one compiler and the designers leave answers uncompiled.
enum class CompiledBy { Designer, PlanningStage };

/// A designer's answer for a motion step, compiled when the designer is the compiler.
struct Formulated {
  dialect::OdAnswer answer;
  /// Compiled against the names of the step's scene; null: the planning stage compiles it.
  std::shared_ptr<const dialect::Formulation> compiled;
  /// Why the designer's compile failed. The planning stage reports it as its first solve, as the
  /// MPC participant reports its own, so a retry takes the same path in every composition.
  std::string compile_error;
};

/// `answer` compiled against the names of `scene` when `by` is CompiledBy::Designer (a failure
/// is kept in compile_error, never thrown), or left for the planning stage.
Formulated compiled_by(CompiledBy by, dialect::OdAnswer answer, const SceneState& scene);

/// Who writes the formulations of motion steps: a scripted plan or the Optimization Designer.
class Designer {
 public:
  virtual ~Designer() = default;
  /// The formulation of a motion step; throws InputError when none is usable (Cd).
  virtual Formulated design(const StepContext& ctx) = 0;
  /// The MPC could not use the last answer (`problem` says why: infeasible, or it does not
  /// compile): another one, or InputError.
  virtual Formulated revise(const StepContext& ctx, const std::string& problem) = 0;
  /// A person's feedback on the current step: a new formulation, or InputError (then the
  /// current formulation stays).
  virtual Formulated feedback(const StepContext& ctx, const std::string& text) = 0;
  /// For logs and results: "plan file", "offline", "openai:gpt-4o@...".
  virtual std::string describe() const = 0;
};

/// The answers a plan file carries; no revisions, no feedback.
class ScriptedDesigner : public Designer {
 public:
  explicit ScriptedDesigner(CompiledBy by = CompiledBy::Designer) : by_(by) {}
  Formulated design(const StepContext& ctx) override;
  Formulated revise(const StepContext& ctx, const std::string& problem) override;
  Formulated feedback(const StepContext& ctx, const std::string& text) override;
  std::string describe() const override { return "plan file"; }

 private:
  CompiledBy by_;
};

/// Something the episode reports (progress, failures).
struct Event {
  enum class Kind {
    StepStarted,
    StepEnded,
    Formulated,
    Revised,
    Feedback,
    CodeFailure,
    SolveHold,
    Waiting,  ///< the arms hold until the step's objects are observed again (text: why), or
              ///< go on (text: "resumed ...")
    Finished
  };
  Kind kind;
  double t;
  int step;  ///< 0-based, counted over the whole episode (re-plans continue the count)
  std::string text;
};

/// One line for logs and progress output ("step 3/27: move the gripper down to the red cube").
std::string describe(const Event& e, int steps_total);

/// A formulation the MPC uses from this tick on (its solve now starts a new ΔJ sequence): the
/// designer's answer, compiled by the designer (one process) or left for the planning stage
/// (DDS: the MPC participant compiles it).
struct FormulationChange : Formulated {
  int id = 0;            ///< increasing over the episode
  std::string task;      ///< the sub-task it formulates
  std::vector<Vec3> x0;  ///< per arm: where it was when the formulation was applied
};

/// One arm's part of a decision.
struct ArmDecision {
  bool hold = false;  ///< hold the current pose (gripper step, no plan, failure, finished)
  std::string reason;
  std::optional<tracker::GripperCommand> gripper;  ///< only when it changes
};

/// What the executive wants done at this MPC tick.
struct Decision {
  std::optional<FormulationChange> formulation;  ///< set: a new formulation from now on
  bool solve = false;      ///< the MPC solves this tick (a motion step is running)
  int formulation_id = 0;  ///< the formulation it solves with
  std::vector<ArmDecision> arms;
  bool finished = false;  ///< the plan is done (or failed): nothing runs any more
};

/// Counts of what the MPC did, from the solves the executive was shown.
struct SolveStatistics {
  int solves = 0;
  int holds = 0;
  std::vector<double> solve_times;  ///< s
};

/// The executive of one episode. Deterministic: reads no clock.
class Executive {
 public:
  /// `arms` in the order of every per-arm vector; `grippers` per arm (grasp force, widths).
  Executive(std::vector<std::string> arms, std::vector<tracker::GripperConfig> grippers,
            Progression progression = {});

  /// The plan to run from the next MPC tick, and who formulates its motions.
  void set_plan(std::vector<Step> steps, std::shared_ptr<Designer> designer);
  /// Replaces what remains of the plan (the Task Planner re-planned after feedback); the
  /// current sub-task stops at the next MPC tick.
  void replace_remaining(std::vector<Step> steps);
  /// A person's feedback for the Optimization Designer, applied at the next MPC tick.
  void feedback(std::string text);

  /// One MPC tick at time t: the measured scene (arms: position, yaw, velocity, gripper width;
  /// objects) and the previous tick's solution when the MPC solved then (with `solved_with`,
  /// the formulation id it used). Returns what to do now. While an object a motion step names
  /// (its name or its parent's, as words: "red cube", "pan") is stale, the step does not start
  /// and every arm holds with the reason (a Waiting event). A running step goes on: it was
  /// formulated on a fresh estimate, and an arm that stopped where it hides an object would
  /// wait for ever.
  Decision decide(double t, const SceneState& scene, const mpc::MpcSolution* last, int solved_with);

  bool finished() const { return finished_; }
  bool code_failure() const { return code_failure_; }
  /// Sub-tasks completed over the episode, and the number in the episode so far.
  int steps_done() const { return done_; }
  int steps_total() const { return done_ + static_cast<int>(steps_.size()) - step_; }
  /// The sub-task running now (0-based over the episode), or steps_total() when done.
  int current_step() const { return done_; }
  /// The plan steps (with the formulations used so far).
  const std::vector<Step>& steps() const { return steps_; }
  /// Events since the last call.
  std::vector<Event> take_events();
  const SolveStatistics& statistics() const { return stats_; }
  const std::vector<std::string>& arm_names() const { return arms_; }
  /// The gripper facts of the last tick, as designers are told them.
  std::vector<std::string> gripper_facts(const SceneState& scene) const;

 private:
  void begin_step(double t, const SceneState& scene, Decision& d);
  void end_step(double t, const std::string& why);
  void fail(double t, const std::string& why, Decision& d);
  void formulate(double t, Formulated f, Decision& d);
  void revise(double t, const SceneState& scene, const std::string& problem, Decision& d);
  void take_feedback(double t, const SceneState& scene, Decision& d);
  void settle_gripper_step(double t, const SceneState& scene, Decision& d);
  void progress(double t, const SceneState& scene, const mpc::MpcSolution& sol, Decision& d);
  struct Stale {
    std::string names;  // the current step's stale objects ("": none)
    std::string why;    // what the arms' hold says
  };
  Stale stale_objects(const SceneState& scene) const;
  void wait(double t, const Stale& stale, Decision& d);
  void resume(double t);
  StepContext context(const SceneState& scene) const;

  std::vector<std::string> arms_;
  std::vector<tracker::GripperMonitor> monitors_;
  std::vector<bool> commanded_;
  Progression progression_;
  std::vector<Step> steps_;
  std::shared_ptr<Designer> designer_;
  std::optional<std::vector<Step>> replacement_;
  std::vector<std::string> feedback_;
  int step_ = 0;  // index into steps_
  int done_ = 0;  // over the episode
  bool started_ = false;
  bool finished_ = false;
  bool code_failure_ = false;
  bool motion_ = false;  // a motion step with a formulation is running
  int formulation_id_ = 0;
  bool first_solve_pending_ = false;
  int revisions_ = 0;
  double step_t0_ = 0.0;
  int small_delta_ = 0;
  std::vector<Vec3> x0_;
  std::string waiting_for_;     // the stale objects the arms hold for ("": they do not)
  bool pending_begin_ = false;  // a step waits to begin (not yet started)
  std::vector<Event> events_;
  SolveStatistics stats_;
};

}  // namespace narrate::episode
