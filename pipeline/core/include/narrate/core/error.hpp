#pragma once
// Errors for input that comes from outside (files, flags, LLM answers, samples).

#include <stdexcept>
#include <string>

namespace narrate {

/// Bad input from outside the process; the message names what and where. CLI exit code 2.
class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& message) : std::runtime_error(message) {}
};

/// Reads a whole text file; throws InputError naming the path when it cannot be read.
std::string read_text_file(const std::string& path, std::size_t max_bytes = 16u << 20);

}  // namespace narrate
