#include "narrate/language/chat_image.hpp"

#include <array>
#include <cstdio>

#include "narrate/core/error.hpp"
#include "narrate/core/fnv1a.hpp"

namespace narrate::language {
namespace {

constexpr std::string_view kAlphabet =
    "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

// The 6-bit value of each base64 character; -1 for any other byte.
constexpr std::array<int, 256> decoding_table() {
  std::array<int, 256> t{};
  t.fill(-1);
  for (std::size_t i = 0; i < kAlphabet.size(); ++i)
    t[static_cast<unsigned char>(kAlphabet[i])] = static_cast<int>(i);
  return t;
}

}  // namespace

std::string base64_encode(std::span<const std::uint8_t> bytes) {
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 3 <= bytes.size(); i += 3) {
    const std::uint32_t v = (bytes[i] << 16) | (bytes[i + 1] << 8) | bytes[i + 2];
    for (int shift = 18; shift >= 0; shift -= 6) out += kAlphabet[(v >> shift) & 63];
  }
  const std::size_t rest = bytes.size() - i;
  if (rest > 0) {
    const std::uint32_t v = (bytes[i] << 16) | (rest == 2 ? bytes[i + 1] << 8 : 0);
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += rest == 2 ? kAlphabet[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

std::vector<std::uint8_t> base64_decode(std::string_view text) {
  static constexpr std::array<int, 256> kValue = decoding_table();
  if (text.size() % 4 != 0)
    throw InputError("base64: the length " + std::to_string(text.size()) +
                     " is not a multiple of 4");
  std::vector<std::uint8_t> out;
  out.reserve(text.size() / 4 * 3);
  for (std::size_t i = 0; i < text.size(); i += 4) {
    const bool last = i + 4 == text.size();
    const int pad = last ? (text[i + 3] == '=') + (text[i + 2] == '=') : 0;
    std::uint32_t v = 0;
    for (std::size_t k = 0; k < 4; ++k) {
      const int d = k >= 4 - static_cast<std::size_t>(pad)
                        ? 0
                        : kValue[static_cast<unsigned char>(text[i + k])];
      if (d < 0)
        throw InputError("base64: character " + std::to_string(i + k) + " ('" +
                         std::string(1, text[i + k]) + "') is not base64");
      v = (v << 6) | static_cast<std::uint32_t>(d);
    }
    out.push_back(static_cast<std::uint8_t>(v >> 16));
    if (pad < 2) out.push_back(static_cast<std::uint8_t>(v >> 8));
    if (pad < 1) out.push_back(static_cast<std::uint8_t>(v));
  }
  return out;
}

std::string data_url(const ChatImage& image) {
  return "data:" + image.mime_type + ";base64," + base64_encode(image.bytes);
}

ImageDigest digest(const ChatImage& image) {
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(fnv1a64(image.bytes)));
  return {image.mime_type, image.bytes.size(), hex};
}

std::string describe(const ImageDigest& d) {
  return d.mime_type + ", " + std::to_string(d.size) + " bytes, fnv1a64 " + d.fnv1a64;
}

}  // namespace narrate::language
