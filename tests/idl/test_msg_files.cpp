// The .msg files of idl/ against the .idl files the build generates our types from: every struct
// has its .msg and every .msg its struct, with the same fields in the same order and types that
// travel the same (an IDL enum is a uint32 with its values as constants), so that a ROS 2
// workspace's narrate_msgs decodes what our participants write.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>

#include "narrate/msgs/definitions.hpp"

namespace {

namespace fs = std::filesystem;
using narrate::msgs::MsgField;

// A struct or enum of an .idl file, as far as the fields' wire layout goes.
struct IdlType {
  std::vector<MsgField> fields;     // translated to .msg words
  std::vector<std::string> values;  // an enum's, in order
  bool is_enum = false;
};

std::string read(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string strip_comments(const std::string& text) {
  return std::regex_replace(text, std::regex("//[^\n]*"), "");
}

// The .msg word of an IDL primitive, or "" for a named type.
std::string msg_primitive(const std::string& t) {
  static const std::map<std::string, std::string> m = {{"double", "float64"},
                                                       {"float", "float32"},
                                                       {"long", "int32"},
                                                       {"int32", "int32"},
                                                       {"unsigned long", "uint32"},
                                                       {"uint32", "uint32"},
                                                       {"long long", "int64"},
                                                       {"unsigned long long", "uint64"},
                                                       {"short", "int16"},
                                                       {"unsigned short", "uint16"},
                                                       {"boolean", "bool"},
                                                       {"octet", "byte"},
                                                       {"uint8", "uint8"},
                                                       {"int8", "int8"},
                                                       {"char", "char"},
                                                       {"string", "string"}};
  const auto it = m.find(t);
  return it == m.end() ? "" : it->second;
}

// "pkg::msg::Type" or "Type" (in `pkg`) -> "pkg/msg/Type".
std::string full_name(std::string t, const std::string& pkg) {
  if (!t.empty() && t[0] == '_') t.erase(0, 1);
  const auto at = t.rfind("::");
  if (at == std::string::npos) return pkg + "/msg/" + t;
  std::string name = t.substr(at + 2);
  if (!name.empty() && name[0] == '_') name.erase(0, 1);
  return t.substr(0, t.find("::")) + "/msg/" + name;
}

// Every struct and enum of idl/*.idl by full name. Field types are given as .msg would resolve
// them: a primitive word, or a full type name; enums are looked up by the caller.
std::map<std::string, IdlType> idl_types(const fs::path& dir) {
  std::map<std::string, IdlType> out;
  const std::regex module_re(R"(module\s+(\w+)\s*\{)"), type_re(R"((struct|enum)\s+(\w+)\s*\{)");
  const std::regex field_re(
      R"(^\s*(sequence<\s*([\w: ]+?)\s*(,\s*(\d+))?\s*>|[\w: ]+?)\s+(\w+)\s*(\[(\d+)\])?\s*;\s*$)");
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.path().extension() != ".idl") continue;
    std::istringstream in(strip_comments(read(e.path())));
    std::string line, pkg;
    std::string current;
    int depth = 0, type_depth = -1;
    std::smatch m;
    while (std::getline(in, line)) {
      if (std::regex_search(line, m, module_re)) {
        if (depth == 0) pkg = m[1];
        ++depth;
        continue;
      }
      if (std::regex_search(line, m, type_re)) {
        current = full_name(m[2], pkg);
        out[current].is_enum = m[1] == "enum";
        type_depth = depth++;
        continue;
      }
      if (line.find('}') != std::string::npos) {
        if (--depth == type_depth) current.clear(), type_depth = -1;
        continue;
      }
      if (current.empty()) continue;
      IdlType& t = out[current];
      if (t.is_enum) {
        const std::string v = std::regex_replace(line, std::regex(R"([\s,])"), "");
        if (!v.empty()) t.values.push_back(v);
        continue;
      }
      if (!std::regex_match(line, m, field_re)) {
        if (line.find_first_not_of(" \t") != std::string::npos)
          ADD_FAILURE() << e.path() << ": cannot read the field \"" << line << "\"";
        continue;
      }
      const bool sequence = m[2].matched;
      const std::string element = sequence ? std::string(m[2]) : std::string(m[1]);
      MsgField f;
      f.type = msg_primitive(element).empty() ? full_name(element, pkg) : msg_primitive(element);
      f.array = sequence ? (m[4].matched ? "[<=" + std::string(m[4]) + "]" : "[]")
                         : (m[7].matched ? "[" + std::string(m[7]) + "]" : "");
      f.name = m[5];
      if (!f.name.empty() && f.name[0] == '_') f.name.erase(0, 1);
      t.fields.push_back(f);
    }
  }
  return out;
}

const std::map<std::string, IdlType>& idl() {
  static const auto all = idl_types(NARRATE_IDL_DIR);
  return all;
}

