// The MCAP reader: the file record by record from the start, every record checked against what
// came before it (ids, chunk CRCs, message indexes, the data section's CRC) and the summary
// against the data. The first record that does not hold up ends the reading: a Problem names
// where it starts.

#include <sys/stat.h>
#include <zstd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <memory>
#include <new>
#include <optional>
#include <utility>

#include "crc32.hpp"
#include "narrate/core/error.hpp"
#include "narrate/mcap/mcap.hpp"
#include "records.hpp"

namespace narrate::mcap {

using detail::Broken;
using detail::In;

std::string to_string(const Problem& problem) {
  return "offset " + std::to_string(problem.offset) + ": " + problem.what;
}

namespace {

using FilePtr = std::unique_ptr<std::FILE, int (*)(std::FILE*)>;

FilePtr open_file(const std::string& path) {
  FilePtr f(std::fopen(path.c_str(), "rb"), &std::fclose);
  if (!f) throw InputError("mcap: cannot open " + path + ": " + std::strerror(errno));
  return f;
}

// A problem found while reading: ends the reading.
struct Stop {
  Problem problem;
};

[[noreturn]] void stop(std::uint64_t offset, std::string what) {
  throw Stop{{offset, std::move(what)}};
}

std::string num(std::uint64_t v) { return std::to_string(v); }

std::string hex(std::uint32_t v) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "0x%08x", v);
  return buf;
}

bool same(const Schema& a, const Schema& b) {
  return a.id == b.id && a.name == b.name && a.encoding == b.encoding && a.data == b.data;
}

bool same(const Channel& a, const Channel& b) {
  return a.id == b.id && a.schema_id == b.schema_id && a.topic == b.topic &&
         a.message_encoding == b.message_encoding && a.metadata == b.metadata;
}

Schema parse_schema(In& in) {
  Schema s;
  s.id = in.u16("id");
  s.name = in.str("name");
  s.encoding = in.str("encoding");
  s.data = in.str("data");
  return s;
}

Channel parse_channel(In& in) {
  Channel c;
  c.id = in.u16("id");
  c.schema_id = in.u16("schema_id");
  c.topic = in.str("topic");
  c.message_encoding = in.str("message_encoding");
  c.metadata = in.string_map("metadata");
  return c;
}

// A chunk as read, for its message indexes and for the summary's chunk index.
struct ChunkSeen {
  std::uint64_t offset = 0, length = 0, start_time = 0, end_time = 0;
  std::uint64_t compressed_size = 0, uncompressed_size = 0;
  std::string compression;
  // Message records in the chunk: offset in the records -> (channel, log time).
  std::map<std::uint64_t, std::pair<std::uint16_t, std::uint64_t>> messages;
  std::map<std::uint16_t, std::uint64_t> per_channel;
  // Message Index records after it: channel -> file offset; and their total length.
  std::map<std::uint16_t, std::uint64_t> index_offsets;
  std::uint64_t index_length = 0;
};

struct Place {
  std::uint64_t offset = 0, length = 0;
};

class Parser {
 public:
  Parser(std::FILE* f, std::uint64_t size, bool with_messages, Contents& out)
      : f_(f), size_(size), with_messages_(with_messages), out_(out) {}

