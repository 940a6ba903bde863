#include "narrate/language/plan.hpp"

#include <algorithm>
#include <cctype>
#include <nlohmann/json.hpp>

#include "narrate/core/error.hpp"
#include "narrate/core/json_text.hpp"

namespace narrate::language {
namespace {

using nlohmann::json;

std::string lower(std::string s) {
  for (auto& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::string trim(std::string s) {
  const auto b = s.find_first_not_of(" \t\r\n.;,");
  if (b == std::string::npos) return {};
  const auto e = s.find_last_not_of(" \t\r\n.;,");
  return s.substr(b, e - b + 1);
}

// "open_gripper()" / "close_gripper()" / "do nothing", or nothing when the text is a motion.
enum class Step { Open, Close, Nothing, Motion };

Step classify(const std::string& segment, std::size_t index) {
  const std::string s = lower(trim(segment));
  if (s == "open_gripper()") return Step::Open;
  if (s == "close_gripper()") return Step::Close;
  if (s == "do nothing" || s == "nothing" || s == "stay" || s == "wait" || s == "hold")
    return Step::Nothing;
  if (s.find("open_gripper") != std::string::npos || s.find("close_gripper") != std::string::npos)
    throw InputError("sub-task " + std::to_string(index + 1) + ": \"" + segment +
                     "\" mixes a gripper action with other text; a gripper step is only "
                     "open_gripper() or close_gripper()");
  return Step::Motion;
}

}  // namespace

std::string describe(const SubTask& t) {
  if (!t.gripper) return t.text;
  std::string s = "[gripper]";
  for (const auto& [arm, a] : t.actions)
    s += " " + (arm.empty() ? std::string() : arm + ": ") +
         (a == GripperAction::Open ? "open" : "close");
  return s;
}

Plan parse_plan(std::string_view text, const std::vector<std::string>& arms) {
  if (text.size() > 64 * 1024) throw InputError("plan: the answer is longer than 64 KiB");
  json list;
  std::string parse_error;
  for (std::string_view c : json_candidates(text, '[')) {
    try {
      json j = json::parse(c);
      if (j.is_array() && !j.empty()) {
        list = std::move(j);
        break;
      }
    } catch (const json::parse_error& e) {
      if (parse_error.empty()) parse_error = e.what();
    }
  }
  if (list.is_null())
    throw InputError(
        parse_error.empty()
            ? "plan: no JSON list of sub-tasks found (expected [\"...\", \"open_gripper()\", ...])"
            : "plan: the list is not valid JSON: " + parse_error);
  if (list.size() > 40)
    throw InputError("plan: " + std::to_string(list.size()) + " sub-tasks; the limit is 40");
  const bool two_arms = arms.size() > 1;
  Plan plan;
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string where = "sub-task " + std::to_string(i + 1);
    if (!list[i].is_string())
      throw InputError(where + ": expected a string, found " + list[i].type_name());
    SubTask t;
    t.text = trim(list[i].get<std::string>());
    if (t.text.empty()) throw InputError(where + ": is empty");
    if (t.text.size() > 600) throw InputError(where + ": longer than 600 characters");
    if (!two_arms) {
      const Step s = classify(t.text, i);
      if (s == Step::Nothing) continue;  // "do nothing" is no step at all
      if (s != Step::Motion) {
        t.gripper = true;
        t.actions[arms.empty() ? "" : arms[0]] =
            s == Step::Open ? GripperAction::Open : GripperAction::Close;
      }
      plan.tasks.push_back(std::move(t));
      continue;
    }
    // Two arms: "left robot: ... . right robot: ..." (either order; one side may be missing).
    const std::string l = lower(t.text);
    std::vector<std::pair<std::size_t, std::string>> marks;
    for (const auto& arm : arms)
      for (const std::string& tag : {arm + " robot:", arm + " arm:", arm + ":"}) {
        const auto p = l.find(tag);
        if (p != std::string::npos) {
          marks.emplace_back(p, arm);
          break;
        }
      }
    std::sort(marks.begin(), marks.end());
    bool any_action = false, any_motion = false;
    std::map<std::string, Step> steps;
    if (marks.empty()) {
      const Step s = classify(t.text, i);
      if (s == Step::Open || s == Step::Close)
        throw InputError(where + ": \"" + t.text +
                         "\" does not say which robot; write \"left robot: " + t.text +
                         ". right robot: do nothing\"");
      any_motion = s == Step::Motion;
    }
    for (std::size_t m = 0; m < marks.size(); ++m) {
      const std::size_t begin = l.find(':', marks[m].first) + 1;
      const std::size_t end = m + 1 < marks.size() ? marks[m + 1].first : t.text.size();
      const Step s = classify(t.text.substr(begin, end - begin), i);
      steps[marks[m].second] = s;
      any_action = any_action || s == Step::Open || s == Step::Close;
      any_motion = any_motion || s == Step::Motion;
    }
    if (any_action && any_motion)
      throw InputError(where + ": \"" + t.text +
                       "\" mixes a gripper action for one robot with a "
                       "motion for the other; make them two sub-tasks");
    if (any_action) {
      t.gripper = true;
      for (const auto& [arm, s] : steps)
        if (s == Step::Open || s == Step::Close)
          t.actions[arm] = s == Step::Open ? GripperAction::Open : GripperAction::Close;
    } else if (!any_motion) {
      continue;  // both robots do nothing
    }
    plan.tasks.push_back(std::move(t));
  }
  if (plan.tasks.empty()) throw InputError("plan: no sub-task to do");
  return plan;
}

}  // namespace narrate::language
