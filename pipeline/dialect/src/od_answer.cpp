#include "narrate/dialect/od_answer.hpp"

#include <algorithm>
#include <nlohmann/json.hpp>

#include "narrate/core/json_text.hpp"
#include "narrate/dialect/diagnostic.hpp"
#include "narrate/dialect/formulation.hpp"

namespace narrate::dialect {
namespace {

using nlohmann::json;

[[noreturn]] void fail(const std::string& field, const std::string& message,
                       const std::string& hint = {}) {
  throw DialectError({Diagnostic{field, 0, message, hint}});
}

std::vector<std::string> string_list(const json& j, const std::string& key, const Limits& limits) {
  std::vector<std::string> out;
  if (j.is_null()) return out;
  if (!j.is_array())
    fail(key, std::string("expected a list of strings, found ") + j.type_name(),
         j.is_string() ? "write [\"...\"] even for one constraint" : "");
  if (j.size() > limits.max_constraints_per_list)
    fail(key, "has " + std::to_string(j.size()) + " constraints; the limit is " +
                  std::to_string(limits.max_constraints_per_list));
  for (std::size_t i = 0; i < j.size(); ++i) {
    const std::string field = key + "[" + std::to_string(i) + "]";
    if (!j[i].is_string())
      fail(field, std::string("expected a string expression, found ") + j[i].type_name());
    out.push_back(j[i].get<std::string>());
  }
  return out;
}

}  // namespace

OdAnswer parse_od_answer(std::string_view text) { return parse_od_answer(text, Limits{}); }

OdAnswer parse_od_answer(std::string_view text, const Limits& limits) {
  if (text.size() > limits.max_answer_chars)
    fail("answer", "is " + std::to_string(text.size()) + " characters long; the limit is " +
                       std::to_string(limits.max_answer_chars));
  std::string first_error;
  bool saw_object = false;
  json root;
  for (std::string_view candidate : json_candidates(text, '{')) {
    try {
      json j = json::parse(candidate);
      if (!j.is_object()) continue;
      saw_object = true;
      if (j.contains("objective")) {
        root = std::move(j);
        break;
      }
    } catch (const json::parse_error& e) {
      if (first_error.empty()) first_error = e.what();
    }
  }
  if (root.is_null()) {
    if (saw_object) fail("answer", "the JSON object has no \"objective\"");
    if (!first_error.empty()) fail("answer", "no valid JSON object found: " + first_error);
    // Quote the start of a prose-only answer: it often says why (a refusal, a question).
    std::string said(text.substr(0, 160));
    for (char& c : said)
      if (c == '\n' || c == '\r' || c == '\t') c = ' ';
    if (text.size() > said.size()) said += "...";
    fail("answer", said.empty() ? "is empty" : "no JSON object found in \"" + said + "\"",
         "expected {\"objective\": \"...\", \"equality_constraints\": [...], "
         "\"inequality_constraints\": [...]}");
  }

  static const std::vector<std::string> keys = {"objective", "equality_constraints",
                                                "inequality_constraints"};
  for (auto it = root.begin(); it != root.end(); ++it) {
    if (std::find(keys.begin(), keys.end(), it.key()) != keys.end()) continue;
    const std::string near = closest_match(it.key(), keys);
    fail("answer", "unknown key \"" + it.key() + "\"",
         near.empty() ? "expected objective, equality_constraints, inequality_constraints"
                      : "did you mean \"" + near + "\"?");
  }
  OdAnswer answer;
  if (!root["objective"].is_string())
    fail("objective",
         std::string("expected a string expression, found ") + root["objective"].type_name());
  answer.objective = root["objective"].get<std::string>();
  if (root.contains("equality_constraints"))
    answer.equality_constraints =
        string_list(root["equality_constraints"], "equality_constraints", limits);
  if (root.contains("inequality_constraints"))
    answer.inequality_constraints =
        string_list(root["inequality_constraints"], "inequality_constraints", limits);
  return answer;
}

std::string to_json(const OdAnswer& answer) {
  json j;
  j["objective"] = answer.objective;
  j["equality_constraints"] = answer.equality_constraints;
  j["inequality_constraints"] = answer.inequality_constraints;
  return j.dump();
}

}  // namespace narrate::dialect
