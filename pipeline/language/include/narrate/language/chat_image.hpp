#pragma once
// Images in chat messages: the base64 data URL a Chat Completions request carries, and the
// digest a cassette records instead of the bytes (a noisy 640x480 camera PNG is ~0.44 MB, its
// base64 ~0.59 MB).

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "narrate/language/llm.hpp"

namespace narrate::language {

/// Base64 of bytes (RFC 4648 alphabet, '=' padding, no line breaks).
std::string base64_encode(std::span<const std::uint8_t> bytes);
/// The bytes of base64 text (RFC 4648, padded); throws InputError naming the offset of the
/// first character that is not base64 or a length that is not a multiple of 4.
std::vector<std::uint8_t> base64_decode(std::string_view text);

/// "data:<mime type>;base64,<bytes>": the image as an image_url content part carries it.
std::string data_url(const ChatImage& image);

/// What identifies an image in a recording: its MIME type, size and FNV-1a 64 of its bytes.
struct ImageDigest {
  std::string mime_type;
  std::size_t size = 0;  ///< bytes
  std::string fnv1a64;   ///< FNV-1a 64 of the bytes: 16 lowercase hex digits
  bool operator==(const ImageDigest&) const = default;
};

/// The image's digest.
ImageDigest digest(const ChatImage& image);
/// "image/png, 612345 bytes, fnv1a64 0123456789abcdef": for messages.
std::string describe(const ImageDigest& digest);

}  // namespace narrate::language
