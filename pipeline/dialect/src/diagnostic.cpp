#include "narrate/dialect/diagnostic.hpp"

namespace narrate::dialect {
namespace {

std::string join(const std::vector<Diagnostic>& ds) {
  std::string out;
  for (const auto& d : ds) out += (out.empty() ? "" : "\n") + d.to_string();
  return out;
}

}  // namespace

std::string Diagnostic::to_string() const {
  std::string out = field.empty() ? message : field + ": " + message;
  if (column > 0) out += " at col " + std::to_string(column);
  if (!hint.empty()) out += " \xE2\x80\x94 " + hint;
  return out;
}

DialectError::DialectError(std::vector<Diagnostic> diagnostics)
    : InputError(join(diagnostics)), diagnostics_(std::move(diagnostics)) {}

}  // namespace narrate::dialect
