#pragma once
// CRC-32 as zlib and the MCAP spec compute it (IEEE 802.3, reflected polynomial 0xEDB88320).

#include <cstddef>
#include <cstdint>

namespace narrate::mcap {

/// The CRC of the bytes that crc (0 to start) covered followed by these: chaining like zlib's
/// crc32(), crc32(crc32(0, a), b) == crc32(0, a + b).
std::uint32_t crc32(std::uint32_t crc, const void* data, std::size_t size);

}  // namespace narrate::mcap
