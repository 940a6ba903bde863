// The MCAP writer: records go to the file descriptor as they are made (no user-space buffer);
// messages gather in the open chunk. The data section's CRC runs over every byte written before
// DataEnd, the magic included (as the official writers compute it).

#include <fcntl.h>
#include <unistd.h>
#include <zstd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <utility>

#include "crc32.hpp"
#include "narrate/core/error.hpp"
#include "narrate/mcap/mcap.hpp"
#include "records.hpp"

namespace narrate::mcap {

using detail::Out;

namespace {

struct ChunkIndexEntry {
  std::uint64_t start_time = 0, end_time = 0, offset = 0, length = 0;
  std::map<std::uint16_t, std::uint64_t> message_index_offsets;
  std::uint64_t message_index_length = 0, compressed_size = 0, uncompressed_size = 0;
};

struct MetadataIndexEntry {
  std::uint64_t offset = 0, length = 0;
  std::string name;
};

void schema_record(Out& o, const Schema& s) {
  const std::size_t at = o.begin_record(detail::kSchema);
  o.u16(s.id);
  o.str(s.name);
  o.str(s.encoding);
  o.str(s.data);  // uint32 length-prefixed bytes: the same layout as a string
  o.end_record(at);
}

void channel_record(Out& o, const Channel& c) {
  const std::size_t at = o.begin_record(detail::kChannel);
  o.u16(c.id);
  o.u16(c.schema_id);
  o.str(c.topic);
  o.str(c.message_encoding);
  o.map(c.metadata);
  o.end_record(at);
}

}  // namespace

struct Writer::Impl {
  std::string path;
  WriterOptions options;
  int fd = -1;
  bool closed = false, broken = false;
  std::uint64_t position = 0;   // bytes written
  std::uint32_t data_crc = 0;   // of every byte written so far (all of them are data section)
  std::vector<Schema> schemas;  // index id - 1
  std::vector<Channel> channels;
  std::vector<ChunkIndexEntry> chunk_indexes;
  std::vector<MetadataIndexEntry> metadata_indexes;
  // Statistics.
  std::uint64_t message_count = 0, start_time = 0, end_time = 0;
  std::map<std::uint16_t, std::uint64_t> channel_counts;
  // The open chunk: its records (uncompressed), times and per-channel (log time, offset) index.
  Out chunk;
  std::uint64_t chunk_start = 0, chunk_end = 0;
  std::map<std::uint16_t, std::vector<std::pair<std::uint64_t, std::uint64_t>>> chunk_index;
  ZSTD_CCtx* zstd = nullptr;
  std::vector<std::uint8_t> compressed;

  ~Impl() {
    if (zstd != nullptr) ZSTD_freeCCtx(zstd);
    if (fd >= 0) ::close(fd);
  }

  [[noreturn]] void fail(const std::string& what, int err) {
    broken = true;
    throw InputError("mcap: " + path + ": " + what + ": " + std::strerror(err));
  }

  void usable(const char* call) const {
    if (closed) throw std::logic_error(std::string("mcap::Writer::") + call + " after close()");
    if (broken)
      throw InputError("mcap: " + path + ": the writer broke on an earlier write; " + call +
                       " refused");
  }

  void put(const std::uint8_t* p, std::size_t n, bool data_section) {
    while (n > 0) {
      const ssize_t w = ::write(fd, p, n);
      if (w < 0) {
        if (errno == EINTR) continue;
        fail("write failed", errno);
      }
      if (data_section) data_crc = crc32(data_crc, p, static_cast<std::size_t>(w));
      p += w;
      n -= static_cast<std::size_t>(w);
      position += static_cast<std::uint64_t>(w);
    }
  }
  void put(const Out& o, bool data_section = true) { put(o.bytes.data(), o.size(), data_section); }

