#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <sstream>

#include "offline/rules.hpp"
#include "scene_text_format.hpp"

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

namespace key = scene_text;

bool starts_with(const std::string& s, std::string_view prefix) {
  return s.compare(0, prefix.size(), prefix) == 0;
}

// The line's body split at "; ": the head, then the value segments.
std::vector<std::string> segments(const std::string& body) {
  std::vector<std::string> out;
  std::size_t from = 0;
  for (auto at = body.find(key::kSegment); at != std::string::npos;
       from = at + key::kSegment.size(), at = body.find(key::kSegment, from))
    out.push_back(body.substr(from, at - from));
  out.push_back(body.substr(from));
  return out;
}

// "<key>[hx, hy, hz]" with an optional " centred at [x, y, z]".
bool read_box(const std::string& seg, std::string_view name, Box& b) {
  std::size_t end = 0;
  if (!starts_with(seg, name) || !read_vec(seg, name.size(), b.half_extents, &end)) return false;
  const auto centred = seg.find(key::kCentredAt, end);
  if (centred != std::string::npos) read_vec(seg, centred, b.centre, nullptr);
  return true;
}

bool read_length(const std::string& seg, std::string_view name, double& v) {
  if (!starts_with(seg, name)) return false;
  v = read_number(seg, std::string(name), 0.0);
  return true;
}

void read_object_segment(const std::string& seg, TextObject& o) {
  ObjectGeometry& g = o.geometry;
  if (starts_with(seg, key::kFrameOf)) o.parent = seg.substr(key::kFrameOf.size());
  read_box(seg, key::kHalfExtents, g.box) || read_box(seg, key::kBasin, g.basin) ||
      read_length(seg, key::kRimHeight, g.rim_height) ||
      read_length(seg, key::kFloorHeight, g.floor_height) ||
      read_length(seg, key::kInnerRadius, g.inner_radius) ||
      read_length(seg, key::kOuterRadius, g.outer_radius);
}

// "[left ]gripper at [x, y, z], yaw 0.10, holding red_cube; hand half extents [...]".
bool read_robot(const std::vector<std::string>& seg, std::size_t gripper, TextRobot& r) {
  const std::string& head = seg[0];
  r.name = gripper == 0 ? "" : head.substr(0, gripper - 1);
  std::size_t end = 0;
  if (!read_vec(head, gripper, r.position, &end)) return false;
  std::string rest = head.substr(std::min(head.size(), end + 2));  // after "], "
  if (starts_with(rest, "yaw ")) {
    r.yaw = read_number(rest, "yaw ", 0.0);
    const auto comma = rest.find(", ");
    rest = comma == std::string::npos ? "" : rest.substr(comma + 2);
  }
  r.gripper = rest.empty() ? "open" : rest;
  for (std::size_t i = 1; i < seg.size(); ++i) read_box(seg[i], key::kHand, r.hand);
  return true;
}

// "name: [x, y, z], size 0.040, psi 0.00; frame of pan; half extents [...]; rim height 0.051".
bool read_object(const std::vector<std::string>& seg, TextObject& o) {
  const std::string& head = seg[0];
  const auto colon = head.find(": [");
  if (colon == std::string::npos) return false;
  o.name = head.substr(0, colon);
  if (!read_vec(head, colon, o.position, nullptr)) return false;
  o.size = read_number(head, "size ", 0.0);
  o.psi = read_number(head, "psi ", 0.0);
  for (std::size_t i = 1; i < seg.size(); ++i) read_object_segment(seg[i], o);
  return true;
}

// "Speed limit: 0.2 m/s per axis of each gripper; yaw rate limit: 1 rad/s (...)".
void read_limits(const std::string& line, MotionLimits& l) {
  l.max_speed = read_number(line, std::string(key::kSpeedLimit), 0.0);
  l.max_yaw_rate = read_number(line, std::string(key::kYawRateLimit), 0.0);
}

}  // namespace

SceneText parse_scene_text(std::string_view text) {
  SceneText s;
  std::istringstream in{std::string(text)};
  for (std::string line; std::getline(in, line);) {
    if (starts_with(line, key::kSpeedLimit)) read_limits(line, s.limits);
    if (line.rfind("- ", 0) != 0) continue;
    const std::vector<std::string> seg = segments(line.substr(2));
    const std::string& head = seg[0];
    const auto gripper = head.find("gripper at ");
    if (gripper != std::string::npos && (gripper == 0 || head.compare(0, gripper, "left ") == 0 ||
                                         head.compare(0, gripper, "right ") == 0)) {
      TextRobot r;
      if (read_robot(seg, gripper, r)) s.robots.push_back(r);
      continue;
    }
    TextObject o;
    if (read_object(seg, o)) s.objects.push_back(o);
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
