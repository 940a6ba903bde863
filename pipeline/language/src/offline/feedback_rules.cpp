// A person's feedback on the current formulation, applied the way the paper's OD does it
// (Fig. 7: "go twice as fast" -> the time in the objective is doubled).

#include <cmath>
#include <cstdio>
#include <regex>

#include "offline/rules.hpp"

namespace narrate::language::offline {
namespace {

bool has(const std::string& s, const std::string& w) { return s.find(w) != std::string::npos; }

// Replaces the name `t` (not part of another name, not an attribute) by `(k * t)`.
std::string scale_time(const std::string& e, double k, bool* changed) {
  std::string out;
  for (std::size_t i = 0; i < e.size(); ++i) {
    const auto ident = [](char c) {
      return std::isalnum(static_cast<unsigned char>(c)) || c == '_';
    };
    const bool start = i == 0 || (!ident(e[i - 1]) && e[i - 1] != '.');
    if (e[i] == 't' && start && (i + 1 == e.size() || !ident(e[i + 1]))) {
      out += "(" + num(k) + " * t)";
      *changed = true;
    } else {
      out += e[i];
    }
  }
  return out;
}

// How much faster (> 1) or slower (< 1) the feedback asks for; 0 when it is not about speed.
double speed_factor(const std::string& f) {
  static const std::regex times(
      R"(([0-9.]+|twice|three|two|half) (?:times )?(?:as )?(fast|faster|quick|quicker|slow|slower))");
  std::smatch m;
  if (std::regex_search(f, m, times)) {
    const std::string n = m[1];
    double k = n == "twice" || n == "two" ? 2.0
               : n == "three"             ? 3.0
               : n == "half"              ? 0.5
                                          : std::stod(n);
    const bool slow = has(std::string(m[2]), "slow");
    if (n == "half") return slow ? 0.5 : 0.5;
    return slow ? 1.0 / k : k;
  }
  if (has(f, "half the speed") || has(f, "half speed")) return 0.5;
  if (has(f, "double the speed") || has(f, "double speed")) return 2.0;
  if (has(f, "faster") || has(f, "speed up") || has(f, "hurry") || has(f, "quicker")) return 2.0;
  if (has(f, "slower") || has(f, "slow down") || has(f, "more slowly") || has(f, "carefully") ||
      has(f, "gently"))
    return 0.5;
  return 0.0;
}

const std::regex kCap(R"(^ca\.norm_2\(dx(_left|_right)?\) - ([0-9.eE+-]+)$)");

}  // namespace

dialect::OdAnswer apply_feedback(const dialect::OdAnswer& current, const std::string& feedback,
                                 const MotionLimits& limits) {
  const std::string f = normalize(feedback);
  dialect::OdAnswer a = current;
  if (const double k = speed_factor(f); k > 0.0) {
    bool timed = false;
    a.objective = scale_time(a.objective, k, &timed);
    for (auto& e : a.equality_constraints) e = scale_time(e, k, &timed);
    for (auto& e : a.inequality_constraints) e = scale_time(e, k, &timed);
    if (timed) return a;  // a time-varying motion: its clock runs k times faster
    // A motion to a target: the speed cap (a constraint on dx) is scaled or set.
    bool capped = false;
    std::vector<std::string> kept;
    for (const auto& e : a.inequality_constraints) {
      std::smatch m;
      if (std::regex_match(e, m, kCap)) {
        capped = true;
        const double v = std::stod(m[2]) * k;
        // A cap the per-axis limit already keeps is dropped (kept when the limit is not told).
        if (limits.max_speed <= 0.0 || v < std::sqrt(3.0) * limits.max_speed)
          kept.push_back("ca.norm_2(dx" + std::string(m[1]) + ") - " + num(v));
        continue;
      }
      kept.push_back(e);
    }
    if (!capped) {
      if (limits.max_speed <= 0.0)
        throw NotUnderstood(
            "a change of speed needs the controller's speed limit, which the "
            "scene description does not tell");
      if (k > 1.0)
        throw NotUnderstood("the gripper already moves at the controller's speed limit (" +
                            num(limits.max_speed) +
                            " m/s per axis); only a time-varying motion can go faster");
      const bool two = has(a.objective, "x_left") || has(a.objective, "x_right");
      for (const char* arm :
           two ? std::vector<const char*>{"_left", "_right"} : std::vector<const char*>{""})
        kept.push_back("ca.norm_2(dx" + std::string(arm) + ") - " + num(limits.max_speed * k));
    }
    a.inequality_constraints = kept;
    return a;
  }
  // "keep more distance from the red cube", "stay further away from the cubes".
  if (has(f, "distance") || has(f, "further") || has(f, "farther") || has(f, "clearance") ||
      has(f, "closer")) {
    const double k = has(f, "closer") || has(f, "less") ? 1.0 / 1.3 : 1.3;
    static const std::regex sphere(
        R"(^([0-9.]+) \* ([a-z_]+)\.size - (ca\.norm_2\(x(?:_left|_right)? - [a-z_]+\.position\))$)");
    std::string only;
    static const std::regex colour(R"((?:from|to) the ([a-z]+)(?: cube)?)");
    std::smatch cm;
    if (std::regex_search(f, cm, colour) && std::string(cm[1]) != "cubes" &&
        std::string(cm[1]) != "objects")
      only = std::string(cm[1]);
    bool changed = false;
    for (auto& e : a.inequality_constraints) {
      std::smatch m;
      if (!std::regex_match(e, m, sphere)) continue;
      const std::string obj = m[2];
      if (!only.empty() && obj != only && obj != only + "_cube") continue;
      e = num(std::stod(m[1]) * k) + " * " + obj + ".size - " + std::string(m[3]);
      changed = true;
    }
    if (!changed) throw NotUnderstood("this formulation keeps no distance from that object");
    return a;
  }
  // "go higher": every height offset of the objective raised by 5 cm.
  if (has(f, "higher") || has(f, "lower")) {
    const double dz = has(f, "higher") ? 0.05 : -0.02;
    static const std::regex offset(R"(np\.array\(\[0, 0, ([0-9.]+)\]\))");
    std::string out;
    bool changed = false;
    auto begin = std::sregex_iterator(a.objective.begin(), a.objective.end(), offset);
    std::size_t last = 0;
    for (auto it = begin; it != std::sregex_iterator(); ++it) {
      const double z = std::stod((*it)[1]);
      if (z < 0.02) continue;
      out += a.objective.substr(last, static_cast<std::size_t>(it->position()) - last);
      out += "np.array([0, 0, " + num(std::max(0.0, z + dz)) + "])";
      last = static_cast<std::size_t>(it->position() + it->length());
      changed = true;
    }
    if (!changed) throw NotUnderstood("this formulation has no height to change");
    a.objective = out + a.objective.substr(last);
    return a;
  }
  throw NotUnderstood(
      "the offline planner understands feedback about speed (\"go twice as fast\", "
      "\"slower\"), distance (\"keep more distance from the red cube\") and height "
      "(\"go higher\"); for other feedback use an LLM (--llm openai)");
}

}  // namespace narrate::language::offline