  void write_chunk() {
    if (chunk_index.empty()) return;
    const std::vector<std::uint8_t>& records = chunk.bytes;
    const std::uint32_t records_crc = crc32(0, records.data(), records.size());
    const std::uint8_t* stored = records.data();
    std::size_t stored_size = records.size();
    const bool zstd_chunk = options.compression == Compression::Zstd;
    if (zstd_chunk) {
      if (zstd == nullptr && (zstd = ZSTD_createCCtx()) == nullptr) throw std::bad_alloc();
      compressed.resize(ZSTD_compressBound(records.size()));
      const std::size_t n = ZSTD_compressCCtx(zstd, compressed.data(), compressed.size(),
                                              records.data(), records.size(), ZSTD_CLEVEL_DEFAULT);
      if (ZSTD_isError(n))
        throw std::runtime_error(std::string("mcap: zstd: ") + ZSTD_getErrorName(n));
      stored = compressed.data();
      stored_size = n;
    }
    ChunkIndexEntry entry;
    entry.start_time = chunk_start;
    entry.end_time = chunk_end;
    entry.offset = position;
    entry.compressed_size = stored_size;
    entry.uncompressed_size = records.size();

    Out head;
    const std::size_t at = head.begin_record(detail::kChunk);
    head.u64(chunk_start);
    head.u64(chunk_end);
    head.u64(records.size());
    head.u32(records_crc);
    head.str(zstd_chunk ? "zstd" : "");
    head.u64(stored_size);
    head.end_record(at);
    // The content length counts the records that follow the head.
    const std::uint64_t content = head.size() - detail::kRecordPrefix + stored_size;
    for (int i = 0; i < 8; ++i) head.bytes[1 + i] = static_cast<std::uint8_t>(content >> (8 * i));
    entry.length = detail::kRecordPrefix + content;

    // One Message Index per channel in the chunk, entries in log time order.
    Out indexes;
    const std::uint64_t indexes_start = position + entry.length;
    for (auto& [channel, list] : chunk_index) {
      std::stable_sort(list.begin(), list.end(),
                       [](const auto& a, const auto& b) { return a.first < b.first; });
      entry.message_index_offsets[channel] = indexes_start + indexes.size();
      const std::size_t r = indexes.begin_record(detail::kMessageIndex);
      indexes.u16(channel);
      const std::size_t array = indexes.begin_u32();
      for (const auto& [log_time, offset] : list) {
        indexes.u64(log_time);
        indexes.u64(offset);
      }
      indexes.end_u32(array);
      indexes.end_record(r);
    }
    entry.message_index_length = indexes.size();

    put(head);
    put(stored, stored_size, true);
    put(indexes);
    chunk_indexes.push_back(std::move(entry));
    chunk.clear();
    chunk_index.clear();
    chunk_start = chunk_end = 0;
  }

