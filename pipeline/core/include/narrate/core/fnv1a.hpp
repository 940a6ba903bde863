#pragma once
// FNV-1a, 64-bit: a fast, stable hash of bytes (not cryptographic). The same bytes give the same
// value on every machine, so it names data reproducibly (a sensor's noise stream, a recorded
// image).

#include <cstdint>
#include <span>
#include <string_view>

namespace narrate {

/// FNV-1a 64 of bytes.
constexpr std::uint64_t fnv1a64(std::span<const std::uint8_t> bytes) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (const std::uint8_t b : bytes) h = (h ^ b) * 0x100000001b3ull;
  return h;
}

/// FNV-1a 64 of a string's bytes.
constexpr std::uint64_t fnv1a64(std::string_view text) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (const char c : text) h = (h ^ static_cast<unsigned char>(c)) * 0x100000001b3ull;
  return h;
}

}  // namespace narrate
