#include "narrate/msgs/definitions.hpp"

#include <algorithm>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>

#include "msg_files.hpp"

namespace narrate::msgs {
namespace {

const std::map<std::string, std::string>& by_type() {
  static const std::map<std::string, std::string> all = [] {
    std::map<std::string, std::string> m;
    for (const MsgFile& f : msg_files()) m.emplace(f.type, f.text);
    return m;
  }();
  return all;
}

bool primitive(const std::string& t) {
  static const std::set<std::string> all = {"bool",   "byte",  "char",   "float32", "float64",
                                            "int8",   "uint8", "int16",  "uint16",  "int32",
                                            "uint32", "int64", "uint64", "string",  "wstring"};
  return all.count(t) > 0;
}

std::string trim(const std::string& s) {
  const auto a = s.find_first_not_of(" \t\r");
  if (a == std::string::npos) return "";
  return s.substr(a, s.find_last_not_of(" \t\r") - a + 1);
}

void add_with_dependencies(const std::string& type, const std::string& used_by,
                           std::vector<std::string>& order, std::set<std::string>& seen) {
  if (!seen.insert(type).second) return;
  const std::string* text = definition(type);
  if (!text)
    throw std::invalid_argument("no .msg definition of " + type +
                                (used_by.empty() ? "" : " (used by " + used_by + ")"));
  order.push_back(type);
  const std::string package = type.substr(0, type.find('/'));
  for (const MsgField& f : parse_fields(*text)) {
    const std::string t = resolve_type(f.type, package);
    if (!t.empty()) add_with_dependencies(t, type, order, seen);
  }
}

}  // namespace

const std::string* definition(const std::string& type) {
  const auto it = by_type().find(type);
  return it == by_type().end() ? nullptr : &it->second;
}

std::vector<std::string> defined_types() {
  std::vector<std::string> out;
  for (const auto& [type, text] : by_type()) out.push_back(type);
  return out;
}

std::vector<MsgField> parse_fields(const std::string& text) {
  std::vector<MsgField> fields;
  std::istringstream in(text);
  std::string raw;
  for (int line = 1; std::getline(in, raw); ++line) {
    const std::string code = trim(raw.substr(0, raw.find('#')));
    if (code.empty()) continue;
    std::istringstream words(code);
    std::string type, name;
    words >> type >> name;
    if (name.empty())
      throw std::invalid_argument("line " + std::to_string(line) + ": \"" + code +
                                  "\" is not a field (type name)");
    if (code.find('=', type.size()) != std::string::npos) continue;  // a constant: NAME=value
    MsgField f;
    const auto bracket = type.find('[');
    f.type = type.substr(0, bracket);
    f.array = bracket == std::string::npos ? "" : type.substr(bracket);
    f.name = name;
    fields.push_back(std::move(f));
  }
  return fields;
}

std::string resolve_type(const std::string& field_type, const std::string& package) {
  if (primitive(field_type)) return "";
  const auto slash = field_type.find('/');
  if (slash == std::string::npos) return package + "/msg/" + field_type;
  if (field_type.find("/msg/") != std::string::npos) return field_type;
  return field_type.substr(0, slash) + "/msg/" + field_type.substr(slash + 1);
}

std::string ros2msg_schema(const std::string& type) {
  std::vector<std::string> order;
  std::set<std::string> seen;
  add_with_dependencies(type, "", order, seen);
  // As rosbag2 writes it: the dependency named as fields name it (pkg/Type, no "msg/"), which
  // is how readers (Foxglove's) match the two.
  std::string schema = *definition(order.front());
  for (std::size_t i = 1; i < order.size(); ++i) {
    const std::string& t = order[i];
    const std::string short_name = t.substr(0, t.find('/')) + t.substr(t.rfind('/'));
    schema += "\n" + std::string(80, '=') + "\nMSG: " + short_name + "\n" + *definition(t);
  }
  return schema;
}

}  // namespace narrate::msgs
