#pragma once
// The MCAP serialization (spec "Serialization"): little-endian integers, uint32-length-prefixed
// strings, maps and arrays, records as <opcode u8><content length u64><content>. Out builds
// records, In takes them apart and throws Broken naming the field that does not fit.

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace narrate::mcap::detail {

inline constexpr std::uint8_t kMagic[8] = {0x89, 'M', 'C', 'A', 'P', 0x30, '\r', '\n'};
inline constexpr std::size_t kRecordPrefix = 9;  // opcode and content length

enum Op : std::uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kAttachment = 0x09,
  kAttachmentIndex = 0x0A,
  kStatistics = 0x0B,
  kMetadata = 0x0C,
  kMetadataIndex = 0x0D,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

/// The record's name in problems: "chunk", "message index", "record 0x81".
inline std::string op_name(std::uint8_t op) {
  static const char* const names[] = {nullptr,      "header",           "footer",
                                      "schema",     "channel",          "message",
                                      "chunk",      "message index",    "chunk index",
                                      "attachment", "attachment index", "statistics",
                                      "metadata",   "metadata index",   "summary offset",
                                      "data end"};
  if (op >= 1 && op <= 0x0F) return names[op];
  char buf[16];
  std::snprintf(buf, sizeof buf, "record 0x%02x", op);
  return buf;
}

/// Appends MCAP fields to a byte buffer.
class Out {
 public:
  std::vector<std::uint8_t> bytes;

  void u8(std::uint8_t v) { bytes.push_back(v); }
  void u16(std::uint16_t v) { le(v, 2); }
  void u32(std::uint32_t v) { le(v, 4); }
  void u64(std::uint64_t v) { le(v, 8); }
  void raw(const void* data, std::size_t n) {
    const auto* p = static_cast<const std::uint8_t*>(data);
    bytes.insert(bytes.end(), p, p + n);
  }
  void str(const std::string& s) {
    if (s.size() > UINT32_MAX) throw std::length_error("mcap: a string over 4 GiB");
    u32(static_cast<std::uint32_t>(s.size()));
    raw(s.data(), s.size());
  }
  void map(const std::map<std::string, std::string>& m) {
    const std::size_t at = begin_u32();
    for (const auto& [k, v] : m) {
      str(k);
      str(v);
    }
    end_u32(at);
  }
  void map(const std::map<std::uint16_t, std::uint64_t>& m) {
    const std::size_t at = begin_u32();
    for (const auto& [k, v] : m) {
      u16(k);
      u64(v);
    }
    end_u32(at);
  }
  /// Starts a record: the opcode and a content length end_record() fills in.
  std::size_t begin_record(std::uint8_t op) {
    const std::size_t at = bytes.size();
    u8(op);
    u64(0);
    return at;
  }
  void end_record(std::size_t at) { patch(at + 1, bytes.size() - at - kRecordPrefix, 8); }
  /// A uint32 byte length that end_u32() fills in (maps, arrays).
  std::size_t begin_u32() {
    const std::size_t at = bytes.size();
    u32(0);
    return at;
  }
  void end_u32(std::size_t at) {
    const std::size_t n = bytes.size() - at - 4;
    if (n > UINT32_MAX) throw std::length_error("mcap: a map or array over 4 GiB");
    patch(at, n, 4);
  }
  std::size_t size() const { return bytes.size(); }
  void clear() { bytes.clear(); }

 private:
  void le(std::uint64_t v, int n) {
    for (int i = 0; i < n; ++i) bytes.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
  }
  void patch(std::size_t at, std::uint64_t v, int n) {
    for (int i = 0; i < n; ++i) bytes[at + i] = static_cast<std::uint8_t>(v >> (8 * i));
  }
};

/// A field that does not fit in its record ("truncated (field topic says 90 bytes, 12 left)").
struct Broken : std::runtime_error {
  using std::runtime_error::runtime_error;
};

inline std::uint64_t load_le(const std::uint8_t* p, int n) {
  std::uint64_t v = 0;
  for (int i = 0; i < n; ++i) v |= std::uint64_t{p[i]} << (8 * i);
  return v;
}

/// Reads MCAP fields from a record's content; throws Broken when one runs past its end.
class In {
 public:
  In(const std::uint8_t* data, std::size_t size) : p_(data), n_(size) {}

  std::uint8_t u8(const char* field) { return static_cast<std::uint8_t>(fixed(field, 1)); }
  std::uint16_t u16(const char* field) { return static_cast<std::uint16_t>(fixed(field, 2)); }
  std::uint32_t u32(const char* field) { return static_cast<std::uint32_t>(fixed(field, 4)); }
  std::uint64_t u64(const char* field) { return fixed(field, 8); }
  std::string str(const char* field) {
    const std::uint32_t n = u32(field);
    const std::uint8_t* s = take(field, n);
    return std::string(reinterpret_cast<const char*>(s), n);
  }
  /// A uint64-length-prefixed byte field: where it starts and how long it is.
  std::pair<const std::uint8_t*, std::uint64_t> bytes64(const char* field) {
    const std::uint64_t n = u64(field);
    return {take(field, n), n};
  }
  std::map<std::string, std::string> string_map(const char* field) {
    In m = sub(field);
    std::map<std::string, std::string> out;
    while (!m.done()) {
      std::string k = m.str(field);
      out[std::move(k)] = m.str(field);
    }
    return out;
  }
  std::map<std::uint16_t, std::uint64_t> id_map(const char* field) {
    In m = sub(field);
    std::map<std::uint16_t, std::uint64_t> out;
    while (!m.done()) {
      const std::uint16_t k = m.u16(field);
      out[k] = m.u64(field);
    }
    return out;
  }
  /// A uint32-length-prefixed part (map, array) as a reader of its own.
  In sub(const char* field) {
    const std::uint32_t n = u32(field);
    return In(take(field, n), n);
  }
  const std::uint8_t* rest(std::size_t* size) {
    *size = n_ - at_;
    const std::uint8_t* r = p_ + at_;
    at_ = n_;
    return r;
  }
  bool done() const { return at_ == n_; }
  std::size_t left() const { return n_ - at_; }

 private:
  const std::uint8_t* take(const char* field, std::uint64_t n) {
    if (n > n_ - at_)
      throw Broken("truncated (field " + std::string(field) + " says " + std::to_string(n) +
                   " bytes, " + std::to_string(n_ - at_) + " left)");
    const std::uint8_t* r = p_ + at_;
    at_ += static_cast<std::size_t>(n);
    return r;
  }
  std::uint64_t fixed(const char* field, int n) {
    if (static_cast<std::size_t>(n) > n_ - at_)
      throw Broken("truncated (field " + std::string(field) + " needs " + std::to_string(n) +
                   " bytes, " + std::to_string(n_ - at_) + " left)");
    const std::uint64_t v = load_le(p_ + at_, n);
    at_ += static_cast<std::size_t>(n);
    return v;
  }

  const std::uint8_t* p_;
  std::size_t n_;
  std::size_t at_ = 0;
};

}  // namespace narrate::mcap::detail
