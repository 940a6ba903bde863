#pragma once
// Checked reads of YAML fields (yaml-cpp stays inside perception's .cpp files): every error names
// the file, the line and the key.

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <initializer_list>
#include <string>

#include "narrate/core/error.hpp"

namespace narrate::perception::yaml {

/// "WHERE:LINE: " for a node (the line is 1-based).
inline std::string at(const YAML::Node& node, const std::string& where) {
  if (node && node.Mark().line >= 0)
    return where + ":" + std::to_string(node.Mark().line + 1) + ": ";
  return where + ": ";
}

inline YAML::Node load(const std::string& text, const std::string& where) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw InputError(where + ":" + std::to_string(e.mark.line + 1) + ": not YAML: " + e.msg);
  }
  if (!root.IsMap()) throw InputError(where + ": expected a mapping of keys");
  return root;
}

inline void only_keys(const YAML::Node& node, const std::string& where,
                      std::initializer_list<const char*> keys) {
  if (!node.IsMap()) throw InputError(at(node, where) + "expected a mapping");
  for (const auto& kv : node) {
    const std::string key = kv.first.as<std::string>();
    bool known = false;
    std::string list;
    for (const char* k : keys) {
      known = known || key == k;
      list += (list.empty() ? "" : ", ") + std::string(k);
    }
    if (!known)
      throw InputError(at(kv.first, where) + "unknown key \"" + key + "\" (keys: " + list + ")");
  }
}

inline YAML::Node field(const YAML::Node& node, const char* key, const std::string& where) {
  const YAML::Node v = node[key];
  if (!v) throw InputError(at(node, where) + key + ": missing");
  return v;
}

inline std::string text(const YAML::Node& node, const char* key, const std::string& where) {
  const YAML::Node v = field(node, key, where);
  if (!v.IsScalar()) throw InputError(at(v, where) + key + ": expected a string");
  return v.as<std::string>();
}

inline double number(const YAML::Node& node, const char* key, const std::string& where) {
  const YAML::Node v = field(node, key, where);
  double d = 0.0;
  try {
    d = v.as<double>();
  } catch (const YAML::Exception&) {
    throw InputError(at(v, where) + key + ": expected a number, found \"" +
                     (v.IsScalar() ? v.as<std::string>() : std::string("a list or map")) + "\"");
  }
  if (!std::isfinite(d)) throw InputError(at(v, where) + key + ": must be finite");
  return d;
}

inline int integer(const YAML::Node& node, const char* key, const std::string& where) {
  const YAML::Node v = field(node, key, where);
  try {
    return v.as<int>();
  } catch (const YAML::Exception&) {
    throw InputError(at(v, where) + key + ": expected an integer");
  }
}

}  // namespace narrate::perception::yaml