  void run() {
    std::uint64_t at = sizeof detail::kMagic;
    data_crc_ = crc32(0, detail::kMagic, sizeof detail::kMagic);
    bool first = true;
    for (;;) {
      if (at == size_)
        stop(at, "the file ends after " + num(size_) +
                     " bytes without a footer (it was not closed: cut off, or its writer killed)");
      const std::uint64_t left = size_ - at;
      if (left < detail::kRecordPrefix) {
        std::uint8_t op = 0;
        read_at(at, &op, 1);
        stop(at, detail::op_name(op) + ": truncated (opcode and length need 9 bytes, " + num(left) +
                     " left)");
      }
      std::uint8_t prefix[detail::kRecordPrefix];
      read_at(at, prefix, sizeof prefix);
      const std::uint8_t op = prefix[0];
      const std::uint64_t length = detail::load_le(prefix + 1, 8);
      const std::string name = detail::op_name(op);
      if (length > left - detail::kRecordPrefix)
        stop(at, name + ": truncated (record says " + num(length) + " bytes, " +
                     num(left - detail::kRecordPrefix) + " left)");
      try {
        content_.resize(static_cast<std::size_t>(length));
      } catch (const std::bad_alloc&) {
        stop(at, name + ": no memory for its " + num(length) + " bytes");
      }
      read_at(at + detail::kRecordPrefix, content_.data(), content_.size());
      if (first && op != detail::kHeader)
        stop(at, "header: missing (the first record is a " + name + ")");
      first = false;
      In in(content_.data(), content_.size());
      const std::uint64_t end = at + detail::kRecordPrefix + length;
      bool footer = false;
      const bool summary = in_summary_;  // DataEnd ends the data section, and belongs to it
      try {
        if (summary)
          footer = summary_record(op, at, in);
        else
          footer = data_record(op, at, in);
      } catch (const Broken& e) {
        stop(at, name + ": " + e.what());
      }
      if (!summary) {
        data_crc_ = crc32(data_crc_, prefix, sizeof prefix);
        data_crc_ = crc32(data_crc_, content_.data(), content_.size());
      } else if (!footer) {
        summary_crc_ = crc32(summary_crc_, prefix, sizeof prefix);
        summary_crc_ = crc32(summary_crc_, content_.data(), content_.size());
      }
      if (footer) {
        trailing_magic(end);
        check_summary();
        out_.summary = footer_.summary_start != 0;
        return;
      }
      last_op_ = op;
      at = end;
    }
  }

 private:
  struct FooterSeen {
    std::uint64_t summary_start = 0, summary_offset_start = 0;
  };

  void read_at(std::uint64_t offset, void* buf, std::size_t n) {
    if (n == 0) return;
    if (fseeko(f_, static_cast<off_t>(offset), SEEK_SET) != 0 || std::fread(buf, 1, n, f_) != n)
      stop(offset, std::string("read failed: ") + std::strerror(errno));
  }

  // The data section. Returns true at a footer.
  bool data_record(std::uint8_t op, std::uint64_t at, In& in) {
    const bool after_chunk = last_op_ == detail::kChunk || last_op_ == detail::kMessageIndex;
    switch (op) {
      case detail::kHeader:
        if (last_op_ != 0) stop(at, "header: a second one");
        out_.profile = in.str("profile");
        out_.library = in.str("library");
        return false;
      case detail::kSchema:
        add_schema(parse_schema(in), at);
        return false;
      case detail::kChannel:
        add_channel(parse_channel(in), at);
        return false;
      case detail::kMessage: {
        Message m = parse_message(in, at, "message");
        out_.messages.push_back(std::move(m));
        return false;
      }
      case detail::kChunk:
        chunk(at, in);
        return false;
      case detail::kMessageIndex:
        if (!after_chunk || chunks_.empty()) stop(at, "message index: not after a chunk");
        message_index(at, in);
        return false;
      case detail::kAttachment:
        ++attachments_;
        return false;
      case detail::kMetadata: {
        std::string name = in.str("name");
        out_.metadata[name] = in.string_map("metadata");
        metadata_.push_back({{at, detail::kRecordPrefix + content_.size()}, name});
        return false;
      }
      case detail::kDataEnd: {
        const std::uint32_t crc = in.u32("data_section_crc");
        if (crc != 0 && crc != data_crc_)
          stop(at, "data end: the data section's CRC is " + hex(data_crc_) + ", the record says " +
                       hex(crc));
        in_summary_ = true;
        return false;
      }
      case detail::kFooter:
        footer(at, in);
        return true;
      case detail::kChunkIndex:
      case detail::kAttachmentIndex:
      case detail::kStatistics:
      case detail::kMetadataIndex:
      case detail::kSummaryOffset:
        stop(at, detail::op_name(op) + ": not allowed in the data section (no data end before)");
      default:  // opcodes the spec reserves for later or for extensions: skipped
        return false;
    }
  }

