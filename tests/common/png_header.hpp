#pragma once
// The size a PNG file declares: its 8-byte signature, then the IHDR chunk (width and height,
// big-endian). Enough to check that bytes are a PNG of the expected size without decoding it.

#include <cstdint>
#include <optional>
#include <vector>

namespace narrate::testing {

/// Width and height of a PNG, px.
struct PngSize {
  std::uint32_t width = 0;
  std::uint32_t height = 0;
};

/// The IHDR's size; nullopt when the bytes do not start with the PNG signature and an IHDR.
inline std::optional<PngSize> png_size(const std::vector<std::uint8_t>& b) {
  static constexpr std::uint8_t kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (b.size() < 24) return std::nullopt;
  for (int i = 0; i < 8; ++i)
    if (b[i] != kSignature[i]) return std::nullopt;
  if (b[12] != 'I' || b[13] != 'H' || b[14] != 'D' || b[15] != 'R') return std::nullopt;
  const auto be32 = [&](std::size_t at) {
    return std::uint32_t{b[at]} << 24 | std::uint32_t{b[at + 1]} << 16 |
           std::uint32_t{b[at + 2]} << 8 | std::uint32_t{b[at + 3]};
  };
  return PngSize{be32(16), be32(20)};
}

/// The first bytes of a PNG of that size: signature and IHDR (8-bit RGB), no image data. Enough
/// for tests of code that carries PNG bytes without decoding them.
inline std::vector<std::uint8_t> png_header(std::uint32_t width, std::uint32_t height) {
  std::vector<std::uint8_t> b = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n',
                                 0,    0,   0,   13,  'I',  'H',  'D',  'R'};
  for (const std::uint32_t v : {width, height})
    for (int shift = 24; shift >= 0; shift -= 8) b.push_back(static_cast<std::uint8_t>(v >> shift));
  for (const std::uint8_t x : {8, 2, 0, 0, 0}) b.push_back(x);  // depth, colour type RGB, ...
  for (int i = 0; i < 4; ++i) b.push_back(0);                   // CRC (not checked here)
  return b;
}

}  // namespace narrate::testing
