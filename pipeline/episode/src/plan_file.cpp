#include <nlohmann/json.hpp>

#include "narrate/core/error.hpp"
#include "narrate/dialect/formulation.hpp"
#include "narrate/episode/step.hpp"

namespace narrate::episode {

std::vector<Step> parse_plan_file(std::string_view text, const std::vector<std::string>& arms,
                                  std::string_view source) {
  using nlohmann::json;
  const std::string src(source);
  json root;
  try {
    root = json::parse(text);
  } catch (const json::parse_error& e) {
    throw InputError(src + ": not valid JSON: " + e.what());
  }
  if (!root.is_object() || !root.contains("tasks") || !root["tasks"].is_array())
    throw InputError(src + ": expected {\"tasks\": [...]}");
  const json& tasks = root["tasks"];
  std::vector<Step> steps;
  for (std::size_t i = 0; i < tasks.size(); ++i) {
    const std::string where = src + ": tasks[" + std::to_string(i) + "]";
    const json& t = tasks[i];
    if (!t.is_object() || !t.contains("text") || !t["text"].is_string())
      throw InputError(where + ": expected {\"text\": \"...\", \"od\": {...}}");
    for (auto it = t.begin(); it != t.end(); ++it)
      if (it.key() != "text" && it.key() != "od")
        throw InputError(where + ": unknown key \"" + it.key() + "\" (text, od)");
    // The text is read with the Task Planner's own rules (gripper actions, arms).
    language::Plan one;
    try {
      one = language::parse_plan(json::array({t["text"]}).dump(), arms);
    } catch (const InputError& e) {
      const std::string msg = e.what();
      if (msg.find("no sub-task to do") != std::string::npos) continue;  // "do nothing"
      throw InputError(where + ": " + msg);
    }
    Step s;
    s.task = one.tasks.at(0);
    if (s.task.gripper) {
      if (t.contains("od")) throw InputError(where + ": a gripper action takes no \"od\"");
    } else {
      if (!t.contains("od"))
        throw InputError(where + ": the motion \"" + s.task.text + "\" needs its \"od\" answer");
      try {
        s.od = dialect::parse_od_answer(t["od"].dump());
        dialect::check_syntax(*s.od);
      } catch (const InputError& e) {
        throw InputError(where + ".od: " + e.what());
      }
    }
    steps.push_back(std::move(s));
  }
  if (steps.empty()) throw InputError(src + ": the plan has no task");
  return steps;
}

}  // namespace narrate::episode