  // The summary section (after DataEnd). Returns true at the footer.
  bool summary_record(std::uint8_t op, std::uint64_t at, In& in) {
    if (op == detail::kFooter) {
      footer(at, in);
      return true;
    }
    if (summary_first_ == 0) summary_first_ = at;
    const std::uint64_t length = detail::kRecordPrefix + content_.size();
    if (op == detail::kSummaryOffset) {
      if (summary_offset_first_ == 0) summary_offset_first_ = at;
    } else if (summary_offset_first_ != 0) {
      stop(at, detail::op_name(op) + ": after the summary offsets");
    }
    if (op != last_op_ && groups_.count(op) != 0)
      stop(at, detail::op_name(op) + ": the summary's records are not grouped by opcode");
    Place& g = groups_[op];
    if (g.length == 0) g.offset = at;
    g.length += length;
    switch (op) {
      case detail::kSchema:
        add_schema(parse_schema(in), at);
        break;
      case detail::kChannel:
        add_channel(parse_channel(in), at);
        break;
      case detail::kStatistics: {
        if (statistics_) stop(at, "statistics: a second one");
        Stats s;
        s.at = at;
        s.message_count = in.u64("message_count");
        s.schema_count = in.u16("schema_count");
        s.channel_count = in.u32("channel_count");
        s.attachment_count = in.u32("attachment_count");
        s.metadata_count = in.u32("metadata_count");
        s.chunk_count = in.u32("chunk_count");
        s.start_time = in.u64("message_start_time");
        s.end_time = in.u64("message_end_time");
        s.channel_counts = in.id_map("channel_message_counts");
        statistics_ = std::move(s);
        break;
      }
      case detail::kChunkIndex: {
        ChunkIndexSeen c;
        c.at = at;
        c.start_time = in.u64("message_start_time");
        c.end_time = in.u64("message_end_time");
        c.offset = in.u64("chunk_start_offset");
        c.length = in.u64("chunk_length");
        c.index_offsets = in.id_map("message_index_offsets");
        c.index_length = in.u64("message_index_length");
        c.compression = in.str("compression");
        c.compressed_size = in.u64("compressed_size");
        c.uncompressed_size = in.u64("uncompressed_size");
        chunk_indexes_.push_back(std::move(c));
        break;
      }
      case detail::kMetadataIndex: {
        MetadataSeen m;
        m.place.offset = in.u64("offset");
        m.place.length = in.u64("length");
        m.name = in.str("name");
        metadata_indexes_.push_back({at, std::move(m)});
        break;
      }
      case detail::kSummaryOffset: {
        const std::uint8_t group = in.u8("group_opcode");
        Place p;
        p.offset = in.u64("group_start");
        p.length = in.u64("group_length");
        summary_offsets_.push_back({at, {group, p}});
        break;
      }
      case detail::kAttachmentIndex:
        break;
      case detail::kHeader:
      case detail::kMessage:
      case detail::kChunk:
      case detail::kMessageIndex:
      case detail::kAttachment:
      case detail::kMetadata:
      case detail::kDataEnd:
        stop(at, detail::op_name(op) + ": not allowed in the summary section");
      default:
        break;
    }
    return false;
  }

  void add_schema(Schema s, std::uint64_t at) {
    if (s.id == 0) return;  // invalid by the spec; readers ignore it
    const auto known = schemas_.find(s.id);
    if (known != schemas_.end()) {
      if (!same(known->second, s))
        stop(at, "schema: id " + num(s.id) + " was defined before, differently");
      return;
    }
    schemas_[s.id] = s;
    staged_schemas_.push_back(std::move(s));
    if (!in_chunk_) commit_staged();
  }

  void add_channel(Channel c, std::uint64_t at) {
    if (c.schema_id != 0 && schemas_.count(c.schema_id) == 0)
      stop(at, "channel: " + c.topic + " (id " + num(c.id) + ") names unknown schema " +
                   num(c.schema_id));
    const auto known = channels_.find(c.id);
    if (known != channels_.end()) {
      if (!same(known->second, c))
        stop(at, "channel: id " + num(c.id) + " was defined before, differently");
      return;
    }
    channels_[c.id] = c;
    staged_channels_.push_back(std::move(c));
    if (!in_chunk_) commit_staged();
  }