// The .msg file's "NAME=value" constants.
std::map<std::string, std::string> constants(const std::string& text) {
  std::map<std::string, std::string> out;
  const std::regex re(R"(^\s*\w+\s+(\w+)\s*=\s*(\S+))");
  std::istringstream in(text);
  std::string line;
  std::smatch m;
  while (std::getline(in, line))
    if (std::regex_search(line, m, re)) out[m[1]] = m[2];
  return out;
}

TEST(MsgFiles, EveryIdlStructHasItsMsgFileAndEveryMsgFileItsStruct) {
  std::set<std::string> structs, msgs;
  for (const auto& [name, t] : idl())
    if (!t.is_enum) structs.insert(name);
  ASSERT_GT(structs.size(), 40u) << "the IDL parser found too few structs";
  for (const auto& t : narrate::msgs::defined_types()) msgs.insert(t);
  EXPECT_EQ(structs, msgs);
}

TEST(MsgFiles, EachPairDefinesTheSameFieldsInTheSameOrder) {
  int compared = 0;
  for (const auto& type : narrate::msgs::defined_types()) {
    const auto it = idl().find(type);
    if (it == idl().end()) continue;  // the test above names it
    const std::string package = type.substr(0, type.find('/'));
    const auto fields = narrate::msgs::parse_fields(*narrate::msgs::definition(type));
    const auto consts = constants(*narrate::msgs::definition(type));
    const auto& want = it->second.fields;
    ASSERT_EQ(fields.size(), want.size()) << type;
    for (std::size_t i = 0; i < want.size(); ++i) {
      SCOPED_TRACE(type + "." + want[i].name);
      EXPECT_EQ(fields[i].name, want[i].name);
      EXPECT_EQ(fields[i].array, want[i].array);
      const auto e = idl().find(want[i].type);
      if (e != idl().end() && e->second.is_enum) {
        // An enum travels as a uint32 (XCDR1); the .msg lists its values as constants.
        EXPECT_EQ(fields[i].type, "uint32");
        for (std::size_t v = 0; v < e->second.values.size(); ++v)
          EXPECT_EQ(consts.count(e->second.values[v]) ? consts.at(e->second.values[v]) : "missing",
                    std::to_string(v))
              << e->second.values[v];
        continue;
      }
      const std::string resolved = narrate::msgs::resolve_type(fields[i].type, package);
      EXPECT_EQ(resolved.empty() ? fields[i].type : resolved, want[i].type);
    }
    ++compared;
  }
  EXPECT_GT(compared, 40);
}

TEST(MsgFiles, AFieldOutOfOrderIsCaught) {
  // The premise of the test above: the parsers see a swap.
  const auto a = narrate::msgs::parse_fields("float64 x\nfloat64 y\n");
  const auto b = narrate::msgs::parse_fields("float64 y\nfloat64 x\n");
  ASSERT_EQ(a.size(), 2u);
  EXPECT_NE(a[0].name, b[0].name);
}

TEST(MsgFiles, ParsesArraysConstantsAndComments) {
  const auto f = narrate::msgs::parse_fields(
      "# a comment\nuint8 INT8=1\nfloat64[<=16] q  # rad\ngeometry_msgs/Point[] p\nchar[256] "
      "fault\n");
  ASSERT_EQ(f.size(), 3u);
  EXPECT_EQ(f[0].type, "float64");
  EXPECT_EQ(f[0].array, "[<=16]");
  EXPECT_EQ(f[1].type, "geometry_msgs/Point");
  EXPECT_EQ(f[1].array, "[]");
  EXPECT_EQ(f[2].array, "[256]");
  EXPECT_THROW(narrate::msgs::parse_fields("lonely\n"), std::invalid_argument);
}

TEST(MsgFiles, SchemasCarryEveryTypeTheyUseOnce) {
  const std::string s = narrate::msgs::ros2msg_schema("tf2_msgs/msg/TFMessage");
  const std::string rule = std::string(80, '=') + "\n";
  for (const char* dep :
       {"geometry_msgs/TransformStamped", "std_msgs/Header", "builtin_interfaces/Time",
        "geometry_msgs/Transform", "geometry_msgs/Vector3", "geometry_msgs/Quaternion"}) {
    const std::string mark = rule + "MSG: " + dep + "\n";
    const auto at = s.find(mark);
    EXPECT_NE(at, std::string::npos) << dep;
    EXPECT_EQ(s.find(mark, at + 1), std::string::npos) << dep << " twice";
  }
  // The type's own text comes first, undelimited.
  EXPECT_LT(s.find("geometry_msgs/TransformStamped[] transforms"), s.find(rule)) << s;
  EXPECT_THROW(narrate::msgs::ros2msg_schema("narrate_msgs/msg/Nothing"), std::invalid_argument);
}

TEST(MsgFiles, EveryDefinedTypeHasACompleteSchema) {
  for (const auto& type : narrate::msgs::defined_types())
    EXPECT_NO_THROW(narrate::msgs::ros2msg_schema(type)) << type;
}

}  // namespace
