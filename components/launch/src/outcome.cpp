// The last line of a launch: how the episode ended and how its participants stopped, in plain
// words (the Supervisor's own messages say what happened as it happened).

#include <cstdio>
#include <nlohmann/json.hpp>

#include "narrate/launch/launch.hpp"

namespace narrate::launch {
namespace {

using nlohmann::json;

// The verdict as an object with "success", or null.
json parse_verdict(const std::optional<std::string>& text) {
  if (!text) return nullptr;
  json v = json::parse(*text, nullptr, false);
  return v.is_object() && v.contains("success") && v["success"].is_boolean() ? v : json(nullptr);
}

// "stack, seed 1, 15.6 s sim time"
std::string episode_facts(const json& v) {
  std::string s = v.value("task", std::string("episode"));
  if (v.contains("seed") && v["seed"].is_number_integer())
    s += ", seed " + std::to_string(v["seed"].get<long long>());
  if (v.contains("time_s") && v["time_s"].is_number()) {
    char t[48];
    std::snprintf(t, sizeof t, ", %.1f s sim time", v["time_s"].get<double>());
    s += t;
  }
  return s;
}

// The first two reasons a failed episode gives, and how many more there are.
std::string reasons(const json& v) {
  if (!v.contains("reasons") || !v["reasons"].is_array() || v["reasons"].empty()) return "";
  const json& r = v["reasons"];
  std::string s;
  for (std::size_t i = 0; i < r.size() && i < 2; ++i)
    if (r[i].is_string()) s += (s.empty() ? "" : "; ") + r[i].get<std::string>();
  if (r.size() > 2) s += " (and " + std::to_string(r.size() - 2) + " more)";
  return s;
}

// "4 participants stopped cleanly", or "3 of 4 participants stopped cleanly ("tracker" exited
// with status 3)"; "the other 3 ..." when the headline named `named` already.
std::string participants(const std::vector<ProcessExit>& exits, const std::string& named) {
  std::size_t clean = 0, counted = 0;
  std::string others;
  for (const ProcessExit& e : exits) {
    if (!named.empty() && e.name == named) continue;
    ++counted;
    if (e.clean()) {
      ++clean;
      continue;
    }
    others += (others.empty() ? "" : ", ") + ("\"" + e.name + "\" ") +
              (e.forced ? "did not stop when asked and was killed" : e.describe());
  }
  const std::string noun = counted == 1 ? " participant" : " participants";
  const std::string all = (named.empty() ? "" : "the other ") + std::to_string(counted) + noun;
  if (clean == counted) return all + " stopped cleanly";
  return std::to_string(clean) + " of " + all + " stopped cleanly (" + others + ")";
}

const ProcessExit* exit_named(const LaunchOutcome& o, const std::string& name) {
  for (const ProcessExit& e : o.exits)
    if (e.name == name) return &e;
  return nullptr;
}

std::string rejected(const std::string& name) {
  return "episode not run: \"" + name + "\" rejected its input (status 2; its message is above)";
}

std::string episode_ended(const LaunchOutcome& o) {
  if (const json v = parse_verdict(o.verdict); !v.is_null()) {
    if (v["success"].get<bool>()) return "episode succeeded: " + episode_facts(v);
    const std::string why = reasons(v);
    return "episode failed: " + episode_facts(v) + (why.empty() ? "" : ": " + why);
  }
  const ProcessExit* e = exit_named(o, o.node);
  if (e && e->exited && e->code == kExitBadInput) return rejected(o.node);
  return "episode node \"" + o.node + "\" " + (e ? e->describe() : "ended") + " without a verdict";
}

std::string headline(const LaunchOutcome& o) {
  using Cause = LaunchOutcome::Cause;
  switch (o.cause) {
    case Cause::EpisodeEnded:
      return episode_ended(o);
    case Cause::NodeFailed: {
      if (o.exit_code == kExitBadInput) return rejected(o.node);
      const ProcessExit* e = exit_named(o, o.node);
      return "episode stopped: \"" + o.node + "\" " + (e ? e->describe() : "failed") +
             " before the episode ended";
    }
    case Cause::Interrupted:
      return std::string("episode stopped by ") +
             (o.exit_code == 128 + SIGTERM ? "SIGTERM" : "SIGINT") + " before it ended";
    case Cause::StartFailed: {
      const std::string m = o.message.substr(0, o.message.rfind("; stopping all"));
      return "episode not run: " + m;
    }
    case Cause::BatchDone:
      return std::to_string(o.exits.size()) + " jobs ended";
  }
  return "ended";
}

}  // namespace

std::string describe_outcome(const LaunchOutcome& outcome) {
  using Cause = LaunchOutcome::Cause;
  // A node that ended the run is named in the headline already.
  const bool named = outcome.cause == Cause::NodeFailed || outcome.cause == Cause::StartFailed;
  return headline(outcome) + "; " + participants(outcome.exits, named ? outcome.node : "");
}

}  // namespace narrate::launch