  void commit_staged() {
    for (Schema& s : staged_schemas_) out_.schemas.push_back(std::move(s));
    for (Channel& c : staged_channels_) out_.channels.push_back(std::move(c));
    staged_schemas_.clear();
    staged_channels_.clear();
  }

  Message parse_message(In& in, std::uint64_t at, const std::string& where) {
    Message m;
    m.channel_id = in.u16("channel_id");
    m.sequence = in.u32("sequence");
    m.log_time = in.u64("log_time");
    m.publish_time = in.u64("publish_time");
    if (channels_.count(m.channel_id) == 0)
      stop(at, where + ": unknown channel " + num(m.channel_id));
    std::size_t n = 0;
    const std::uint8_t* data = in.rest(&n);
    if (with_messages_) m.data.assign(data, data + n);
    ++per_channel_[m.channel_id];
    return m;
  }

  void chunk(std::uint64_t at, In& in) {
    ChunkSeen c;
    c.offset = at;
    c.length = detail::kRecordPrefix + content_.size();
    c.start_time = in.u64("message_start_time");
    c.end_time = in.u64("message_end_time");
    c.uncompressed_size = in.u64("uncompressed_size");
    const std::uint32_t crc = in.u32("uncompressed_crc");
    c.compression = in.str("compression");
    const auto [stored, stored_size] = in.bytes64("records");
    c.compressed_size = stored_size;

    const std::uint8_t* records = stored;
    if (c.compression == "zstd") {
      const unsigned long long framed = ZSTD_getFrameContentSize(stored, stored_size);
      if (framed == ZSTD_CONTENTSIZE_ERROR) stop(at, "chunk: zstd: not a zstd frame");
      if (framed != ZSTD_CONTENTSIZE_UNKNOWN && framed != c.uncompressed_size)
        stop(at, "chunk: zstd: the frame holds " + num(framed) + " bytes, the chunk says " +
                     num(c.uncompressed_size));
      if (c.uncompressed_size > (std::uint64_t{1} << 34))
        stop(at, "chunk: uncompressed size " + num(c.uncompressed_size) + " is implausible");
      try {
        unpacked_.resize(static_cast<std::size_t>(c.uncompressed_size));
      } catch (const std::bad_alloc&) {
        stop(at, "chunk: no memory for " + num(c.uncompressed_size) + " uncompressed bytes");
      }
      if (!dctx_) dctx_.reset(ZSTD_createDCtx());
      if (!dctx_) stop(at, "chunk: zstd: no memory for a decompression context");
      const std::size_t n = ZSTD_decompressDCtx(dctx_.get(), unpacked_.data(), unpacked_.size(),
                                                stored, static_cast<std::size_t>(stored_size));
      if (ZSTD_isError(n)) stop(at, std::string("chunk: zstd: ") + ZSTD_getErrorName(n));
      if (n != c.uncompressed_size)
        stop(at, "chunk: zstd: the frame holds " + num(n) + " bytes, the chunk says " +
                     num(c.uncompressed_size));
      records = unpacked_.data();
    } else if (c.compression.empty()) {
      if (stored_size != c.uncompressed_size)
        stop(at, "chunk: uncompressed, but it holds " + num(stored_size) + " bytes and says " +
                     num(c.uncompressed_size));
    } else {
      stop(at, "chunk: compression \"" + c.compression + "\" is not supported (zstd or none)");
    }
    const std::size_t size = static_cast<std::size_t>(c.uncompressed_size);
    if (crc != 0) {
      const std::uint32_t computed = crc32(0, records, size);
      if (computed != crc)
        stop(at, "chunk: CRC mismatch (the records' CRC is " + hex(computed) + ", the chunk says " +
                     hex(crc) + ")");
    }

    // The records inside: schemas, channels, messages. None of them is kept if one is broken.
    std::vector<Message> messages;
    in_chunk_ = true;
    std::uint64_t pos = 0;
    while (pos < size) {
      const std::string where = "chunk: the record at " + num(pos) + " in it";
      if (size - pos < detail::kRecordPrefix)
        stop(at, where + ": truncated (" + num(size - pos) + " bytes left)");
      const std::uint8_t op = records[pos];
      const std::uint64_t length = detail::load_le(records + pos + 1, 8);
      if (length > size - pos - detail::kRecordPrefix)
        stop(at, where + ": " + detail::op_name(op) + ": truncated (record says " + num(length) +
                     " bytes, " + num(size - pos - detail::kRecordPrefix) + " left)");
      In r(records + pos + detail::kRecordPrefix, static_cast<std::size_t>(length));
      try {
        switch (op) {
          case detail::kSchema:
            add_schema(parse_schema(r), at);
            break;
          case detail::kChannel:
            add_channel(parse_channel(r), at);
            break;
          case detail::kMessage: {
            Message m = parse_message(r, at, where + ": message");
            c.messages[pos] = {m.channel_id, m.log_time};
            ++c.per_channel[m.channel_id];
            messages.push_back(std::move(m));
            break;
          }
          default:
            if (op <= detail::kDataEnd)
              stop(at, where + ": a " + detail::op_name(op) + " is not allowed in a chunk");
            break;
        }
      } catch (const Broken& e) {
        stop(at, where + ": " + detail::op_name(op) + ": " + e.what());
      }
      pos += detail::kRecordPrefix + length;
    }
    in_chunk_ = false;
    commit_staged();
    for (Message& m : messages) out_.messages.push_back(std::move(m));
    if (out_.chunks == 0)
      out_.compression = c.compression;
    else if (out_.compression != c.compression)
      out_.compression = "mixed";
    chunks_.push_back(std::move(c));
    ++out_.chunks;
  }

