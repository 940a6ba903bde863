// The judges' reading of a task's query (parse_query): the cubes it names, in order, and the
// "keep X at its original position" clauses.

#include "narrate/sim/task_query.hpp"

#include <algorithm>
#include <cctype>
#include <optional>
#include <utility>

#include "narrate/core/error.hpp"

namespace narrate::sim {
namespace {

const std::vector<std::string> kColours = {"blue", "red", "green", "orange"};

// Colour words in order of appearance, with their positions.
std::vector<std::pair<std::size_t, std::string>> colours_in(const std::string& text) {
  std::vector<std::pair<std::size_t, std::string>> out;
  for (const auto& c : kColours) {
    for (std::size_t p = text.find(c); p != std::string::npos; p = text.find(c, p + 1)) {
      const bool start = p == 0 || !std::isalpha(static_cast<unsigned char>(text[p - 1]));
      const std::size_t e = p + c.size();
      const bool end = e >= text.size() || !std::isalpha(static_cast<unsigned char>(text[e]));
      if (start && end) out.emplace_back(p, c);
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

// The clause after each "keep": up to a clause break.
std::vector<std::pair<std::size_t, std::size_t>> keep_clauses(const std::string& text) {
  std::vector<std::pair<std::size_t, std::size_t>> out;
  for (std::size_t p = text.find("keep"); p != std::string::npos; p = text.find("keep", p + 4)) {
    std::size_t end = text.size();
    for (const char* brk : {".", ";", ",", " but ", " while ", " then ", " build ", " stack ",
                            " write ", " put ", " place "}) {
      const std::size_t b = text.find(brk, p + 4);
      if (b != std::string::npos) end = std::min(end, b);
    }
    out.emplace_back(p, end);
  }
  return out;
}

bool contains(const std::vector<std::string>& v, const std::string& s) {
  return std::find(v.begin(), v.end(), s) != v.end();
}

}  // namespace

TaskQuery parse_query(Task task, std::string_view query) {
  std::string text;
  for (char c : query) text += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  TaskQuery q;
  const auto keeps = keep_clauses(text);
  auto in_keep = [&](std::size_t p) {
    return std::any_of(keeps.begin(), keeps.end(),
                       [&](const auto& k) { return p >= k.first && p < k.second; });
  };
  std::vector<std::pair<std::size_t, std::string>> free;  // colours outside keep clauses
  for (const auto& [p, c] : colours_in(text)) {
    if (in_keep(p)) {
      if (!contains(q.keep, c + "_cube")) q.keep.push_back(c + "_cube");
    } else {
      free.emplace_back(p, c);
    }
  }
  // The dual-arm and kitchen tasks have no cube to decide; "keep" may still name objects.
  for (const auto& [a, b] : keeps)
    for (const char* o : {"sponge", "pan", "steak"})
      if (text.substr(a, b - a).find(o) != std::string::npos) q.keep.push_back(o);
  if (task == Task::Stack) {
    // The base follows the last "on" / "onto" / "on top of" with a colour after it.
    std::optional<std::string> base;
    for (const char* marker : {" on ", " onto ", " on top of "}) {
      for (std::size_t p = text.find(marker); p != std::string::npos;
           p = text.find(marker, p + 1)) {
        for (const auto& [cp, c] : free)
          if (cp > p) {
            base = c;
            break;
          }
      }
    }
    if (!base && free.size() == 1) base = free[0].second;
    if (!base)
      throw InputError("the query \"" + std::string(query) +
                       "\" does not say which cube is the base (e.g. \"on top of the blue one\")");
    q.stack_base = *base + "_cube";
  } else if (task == Task::Pyramid) {
    std::vector<std::string> base;
    for (const auto& [p, c] : free)
      if (!contains(base, c + "_cube")) base.push_back(c + "_cube");
    if (base.size() != 2)
      throw InputError("the query \"" + std::string(query) + "\" names " +
                       std::to_string(base.size()) +
                       " cube(s) for the pyramid's base; it needs two (e.g. \"red and blue cube "
                       "at the base\")");
    q.pyramid_base = base;
  }
  return q;
}

}  // namespace narrate::sim
