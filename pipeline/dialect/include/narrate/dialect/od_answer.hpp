#pragma once
// An Optimization Designer answer (DESIGN §5): objective, equalities (= 0), inequalities (<= 0).

#include <string>
#include <string_view>
#include <vector>

namespace narrate::dialect {

struct Limits;

/// The three fields of an OD answer, as text.
struct OdAnswer {
  std::string objective;
  std::vector<std::string> equality_constraints;
  std::vector<std::string> inequality_constraints;
};

/// Extracts the answer from an LLM reply: the JSON object may stand alone or sit inside prose or
/// a ```json fence. Parsing is tolerant of that wrapping and strict about the object itself
/// (known keys only, strings only). Throws DialectError.
OdAnswer parse_od_answer(std::string_view text, const Limits& limits);
OdAnswer parse_od_answer(std::string_view text);

/// The answer as the canonical JSON object.
std::string to_json(const OdAnswer& answer);

}  // namespace narrate::dialect
