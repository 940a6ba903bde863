#include "narrate/core/error.hpp"

#include <fstream>
#include <sstream>

namespace narrate {

std::string read_text_file(const std::string& path, std::size_t max_bytes) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError("cannot read '" + path + "': no such file or not readable");
  in.seekg(0, std::ios::end);
  const auto size = static_cast<std::size_t>(in.tellg());
  if (size > max_bytes) {
    throw InputError("'" + path + "' is " + std::to_string(size) + " bytes; the limit is " +
                     std::to_string(max_bytes));
  }
  in.seekg(0);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace narrate