  void message_index(std::uint64_t at, In& in) {
    ChunkSeen& c = chunks_.back();
    const std::uint16_t channel = in.u16("channel_id");
    In entries = in.sub("records");
    std::uint64_t count = 0;
    while (!entries.done()) {
      const std::uint64_t log_time = entries.u64("records");
      const std::uint64_t offset = entries.u64("records");
      const auto m = c.messages.find(offset);
      if (m == c.messages.end() || m->second.first != channel || m->second.second != log_time)
        stop(at, "message index: channel " + num(channel) + ": no message of it at " + num(offset) +
                     " with log time " + num(log_time) + " in the chunk at " + num(c.offset));
      ++count;
    }
    if (c.index_offsets.count(channel) != 0)
      stop(at, "message index: a second one for channel " + num(channel) + " after the chunk at " +
                   num(c.offset));
    const auto n = c.per_channel.find(channel);
    if (count != (n == c.per_channel.end() ? 0 : n->second))
      stop(at, "message index: channel " + num(channel) + " has " + num(count) +
                   " entries, the chunk at " + num(c.offset) + " holds " +
                   num(n == c.per_channel.end() ? 0 : n->second) + " of its messages");
    c.index_offsets[channel] = at;
    c.index_length += detail::kRecordPrefix + content_.size();
  }

  void footer(std::uint64_t at, In& in) {
    footer_.summary_start = in.u64("summary_start");
    footer_.summary_offset_start = in.u64("summary_offset_start");
    const std::uint32_t crc = in.u32("summary_crc");
    const std::uint64_t expected_start = in_summary_ ? summary_first_ : 0;
    if (footer_.summary_start != expected_start)
      stop(at, "footer: summary_start is " + num(footer_.summary_start) +
                   ", the summary starts at " + num(expected_start));
    if (footer_.summary_offset_start != summary_offset_first_)
      stop(at, "footer: summary_offset_start is " + num(footer_.summary_offset_start) +
                   ", the summary offsets start at " + num(summary_offset_first_));
    if (crc != 0) {
      // Through the footer's summary_offset_start field.
      std::uint8_t head[detail::kRecordPrefix + 16];
      read_at(at, head, sizeof head);
      const std::uint32_t full = crc32(summary_crc_, head, sizeof head);
      if (full != crc)
        stop(at, "footer: the summary's CRC is " + hex(full) + ", the footer says " + hex(crc));
    }
  }