  void finish() {
    write_chunk();
    Out end;
    std::size_t at = end.begin_record(detail::kDataEnd);
    end.u32(data_crc);
    end.end_record(at);
    put(end, false);

    // The summary, grouped by opcode, each group's place kept for its Summary Offset.
    const std::uint64_t summary_start = position;
    Out s;
    std::vector<std::pair<std::uint8_t, std::pair<std::uint64_t, std::uint64_t>>> groups;
    auto group = [&](std::uint8_t op, std::size_t from) {
      if (s.size() > from) groups.push_back({op, {summary_start + from, s.size() - from}});
    };
    std::size_t from = s.size();
    for (const Schema& x : schemas) schema_record(s, x);
    group(detail::kSchema, from);
    from = s.size();
    for (const Channel& x : channels) channel_record(s, x);
    group(detail::kChannel, from);
    from = s.size();
    at = s.begin_record(detail::kStatistics);
    s.u64(message_count);
    s.u16(static_cast<std::uint16_t>(schemas.size()));
    s.u32(static_cast<std::uint32_t>(channels.size()));
    s.u32(0);  // attachments
    s.u32(static_cast<std::uint32_t>(metadata_indexes.size()));
    s.u32(static_cast<std::uint32_t>(chunk_indexes.size()));
    s.u64(start_time);
    s.u64(end_time);
    s.map(channel_counts);
    s.end_record(at);
    group(detail::kStatistics, from);
    from = s.size();
    for (const ChunkIndexEntry& c : chunk_indexes) {
      at = s.begin_record(detail::kChunkIndex);
      s.u64(c.start_time);
      s.u64(c.end_time);
      s.u64(c.offset);
      s.u64(c.length);
      s.map(c.message_index_offsets);
      s.u64(c.message_index_length);
      s.str(options.compression == Compression::Zstd ? "zstd" : "");
      s.u64(c.compressed_size);
      s.u64(c.uncompressed_size);
      s.end_record(at);
    }
    group(detail::kChunkIndex, from);
    from = s.size();
    for (const MetadataIndexEntry& m : metadata_indexes) {
      at = s.begin_record(detail::kMetadataIndex);
      s.u64(m.offset);
      s.u64(m.length);
      s.str(m.name);
      s.end_record(at);
    }
    group(detail::kMetadataIndex, from);

    const std::uint64_t summary_offset_start = summary_start + s.size();
    for (const auto& [op, place] : groups) {
      at = s.begin_record(detail::kSummaryOffset);
      s.u8(op);
      s.u64(place.first);
      s.u64(place.second);
      s.end_record(at);
    }
    // The footer's length is written out first: the summary CRC covers the summary through
    // the footer's summary_offset_start field, its opcode and length included.
    s.u8(detail::kFooter);
    s.u64(8 + 8 + 4);
    s.u64(summary_start);
    s.u64(summary_offset_start);
    s.u32(crc32(0, s.bytes.data(), s.size()));
    s.raw(detail::kMagic, sizeof detail::kMagic);
    put(s, false);
  }
};

Writer::Writer(const std::string& path, WriterOptions options) : impl_(std::make_unique<Impl>()) {
  impl_->path = path;
  impl_->options = std::move(options);
  // O_EXCL: an existing file (or a link to one) is never opened, let alone overwritten.
  impl_->fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (impl_->fd < 0) {
    const int err = errno;
    if (err == EEXIST) throw InputError("mcap: " + path + " exists; a bag is never overwritten");
    throw InputError("mcap: cannot create " + path + ": " + std::strerror(err));
  }
  Out o;
  o.raw(detail::kMagic, sizeof detail::kMagic);
  const std::size_t at = o.begin_record(detail::kHeader);
  o.str(impl_->options.profile);
  o.str(impl_->options.library);
  o.end_record(at);
  impl_->put(o);
}

Writer::Writer(Writer&& other) noexcept = default;

Writer::~Writer() {
  if (!impl_) return;
  try {
    close();
  } catch (...) {  // a destructor never throws; the file stays as far as it got
  }
}

std::uint16_t Writer::add_schema(const std::string& name, const std::string& encoding,
                                 const std::string& data) {
  Impl& w = *impl_;
  w.usable("add_schema");
  if (w.schemas.size() >= UINT16_MAX) throw std::length_error("mcap: 65535 schemas already");
  Schema s{static_cast<std::uint16_t>(w.schemas.size() + 1), name, encoding, data};
  Out o;
  schema_record(o, s);
  w.put(o);
  w.schemas.push_back(std::move(s));
  return w.schemas.back().id;
}

std::uint16_t Writer::add_channel(std::uint16_t schema_id, const std::string& topic,
                                  const std::string& message_encoding,
                                  const std::map<std::string, std::string>& metadata) {
  Impl& w = *impl_;
  w.usable("add_channel");
  if (schema_id > w.schemas.size())
    throw std::invalid_argument("mcap: channel " + topic + ": no schema " +
                                std::to_string(schema_id));
  if (w.channels.size() >= UINT16_MAX) throw std::length_error("mcap: 65535 channels already");
  Channel c{static_cast<std::uint16_t>(w.channels.size() + 1), schema_id, topic, message_encoding,
            metadata};
  Out o;
  channel_record(o, c);
  w.put(o);
  w.channels.push_back(std::move(c));
  w.channel_counts[w.channels.back().id] = 0;
  return w.channels.back().id;
}

void Writer::add_metadata(const std::string& name,
                          const std::map<std::string, std::string>& values) {
  Impl& w = *impl_;
  w.usable("add_metadata");
  Out o;
  const std::size_t at = o.begin_record(detail::kMetadata);
  o.str(name);
  o.map(values);
  o.end_record(at);
  const std::uint64_t offset = w.position;
  w.put(o);
  w.metadata_indexes.push_back({offset, o.size(), name});
}

void Writer::write(const Message& m) {
  Impl& w = *impl_;
  w.usable("write");
  if (m.channel_id == 0 || m.channel_id > w.channels.size())
    throw std::invalid_argument("mcap: a message on unknown channel " +
                                std::to_string(m.channel_id));
  if (w.chunk_index.empty()) {
    w.chunk_start = w.chunk_end = m.log_time;
  } else {
    w.chunk_start = std::min(w.chunk_start, m.log_time);
    w.chunk_end = std::max(w.chunk_end, m.log_time);
  }
  w.chunk_index[m.channel_id].push_back({m.log_time, w.chunk.size()});
  const std::size_t at = w.chunk.begin_record(detail::kMessage);
  w.chunk.u16(m.channel_id);
  w.chunk.u32(m.sequence);
  w.chunk.u64(m.log_time);
  w.chunk.u64(m.publish_time);
  w.chunk.raw(m.data.data(), m.data.size());
  w.chunk.end_record(at);
  if (w.message_count == 0) {
    w.start_time = w.end_time = m.log_time;
  } else {
    w.start_time = std::min(w.start_time, m.log_time);
    w.end_time = std::max(w.end_time, m.log_time);
  }
  ++w.message_count;
  ++w.channel_counts[m.channel_id];
  if (w.chunk.size() >= w.options.chunk_size) w.write_chunk();
}

void Writer::flush() {
  Impl& w = *impl_;
  w.usable("flush");
  w.write_chunk();
}

void Writer::close() {
  Impl& w = *impl_;
  if (w.closed) return;
  if (w.broken) {
    w.closed = true;
    ::close(std::exchange(w.fd, -1));
    return;
  }
  try {
    w.finish();
  } catch (...) {
    w.closed = true;
    ::close(std::exchange(w.fd, -1));
    throw;
  }
  w.closed = true;
  if (::close(std::exchange(w.fd, -1)) != 0) w.fail("close failed", errno);
}

std::uint64_t Writer::messages() const { return impl_->message_count; }

}  // namespace narrate::mcap
