#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <sstream>

#include "offline/rules.hpp"

namespace narrate::language::offline {

const TextObject* SceneText::find(std::string_view name) const {
  for (const auto& o : objects)
    if (o.name == name) return &o;
  return nullptr;
}

std::vector<std::string> SceneText::cubes() const {
  std::vector<std::string> c;
  for (const auto& o : objects)
    if (o.name.size() > 5 && o.name.compare(o.name.size() - 5, 5, "_cube") == 0)
      c.push_back(o.name);
  return c;
}

std::vector<std::string> SceneText::names() const {
  std::vector<std::string> n;
  for (const auto& o : objects) n.push_back(o.name);
  return n;
}

namespace {

// "[0.420, 0.080, 0.020]" at or after `from`; false when absent.
bool read_vec(const std::string& line, std::size_t from, Vec3& v, std::size_t* end) {
  const auto open = line.find('[', from);
  const auto close = line.find(']', open);
  if (open == std::string::npos || close == std::string::npos) return false;
  std::string inner = line.substr(open + 1, close - open - 1);
  for (char& c : inner)
    if (c == ',') c = ' ';
  std::istringstream in(inner);
  if (!(in >> v.x() >> v.y() >> v.z())) return false;
  if (end) *end = close + 1;
  return true;
}

// The number after `key` ("size 0.040"), or `fallback`.
double read_number(const std::string& line, const std::string& key, double fallback) {
  const auto k = line.find(key);
  if (k == std::string::npos) return fallback;
  char* end = nullptr;
  const double v = std::strtod(line.c_str() + k + key.size(), &end);
  return end == line.c_str() + k + key.size() ? fallback : v;
}

}  // namespace

SceneText parse_scene_text(std::string_view text) {
  SceneText s;
  std::istringstream in{std::string(text)};
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("- ", 0) != 0) continue;
    const std::string body = line.substr(2);
    const auto gripper = body.find("gripper at ");
    if (gripper != std::string::npos && (gripper == 0 || body.compare(0, gripper, "left ") == 0 ||
                                         body.compare(0, gripper, "right ") == 0)) {
      TextRobot r;
      r.name = gripper == 0 ? "" : body.substr(0, gripper - 1);
      std::size_t end = 0;
      if (!read_vec(body, gripper, r.position, &end)) continue;
      r.yaw = read_number(body, "yaw ", 0.0);
      const auto last = body.rfind(", ");
      r.gripper = last != std::string::npos && last >= end ? body.substr(last + 2) : "open";
      s.robots.push_back(r);
      continue;
    }
    const auto colon = body.find(": [");
    if (colon == std::string::npos) continue;
    TextObject o;
    o.name = body.substr(0, colon);
    if (!read_vec(body, colon, o.position, nullptr)) continue;
    o.size = read_number(body, "size ", 0.0);
    o.psi = read_number(body, "psi ", 0.0);
    s.objects.push_back(o);
  }
  return s;
}

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

std::string normalize(std::string_view text) {
  std::string out;
  bool space = true;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    const unsigned char u = static_cast<unsigned char>(c);
    // A '.' is kept inside numbers only ("0.5"), a '-' only before a digit ("-0.1").
    const bool digit_next =
        i + 1 < text.size() && std::isdigit(static_cast<unsigned char>(text[i + 1]));
    const bool digit_before = i > 0 && std::isdigit(static_cast<unsigned char>(text[i - 1]));
    const bool keep = std::isalnum(u) || c == '_' || (c == '.' && digit_before && digit_next) ||
                      (c == '-' && digit_next) || c == '\'';
    if (keep) {
      out += static_cast<char>(std::tolower(u));
      space = false;
    } else if (!space) {
      out += ' ';
      space = true;
    }
  }
  while (!out.empty() && out.back() == ' ') out.pop_back();
  return out;
}

}  // namespace narrate::language::offline