  void trailing_magic(std::uint64_t end) {
    const std::uint64_t left = size_ - end;
    if (left < sizeof detail::kMagic)
      stop(end, "magic: truncated (the trailing magic needs 8 bytes, " + num(left) + " left)");
    std::uint8_t magic[sizeof detail::kMagic];
    read_at(end, magic, sizeof magic);
    if (std::memcmp(magic, detail::kMagic, sizeof magic) != 0)
      stop(end, "magic: the trailing magic is wrong");
    if (left > sizeof detail::kMagic)
      stop(end + sizeof magic, num(left - sizeof magic) + " bytes after the trailing magic");
  }

  // The summary against the data read before it.
  void check_summary() {
    if (statistics_) {
      const Stats& s = *statistics_;
      auto must = [&](bool ok, const std::string& what) {
        if (!ok) stop(s.at, "statistics: " + what);
      };
      std::uint64_t start = 0, end = 0;
      for (std::size_t i = 0; i < out_.messages.size(); ++i) {
        const std::uint64_t t = out_.messages[i].log_time;
        start = i == 0 ? t : std::min(start, t);
        end = i == 0 ? t : std::max(end, t);
      }
      must(s.message_count == out_.messages.size(), "message_count " + num(s.message_count) +
                                                        ", the file holds " +
                                                        num(out_.messages.size()));
      must(s.schema_count == schemas_.size(),
           "schema_count " + num(s.schema_count) + ", the file holds " + num(schemas_.size()));
      must(s.channel_count == channels_.size(),
           "channel_count " + num(s.channel_count) + ", the file holds " + num(channels_.size()));
      must(s.attachment_count == attachments_,
           "attachment_count " + num(s.attachment_count) + ", the file holds " + num(attachments_));
      must(s.metadata_count == metadata_.size(),
           "metadata_count " + num(s.metadata_count) + ", the file holds " + num(metadata_.size()));
      must(s.chunk_count == chunks_.size(),
           "chunk_count " + num(s.chunk_count) + ", the file holds " + num(chunks_.size()));
      if (!out_.messages.empty())
        must(s.start_time == start && s.end_time == end,
             "message times " + num(s.start_time) + ".." + num(s.end_time) + ", the messages' " +
                 num(start) + ".." + num(end));
      for (const auto& [channel, count] : s.channel_counts) {
        const auto seen = per_channel_.find(channel);
        const std::uint64_t n = seen == per_channel_.end() ? 0 : seen->second;
        must(count == n, "channel " + num(channel) + " has " + num(count) +
                             " messages, the file holds " + num(n));
      }
    }
    if (!chunk_indexes_.empty()) {
      std::map<std::uint64_t, const ChunkSeen*> by_offset;
      for (const ChunkSeen& c : chunks_) by_offset[c.offset] = &c;
      for (const ChunkIndexSeen& i : chunk_indexes_) {
        const auto c = by_offset.find(i.offset);
        if (c == by_offset.end()) stop(i.at, "chunk index: no chunk at " + num(i.offset));
        const ChunkSeen& k = *c->second;
        if (i.length != k.length || i.compression != k.compression ||
            i.compressed_size != k.compressed_size || i.uncompressed_size != k.uncompressed_size ||
            i.start_time != k.start_time || i.end_time != k.end_time)
          stop(i.at, "chunk index: the chunk at " + num(i.offset) + " is not as it says");
        if (!i.index_offsets.empty() &&
            (i.index_offsets != k.index_offsets || i.index_length != k.index_length))
          stop(i.at, "chunk index: the message indexes after the chunk at " + num(i.offset) +
                         " are not where it says");
      }
    }
    for (const auto& [at, m] : metadata_indexes_) {
      bool found = false;
      for (const MetadataSeen& s : metadata_)
        found = found || (s.place.offset == m.place.offset && s.place.length == m.place.length &&
                          s.name == m.name);
      if (!found) stop(at, "metadata index: no metadata " + m.name + " at " + num(m.place.offset));
    }
    for (const auto& [at, so] : summary_offsets_) {
      const auto g = groups_.find(so.first);
      if (g == groups_.end() || g->second.offset != so.second.offset ||
          g->second.length != so.second.length)
        stop(at, "summary offset: the group of " + detail::op_name(so.first) +
                     " records is not where it says");
    }
  }

