#include "narrate/language/offline_backend.hpp"

#include <nlohmann/json.hpp>

#include "narrate/core/error.hpp"
#include "offline/rules.hpp"

namespace narrate::language {
namespace {

// The text after `key` on its line ("Instruction: stack ..."), or "" when absent.
std::string field(const std::string& message, const std::string& key) {
  const auto at = message.rfind(key);
  if (at == std::string::npos) return "";
  const auto start = at + key.size();
  const auto end = message.find('\n', start);
  return message.substr(start, end == std::string::npos ? std::string::npos : end - start);
}

const ChatMessage* last_of(const std::vector<ChatMessage>& messages, const std::string& role) {
  for (auto it = messages.rbegin(); it != messages.rend(); ++it)
    if (it->role == role) return &*it;
  return nullptr;
}

const ChatMessage* first_with(const std::vector<ChatMessage>& messages, const std::string& key) {
  for (const auto& m : messages)
    if (m.role == "user" && m.content.find(key) != std::string::npos) return &m;
  return nullptr;
}

std::string plan_answer(const ChatRequest& r) {
  const ChatMessage* user = last_of(r.messages, "user");
  if (!user)
    throw LlmError(LlmError::Kind::BadResponse, "offline: the request has no user message");
  const offline::SceneText scene = offline::parse_scene_text(user->content);
  if (user->content.find("Your answer was rejected") != std::string::npos) {
    // Rules give the same answer again; the planner's retry limit ends it.
    if (const ChatMessage* prev = last_of(r.messages, "assistant")) return prev->content;
  }
  std::string instruction = field(user->content, "Instruction: ");
  const std::string feedback = field(user->content, "Feedback: ");
  if (!feedback.empty()) {
    const std::string f = offline::normalize(feedback);
    if (f == "stop" || f == "halt" || f == "wait" || f.rfind("stop ", 0) == 0 ||
        f.rfind("stay", 0) == 0)
      return nlohmann::json::array({"stay where you are"}).dump();
    instruction = feedback;  // a new instruction from the current state
  }
  return nlohmann::json(offline::plan_task(instruction, scene)).dump();
}

std::string formulation_answer(const ChatRequest& r) {
  const ChatMessage* user = last_of(r.messages, "user");
  const ChatMessage* first = first_with(r.messages, "Sub-task: ");
  if (!user || !first)
    throw LlmError(LlmError::Kind::BadResponse, "offline: the request names no sub-task");
  const offline::SceneText scene = offline::parse_scene_text(user->content);
  const ChatMessage* prev = last_of(r.messages, "assistant");
  if (user->content.find("Your answer was rejected") != std::string::npos && prev)
    return prev->content;
  const std::string feedback = field(user->content, "Feedback: ");
  if (!feedback.empty() && prev) {
    try {
      return dialect::to_json(
          offline::apply_feedback(dialect::parse_od_answer(prev->content), feedback, scene.limits));
    } catch (const offline::NotUnderstood& e) {
      // No formulation in the answer: the designer reports the feedback as not applied.
      return std::string("I cannot apply this feedback: ") + e.what();
    } catch (const InputError& e) {
      return std::string("I cannot apply this feedback: ") + e.what();
    }
  }
  return dialect::to_json(offline::formulate_motion(field(first->content, "Sub-task: "), scene));
}

}  // namespace

std::string OfflineBackend::understood() { return offline::understood_instructions(); }

ChatResponse OfflineBackend::complete(const ChatRequest& request) {
  ChatResponse out;
  out.model = "offline";
  try {
    if (request.purpose == "tp")
      out.content = plan_answer(request);
    else if (request.purpose == "od")
      out.content = formulation_answer(request);
    else
      throw LlmError(LlmError::Kind::BadResponse,
                     "offline: unknown request purpose \"" + request.purpose + "\"");
  } catch (const offline::NotUnderstood& e) {
    throw LlmError(LlmError::Kind::NotUnderstood, std::string("offline planner: ") + e.what());
  }
  return out;
}

}  // namespace narrate::language
