// Launch files: strict parsing (every mistake is an error naming file, line, column and key, so a
// typo can never silently drop a participant or a flag) and the settings every node shares.

#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <map>
#include <set>
#include <sstream>

#include "narrate/core/error.hpp"
#include "narrate/launch/launch.hpp"

namespace narrate::launch {
namespace {

constexpr const char* kKinds = "sim, robot, language, mpc, tracker, camera, perception";

// A located problem: "ORIGIN:LINE:COL: KEY: MESSAGE".
[[noreturn]] void fail(const std::string& origin, const YAML::Mark& mark, const std::string& key,
                       const std::string& message) {
  std::ostringstream s;
  s << origin;
  if (!mark.is_null()) s << ":" << mark.line + 1 << ":" << mark.column + 1;
  s << ": " << (key.empty() ? "" : key + ": ") << message;
  throw InputError(s.str());
}

// A mapping's entries in file order, rejecting non-scalar and duplicate keys (yaml-cpp would keep
// one of the duplicates silently) and keys outside `allowed`.
struct Entry {
  std::string key;
  YAML::Node key_node, value;
};
std::vector<Entry> entries(const YAML::Node& map, const std::string& origin,
                           const std::string& where, const std::vector<std::string>& allowed) {
  std::vector<Entry> out;
  std::set<std::string> seen;
  for (auto it = map.begin(); it != map.end(); ++it) {
    const YAML::Node k = it->first;
    if (!k.IsScalar()) fail(origin, k.Mark(), where, "keys must be plain words");
    const std::string key = k.Scalar();
    const std::string path = where.empty() ? key : where + "." + key;
    if (std::find(allowed.begin(), allowed.end(), key) == allowed.end()) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      fail(origin, k.Mark(), path, "unknown key (allowed: " + list + ")");
    }
    if (!seen.insert(key).second) fail(origin, k.Mark(), path, "duplicate key");
    out.push_back({key, k, it->second});
  }
  return out;
}

// A quoted scalar is a string even when it reads like a number or a boolean: "1" is not 1.
bool is_plain(const YAML::Node& n) { return n.IsScalar() && n.Tag() != "!"; }

std::string type_name(const YAML::Node& n) {
  if (n.IsNull()) return "nothing";
  if (n.IsSequence()) return "a list";
  if (n.IsMap()) return "a mapping";
  return "\"" + n.Scalar() + "\"";
}

long as_integer(const YAML::Node& n, const std::string& origin, const std::string& key, long lo,
                long hi) {
  const std::string text = n.IsScalar() ? n.Scalar() : "";
  char* end = nullptr;
  errno = 0;
  const long v = is_plain(n) && !text.empty() ? std::strtol(text.c_str(), &end, 10) : 0;
  if (!is_plain(n) || text.empty() || *end != '\0' || errno == ERANGE)
    fail(origin, n.Mark(), key, "expected an integer, found " + type_name(n));
  if (v < lo || v > hi)
    fail(origin, n.Mark(), key,
         std::to_string(v) + " is out of range [" + std::to_string(lo) + ", " + std::to_string(hi) +
             "]");
  return v;
}

std::string as_string(const YAML::Node& n, const std::string& origin, const std::string& key) {
  if (!n.IsScalar() || (n.Tag() != "!" && n.Scalar().empty()))
    fail(origin, n.Mark(), key, "expected a string, found " + type_name(n));
  return n.Scalar();
}

bool as_bool(const YAML::Node& n, const std::string& origin, const std::string& key) {
  if (is_plain(n) && (n.Scalar() == "true" || n.Scalar() == "false")) return n.Scalar() == "true";
  fail(origin, n.Mark(), key, "expected true or false, found " + type_name(n));
}

bool valid_name(const std::string& s) {
  if (s.empty() || s.size() > 64) return false;
  return std::all_of(s.begin(), s.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
           c == '-';
  });
}

// The settings the launcher appends itself: a node's own copy would disagree with its peers'.
bool is_shared_flag(const std::string& arg) {
  for (const char* f : {"--seed", "--domain", "--partition"}) {
    const std::string flag = f;
    if (arg == flag || arg.rfind(flag + "=", 0) == 0) return true;
  }
  return false;
}