  struct Stats {
    std::uint64_t at = 0, message_count = 0, start_time = 0, end_time = 0;
    std::uint32_t schema_count = 0, channel_count = 0, attachment_count = 0, metadata_count = 0,
                  chunk_count = 0;
    std::map<std::uint16_t, std::uint64_t> channel_counts;
  };
  struct ChunkIndexSeen {
    std::uint64_t at = 0, start_time = 0, end_time = 0, offset = 0, length = 0;
    std::map<std::uint16_t, std::uint64_t> index_offsets;
    std::uint64_t index_length = 0, compressed_size = 0, uncompressed_size = 0;
    std::string compression;
  };
  struct MetadataSeen {
    Place place;
    std::string name;
  };

  std::FILE* f_;
  std::uint64_t size_;
  bool with_messages_;
  Contents& out_;
  std::vector<std::uint8_t> content_, unpacked_;
  struct DctxFree {
    void operator()(ZSTD_DCtx* d) const { ZSTD_freeDCtx(d); }
  };
  std::unique_ptr<ZSTD_DCtx, DctxFree> dctx_;

  std::uint8_t last_op_ = 0;
  bool in_summary_ = false, in_chunk_ = false;
  std::uint32_t data_crc_ = 0, summary_crc_ = 0;
  std::map<std::uint16_t, Schema> schemas_;
  std::map<std::uint16_t, Channel> channels_;
  std::vector<Schema> staged_schemas_;
  std::vector<Channel> staged_channels_;
  std::map<std::uint16_t, std::uint64_t> per_channel_;
  std::vector<ChunkSeen> chunks_;
  std::vector<MetadataSeen> metadata_;
  std::uint64_t attachments_ = 0;
  // The summary.
  std::uint64_t summary_first_ = 0, summary_offset_first_ = 0;
  std::map<std::uint8_t, Place> groups_;
  std::optional<Stats> statistics_;
  std::vector<ChunkIndexSeen> chunk_indexes_;
  std::vector<std::pair<std::uint64_t, MetadataSeen>> metadata_indexes_;
  std::vector<std::pair<std::uint64_t, std::pair<std::uint8_t, Place>>> summary_offsets_;
  FooterSeen footer_;
};

}  // namespace

bool is_mcap(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) return false;
  std::uint8_t magic[sizeof detail::kMagic];
  const bool yes = std::fread(magic, 1, sizeof magic, f) == sizeof magic &&
                   std::memcmp(magic, detail::kMagic, sizeof magic) == 0;
  std::fclose(f);
  return yes;
}

Contents read(const std::string& path, bool with_messages) {
  FilePtr f = open_file(path);
  struct stat st {};
  if (fstat(fileno(f.get()), &st) != 0)
    throw InputError("mcap: cannot read " + path + ": " + std::strerror(errno));
  if (!S_ISREG(st.st_mode)) throw InputError("mcap: " + path + " is not a regular file");
  const std::uint64_t size = static_cast<std::uint64_t>(st.st_size);
  if (size == 0) throw InputError("mcap: " + path + " is empty, not an MCAP file");
  std::uint8_t magic[sizeof detail::kMagic];
  const std::size_t n = std::fread(magic, 1, sizeof magic, f.get());
  if (n == 0 || std::memcmp(magic, detail::kMagic, n) != 0)
    throw InputError("mcap: " + path + " is not an MCAP file (it does not start with the magic)");
  Contents out;
  if (n < sizeof magic) {
    out.problems.push_back({0, "magic: truncated (the file has " + std::to_string(n) + " bytes)"});
    return out;
  }
  Parser parser(f.get(), size, with_messages, out);
  try {
    parser.run();
  } catch (const Stop& s) {
    out.summary = false;
    out.problems.push_back(s.problem);
  }
  return out;
}

}  // namespace narrate::mcap
