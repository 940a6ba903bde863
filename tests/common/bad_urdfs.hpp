#pragma once
// The shipped Panda URDF with one mistake each, and what the message about it must say: the
// cases every consumer of a URDF (the simulator's loader, the tracker's model) is tested with,
// so that each can be shown to give the validator's message, file and line.

#include <regex>
#include <string>
#include <vector>

namespace narrate::testing {

/// One mistaken URDF text and the fragments its message must contain.
struct BadUrdf {
  std::string name;  ///< what the mistake is, for test output and file names
  std::string xml;
  std::vector<std::string> fragments;
};

/// The mistakes, each made in a copy of `panda` (the text of sim/robots/panda.urdf). An edit
/// that no longer matches the file leaves the text unchanged; callers assert that it changed.
inline std::vector<BadUrdf> bad_urdfs(const std::string& panda) {
  auto edit = [&](const char* pattern, const char* replacement) {
    return std::regex_replace(panda, std::regex(pattern), replacement,
                              std::regex_constants::format_first_only);
  };
  return {
      {"truncated", panda.substr(0, panda.rfind("</robot>")), {"not well-formed XML"}},
      {"misspelt_inertial",
       edit(R"((<link name="panda_link3">\s*)<inertial>([\s\S]*?)</inertial>)",
            "$1<intertial>$2</intertial>"),
       {"link 'panda_link3'", "unknown element <intertial>", "expected inertial, visual"}},
      {"missing_joint",
       edit(R"(<joint name="panda_joint3"[\s\S]*?</joint>)", ""),
       {"link 'panda_link3' is not connected", "a missing joint?"}},
      {"joint_without_limit",
       edit(R"(<limit lower="-2.8973" upper="2.8973"[^>]*/>)", ""),
       {"joint 'panda_joint1'", "needs a <limit>"}},
      {"negative_mass",
       edit(R"(<mass value="3.228604"/>)", R"(<mass value="-3.2"/>)"),
       {"link 'panda_link3'", "mass must be > 0, found -3.2"}},
      {"non_positive_inertia",
       edit(R"(izz="0.004285")", R"(izz="-0.004285")"),
       {"link 'panda_link0'", "inertia must be positive definite"}},
      {"non_finite_inertia",
       edit(R"(ixx="0.00315")", R"(ixx="nan")"),
       {"link 'panda_link0'", "expected numbers, found 'nan'"}},
      {"dangling_child",
       edit(R"(<child link="panda_link5"/>)", R"(<child link="panda_link55"/>)"),
       {"joint 'panda_joint5'", "child link 'panda_link55' is not defined"}},
      {"missing_mesh",
       edit(R"(<cylinder radius="0.075" length="0.14"/>)",
            R"(<mesh filename="package://franka_description/meshes/link0.stl"/>)"),
       {"link 'panda_link0' visual[0]", "franka_description/meshes/link0.stl", "not found"}},
  };
}

}  // namespace narrate::testing