NodeSpec parse_node(const YAML::Node& n, std::size_t index, const std::string& origin) {
  const std::string where = "nodes[" + std::to_string(index) + "]";
  if (!n.IsMap())
    fail(origin, n.Mark(), where,
         "expected a mapping {name, node, args, episode}, found " + type_name(n));
  NodeSpec spec;
  spec.line = n.Mark().line + 1;
  bool has_name = false, has_kind = false;
  for (const Entry& e : entries(n, origin, where, {"name", "node", "args", "episode"})) {
    const std::string key = where + "." + e.key;
    if (e.key == "name") {
      spec.name = as_string(e.value, origin, key);
      if (!valid_name(spec.name))
        fail(origin, e.value.Mark(), key,
             "\"" + spec.name + "\": a name is 1-64 letters, digits, '_' or '-'");
      has_name = true;
    } else if (e.key == "node") {
      const std::string kind = as_string(e.value, origin, key);
      const auto parsed = parse_node_kind(kind);
      if (!parsed)
        fail(origin, e.value.Mark(), key, "unknown node kind \"" + kind + "\" (" + kKinds + ")");
      spec.kind = *parsed;
      has_kind = true;
    } else if (e.key == "args") {
      if (!e.value.IsSequence())
        fail(origin, e.value.Mark(), key,
             "expected a list of strings, found " + type_name(e.value));
      for (std::size_t i = 0; i < e.value.size(); ++i) {
        const YAML::Node a = e.value[i];
        const std::string akey = key + "[" + std::to_string(i) + "]";
        if (!a.IsScalar()) fail(origin, a.Mark(), akey, "expected a string, found " + type_name(a));
        if (is_shared_flag(a.Scalar()))
          fail(origin, a.Mark(), akey,
               a.Scalar() +
                   " is set for every node by the launcher; use the top-level key "
                   "(seed, domain, partition) or the launch's flag");
        spec.args.push_back(a.Scalar());
      }
    } else if (e.key == "episode") {
      spec.episode = as_bool(e.value, origin, key);
    }
  }
  if (!has_name) fail(origin, n.Mark(), where, "missing key \"name\"");
  if (!has_kind)
    fail(origin, n.Mark(), where + " (" + spec.name + ")",
         std::string("missing key \"node\" (") + kKinds + ")");
  return spec;
}

}  // namespace

std::string_view to_string(NodeKind kind) {
  switch (kind) {
    case NodeKind::Sim:
      return "sim";
    case NodeKind::Robot:
      return "robot";
    case NodeKind::Language:
      return "language";
    case NodeKind::Mpc:
      return "mpc";
    case NodeKind::Tracker:
      return "tracker";
    case NodeKind::Camera:
      return "camera";
    case NodeKind::Perception:
      return "perception";
  }
  return "?";
}

std::optional<NodeKind> parse_node_kind(std::string_view name) {
  for (NodeKind k : {NodeKind::Sim, NodeKind::Robot, NodeKind::Language, NodeKind::Mpc,
                     NodeKind::Tracker, NodeKind::Camera, NodeKind::Perception})
    if (to_string(k) == name) return k;
  return std::nullopt;
}

const NodeSpec& LaunchFile::episode_node() const {
  for (const NodeSpec& n : nodes)
    if (n.episode) return n;
  throw std::logic_error("launch file without an episode node");  // the parser rejects these
}

LaunchFile parse_launch_yaml(const std::string& text, const std::string& origin) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    fail(origin, e.mark, "", "not valid YAML: " + e.msg);
  }
  if (!root.IsDefined() || root.IsNull())
    fail(origin, YAML::Mark::null_mark(), "", "empty launch file");
  if (!root.IsMap())
    fail(origin, root.Mark(), "",
         "expected a mapping {domain, partition, seed, nodes}, found " + type_name(root));
  LaunchFile file;
  file.path = origin;
  YAML::Node nodes;
  bool has_nodes = false;
  for (const Entry& e : entries(root, origin, "", {"domain", "partition", "seed", "nodes"})) {
    if (e.key == "domain") {
      file.domain = static_cast<int>(as_integer(e.value, origin, "domain", 0, kMaxDomain));
    } else if (e.key == "partition") {
      file.partition = as_string(e.value, origin, "partition");
      if (*file.partition != "auto") {
        try {
          check_partition(*file.partition, "partition");
        } catch (const InputError& err) {
          fail(origin, e.value.Mark(), "", err.what());
        }
      }
    } else if (e.key == "seed") {
      file.seed = static_cast<int>(as_integer(e.value, origin, "seed", 0, 2147483647));
    } else if (e.key == "nodes") {
      nodes = e.value;
      has_nodes = true;
      if (!nodes.IsSequence() || nodes.size() == 0)
        fail(origin, nodes.Mark(), "nodes",
             "expected a non-empty list of nodes, found " + type_name(nodes));
    }
  }
  if (!has_nodes) fail(origin, root.Mark(), "", "missing key \"nodes\"");

  std::map<std::string, int> lines;    // name -> line, for duplicate messages
  std::optional<std::size_t> episode;  // index into file.nodes
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    NodeSpec spec = parse_node(nodes[i], i, origin);
    const std::string where = "nodes[" + std::to_string(i) + "]";
    if (const auto it = lines.find(spec.name); it != lines.end())
      fail(origin, nodes[i]["name"].Mark(), where + ".name",
           "duplicate name \"" + spec.name + "\" (first on line " + std::to_string(it->second) +
               ")");
    lines[spec.name] = spec.line;
    if (spec.episode && episode) {
      const NodeSpec& first = file.nodes[*episode];
      fail(origin, nodes[i]["episode"].Mark(), where + ".episode",
           "\"" + first.name + "\" (line " + std::to_string(first.line) +
               ") is already the episode node; exactly one node may be");
    }
    if (spec.episode) episode = i;
    file.nodes.push_back(std::move(spec));
  }
  if (!episode)
    fail(origin, nodes.Mark(), "nodes",
         "no node has \"episode: true\"; exactly one must (its exit ends the launch, its verdict "
         "is the launch's)");
  return file;
}

