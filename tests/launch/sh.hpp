#pragma once
// The Supervisor's test children: /bin/sh scripts, which can behave as any participant does.

#include <string>

#include "narrate/launch/launch.hpp"

namespace narrate::launch::testing {

/// A process that runs `script` with /bin/sh.
inline ProcessSpec sh(const std::string& name, const std::string& script, bool episode = false) {
  return {name, {"/bin/sh", "-c", script}, episode};
}

}  // namespace narrate::launch::testing
