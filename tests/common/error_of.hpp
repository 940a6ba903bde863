#pragma once
// The message of the InputError a callable throws, for tests of bad input.

#include <string>

#include "narrate/core/error.hpp"

namespace narrate::testing {

/// The message of the InputError `f` throws; empty when it throws none (any other exception
/// propagates, so the test fails on it).
template <typename F>
std::string input_error_of(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace narrate::testing
