// narrate version | demo.

#include <iostream>

#include "cli.hpp"

namespace narrate::cli {
namespace {

int version(const std::vector<std::string>& args) {
  ArgParser p("version", "Prints the version.");
  if (!p.parse(args)) return kExitOk;
  std::cout << "narrate " << NARRATE_VERSION << "\n";
  return kExitOk;
}

}  // namespace

void register_general_commands(Registry& registry) {
  registry.add({{"version"}, "print the version", version});
}

}  // namespace narrate::cli
