#pragma once
// Errors of the dialect: every rejected input names the field, the column, what was found and
// what was expected, so the message can go back to the Optimization Designer as it is.

#include <string>
#include <vector>

#include "narrate/core/error.hpp"

namespace narrate::dialect {

/// One problem in an OD answer.
struct Diagnostic {
  std::string field;  ///< "objective", "equality_constraints[0]", "answer", ...
  int column = 0;     ///< 1-based column in the field's expression; 0 when not about a column
  std::string message;
  std::string hint;  ///< e.g. "did you mean `x_right`?"; may be empty

  /// "inequality_constraints[0]: unknown name `x_rig` at col 12 — did you mean `x_right`?"
  std::string to_string() const;
};

/// A rejected OD answer with every problem found (CLI exit code 2).
class DialectError : public InputError {
 public:
  explicit DialectError(std::vector<Diagnostic> diagnostics);
  const std::vector<Diagnostic>& diagnostics() const { return diagnostics_; }

 private:
  std::vector<Diagnostic> diagnostics_;
};

/// The closest candidate to `name` by edit distance, or "" when none is close enough.
std::string closest_match(const std::string& name, const std::vector<std::string>& candidates);

}  // namespace narrate::dialect
