#pragma once
// One episode with every block in this process: the Bullet simulator, the episode executive
// (MPC + trackers) and the judge, in lockstep at the physics rate.

#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "narrate/episode/episode.hpp"
#include "narrate/language/llm.hpp"
#include "narrate/runner/perception_options.hpp"

namespace narrate::sim {
struct Snapshot;  // what the judges see after a step (narrate/sim/snapshot.hpp)
}  // namespace narrate::sim

namespace narrate::runner {

/// A person's message during an episode: to the Task Planner (re-plan what remains) or to the
/// Optimization Designer (re-formulate the current sub-task).
struct Feedback {
  double at_s = 0.0;  ///< sim time it is sent at
  bool to_task_planner = true;
  std::string text;
};

/// Parses "AT_SECONDS:tp|od:TEXT"; throws InputError naming the problem.
Feedback parse_feedback(const std::string& spec);

/// What to run.
struct RunOptions {
  std::string task = "stack";
  unsigned seed = 1;
  std::string robot = "panda";      ///< the arm model (narrate sim robots), every arm of the cell
  std::string query;                ///< "" = the paper's query for the task
  std::vector<episode::Step> plan;  ///< a scripted plan (steps carry their OD answers)
  std::shared_ptr<episode::Designer> designer;  ///< null: the steps' own answers (a plan file)
  /// With no plan: the language model the Task Planner and the Optimization Designer ask
  /// (not owned); the plan comes from the query.
  language::LlmBackend* llm = nullptr;
  int design_attempts = 2;  ///< answers per TP/OD request before it counts as failed
  /// The Task Planner's requests (the plan, a re-plan after feedback) also show the front
  /// camera's current image (a noisy 640x480 PNG); the Optimization Designer's never do.
  bool vision = false;
  std::vector<Feedback> feedback;  ///< scripted messages (sorted by time)
  /// Polled at every MPC tick for a message typed by a person (--interactive); may be empty.
  std::function<std::optional<Feedback>()> poll_feedback;
  bool real_time = false;  ///< pace the simulation at wall-clock speed (a person watches)
  mpc::MpcOptions mpc;
  episode::Progression progression;
  double time_limit = 0.0;   ///< sim s; 0 = the task's limit
  double settle_time = 1.0;  ///< sim s after the plan before judging (objects come to rest)
  std::string video_path;    ///< mp4 from the viewer camera; "" = none
  /// Perception in the loop: cameras, scene estimate, and whether the plan is made on it.
  PerceptionOptions perception;
  /// Progress lines ("t=3.20 s  step 2/12 started: ...") as they happen.
  std::function<void(const std::string&)> progress;
  /// Called after every physics step with what the judges see (tests, custom measures).
  std::function<void(const sim::Snapshot&)> observe;
};

/// How the robot side ran on its own clock (`narrate node sim --hardware`).
struct HardwareFigures {
  double period_ms = 1.0;                    ///< the robot's cycle
  double latency_ms = 0.0, jitter_ms = 0.0;  ///< what the link added to each command
  double loss = 0.0;                         ///< share of commands the link dropped
  int max_missed = 20;                       ///< cycles in a row before the reflex
  long long cycles = 0;                      ///< physics steps run
  long long answers = 0;                     ///< commands that arrived
  /// The tracker's answer latency: a state published to its command's arrival at the robot
  /// (before the link's added delay), ms.
  double answer_ms_median = 0.0, answer_ms_p99 = 0.0, answer_ms_max = 0.0;
  long long missed = 0;        ///< cycles without a new command (the last one was applied again)
  long long longest_miss = 0;  ///< the most such cycles in a row
  long long late = 0;          ///< commands applied when a newer state than theirs was out
  long long lost = 0;          ///< commands the link dropped
  long long bad = 0;           ///< commands that did not fit the arms (dropped, counted)
  long long overruns = 0;      ///< cycles that began more than a period late
  int reflexes = 0;            ///< reflex stops (the arms held, the episode ended)
  std::string reflex;          ///< why the reflex came
};

/// The verdict and the measured figures of one episode.
struct RunResult {
  bool success = false;
  bool collision = false;         ///< Co
  bool planning_failure = false;  ///< Pl
  bool code_failure = false;      ///< Cd
  double time_s = 0.0;            ///< sim s until the plan was done (success) or the end
  double ee_distance_m = 0.0;     ///< end-effector path length, summed over arms
  /// End-effector path length of each arm, by the simulator's robot name ("panda"; "left",
  /// "right"), m.
  std::map<std::string, double> ee_distance_per_arm_m;
  std::map<std::string, std::array<double, 3>> final_objects;
  std::vector<std::string> reasons;  ///< unmet criteria, collisions, failures
  std::vector<std::pair<std::string, double>> measures;
  episode::Statistics statistics;
  int steps_done = 0, steps_total = 0;
  double real_time_factor = 0.0;  ///< sim time / wall time of the loop
  std::string designer;           ///< "plan file", "offline", "openai:...", "replay:..."
  std::string query;              ///< the instruction (and what the judge checked)
  std::vector<std::string> plan;  ///< the sub-tasks as planned (and re-planned)
  long long bad_commands = 0;     ///< commands that did not fit the arms (dropped, counted)
  std::optional<PerceptionFigures> perception;  ///< with perception in the loop
  std::optional<HardwareFigures> hardware;      ///< with the robot side on its own clock
};

/// Arm names of a task as the dialect sees them ({""} or {"left", "right"}).
std::vector<std::string> task_arms(const std::string& task);

/// Runs one episode. Throws InputError for a bad task name or query.
RunResult run_episode(const RunOptions& options);

}  // namespace narrate::runner
