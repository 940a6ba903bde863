#include "narrate/core/json_text.hpp"

namespace narrate {

std::vector<std::string_view> json_candidates(std::string_view text, char open) {
  const char close = open == '[' ? ']' : '}';
  std::vector<std::string_view> out;
  for (std::size_t pos = text.find("```"); pos != std::string_view::npos;) {
    const std::size_t start = text.find('\n', pos + 3);
    if (start == std::string_view::npos) break;
    const std::size_t end = text.find("```", start);
    if (end == std::string_view::npos) break;
    out.push_back(text.substr(start + 1, end - start - 1));
    pos = text.find("```", end + 3);
  }
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text[i] != open) continue;
    int depth = 0;
    bool in_string = false, escaped = false;
    for (std::size_t j = i; j < text.size(); ++j) {
      const char c = text[j];
      if (in_string) {
        if (escaped)
          escaped = false;
        else if (c == '\\')
          escaped = true;
        else if (c == '"')
          in_string = false;
        continue;
      }
      if (c == '"')
        in_string = true;
      else if (c == open)
        ++depth;
      else if (c == close && --depth == 0) {
        out.push_back(text.substr(i, j - i + 1));
        i = j;
        break;
      }
    }
  }
  return out;
}

}  // namespace narrate