LaunchFile load_launch_file(const std::string& path) {
  return parse_launch_yaml(read_text_file(path, 1u << 20), path);
}

void check_domain(long domain, const std::string& what) {
  if (domain < 0 || domain > kMaxDomain)
    throw InputError(what + ": domain " + std::to_string(domain) + " is out of range [0, " +
                     std::to_string(kMaxDomain) + "]");
}

void check_partition(const std::string& partition, const std::string& what) {
  // "" is DDS's default partition, the one ROS 2 nodes are in: ros2 topic echo sees the run.
  const bool ok =
      partition.size() <= 200 && std::all_of(partition.begin(), partition.end(), [](char c) {
        return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
               c == '_' || c == '-' || c == '.' || c == '/';
      });
  if (!ok)
    throw InputError(what + ": partition \"" + partition +
                     "\" must be up to 200 letters, digits, '_', '-', '.' or '/' (\"\": DDS's "
                     "default partition; no wildcards: they would match other runs' partitions)");
}

std::string unique_partition() {
  char host[256] = {};
  if (gethostname(host, sizeof host - 1) != 0) host[0] = '\0';
  std::string h;
  for (const char* c = host; *c && h.size() < 40; ++c)
    h += (std::isalnum(static_cast<unsigned char>(*c)) || *c == '-') ? *c : '-';
  // The pid tells concurrent launches on one host apart; the clock tells apart a pid reused
  // later and launches on hosts that share a name.
  const auto nonce = std::chrono::steady_clock::now().time_since_epoch().count() ^
                     std::chrono::system_clock::now().time_since_epoch().count();
  std::ostringstream s;
  s << "narrate-" << (h.empty() ? "host" : h) << "-" << getpid() << "-" << std::hex
    << (static_cast<unsigned long long>(nonce) & 0xffffffffull);
  return s.str();
}

LaunchSettings resolve_settings(const LaunchFile& file, const LaunchOverrides& overrides) {
  LaunchSettings s;
  s.json = overrides.json;
  s.seed = overrides.seed.value_or(file.seed.value_or(1));
  if (s.seed < 0) throw InputError("--seed: " + std::to_string(s.seed) + " is negative");

  if (overrides.domain) {
    check_domain(*overrides.domain, "--domain");
    s.domain = *overrides.domain;
  } else if (const char* env = std::getenv("NARRATE_DOMAIN"); env && *env) {
    char* end = nullptr;
    errno = 0;
    const long v = std::strtol(env, &end, 10);
    if (*end != '\0' || errno == ERANGE)
      throw InputError(std::string("NARRATE_DOMAIN: expected an integer, found \"") + env + "\"");
    check_domain(v, "NARRATE_DOMAIN");
    s.domain = static_cast<int>(v);
  } else {
    s.domain = file.domain.value_or(0);
  }

  std::string partition = "auto", what = file.path + ": partition";
  if (overrides.partition) {
    partition = *overrides.partition;
    what = "--partition";
  } else if (const char* env = std::getenv("NARRATE_PARTITION"); env && *env) {
    partition = env;
    what = "NARRATE_PARTITION";
  } else if (file.partition) {
    partition = *file.partition;
  }
  if (partition == "auto") partition = unique_partition();
  check_partition(partition, what);
  s.partition = partition;
  return s;
}

std::vector<std::string> node_arguments(const NodeSpec& node, int seed) {
  std::vector<std::string> a{"node", std::string(to_string(node.kind))};
  a.insert(a.end(), node.args.begin(), node.args.end());
  a.push_back("--seed");
  a.push_back(std::to_string(seed));
  return a;
}

std::vector<ProcessSpec> launch_processes(const LaunchFile& file, const LaunchSettings& settings,
                                          const std::string& exe) {
  std::vector<ProcessSpec> out;
  for (const NodeSpec& n : file.nodes) {
    ProcessSpec p;
    p.name = n.name;
    p.episode = n.episode;
    p.argv.push_back(exe);
    for (std::string& a : node_arguments(n, settings.seed)) p.argv.push_back(std::move(a));
    for (const std::string& a : {std::string("--domain"), std::to_string(settings.domain),
                                 std::string("--partition"), settings.partition})
      p.argv.push_back(a);
    if (n.episode && std::find(n.args.begin(), n.args.end(), "--json") == n.args.end())
      p.argv.push_back("--json");
    out.push_back(std::move(p));
  }
  return out;
}

}  // namespace narrate::launch
