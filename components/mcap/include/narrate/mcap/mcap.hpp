#pragma once
// MCAP bags (https://mcap.dev/spec, major version 0): a writer and a reader of our own, written
// from the specification. The writer writes ROS 2 bags (profile "ros2", ros2msg schemas, CDR
// messages) that the official readers open; the reader reads any MCAP file record by record and
// says where the first broken record starts.
//
// The file the writer writes:
//   magic, Header, then as they come: Schema and Channel records (outside chunks, so a cut-off
//   file still has them before the messages that use them), Metadata records, and Chunk records
//   (the messages, zstd-compressed or not, with the CRC of the uncompressed records) each followed
//   by one Message Index per channel in it; DataEnd (with the data section's CRC); the summary
//   (Schemas, Channels, Statistics, Chunk Indexes, Metadata Indexes), one Summary Offset per
//   group; Footer (with the summary's CRC); magic.
//
// What a crash loses. Messages wait in memory in the open chunk until it holds chunk_size bytes
// (uncompressed); then the chunk and its indexes go to the file. Every record goes straight to
// the kernel (no user-space buffer), so a killed process (SIGKILL, a crash) loses only the open
// chunk: the messages since the last chunk was written or since the last flush(), whichever came
// later. Call flush() on a timer to make that bound time-based. A file that was not closed has
// no summary and no footer; read() gives back everything before the cut and names where it is.
// flush() does not fsync: a power failure can lose what the kernel had not written yet.
//
// Not thread-safe: one thread writes a Writer.

#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace narrate::mcap {

/// A message type's definition, as a Schema record holds it (ros2msg text for ROS 2 bags).
struct Schema {
  std::uint16_t id = 0;
  std::string name, encoding;
  std::string data;
};

/// A topic as a Channel record holds it.
struct Channel {
  std::uint16_t id = 0;
  std::uint16_t schema_id = 0;  // 0: no schema
  std::string topic, message_encoding;
  std::map<std::string, std::string> metadata;
};

/// One message: its channel, sequence, times (ns) and the payload (for ROS 2: CDR with its 4-byte
/// encapsulation header).
struct Message {
  std::uint16_t channel_id = 0;
  std::uint32_t sequence = 0;
  std::uint64_t log_time = 0, publish_time = 0;
  std::vector<std::uint8_t> data;
};

enum class Compression { None, Zstd };

struct WriterOptions {
  std::string profile = "ros2";
  std::string library = "narrate";
  Compression compression = Compression::Zstd;
  /// Uncompressed bytes of messages before a chunk is written out (0: one message a chunk).
  std::size_t chunk_size = 1u << 20;
};

/// Writes one new MCAP file. Schema and channel ids are given out from 1. When the file cannot
/// be written (the disk is full...) the call throws InputError naming the path; the writer is
/// then broken (later calls throw again) and its file cut off where the failure was.
class Writer {
 public:
  /// Creates the file and writes the magic and the Header. InputError naming the path if it
  /// exists (a bag is never overwritten) or cannot be created.
  explicit Writer(const std::string& path, WriterOptions options = {});
  /// Finishes the file (close()) if close() was not called; never throws.
  ~Writer();
  Writer(Writer&& other) noexcept;
  Writer& operator=(Writer&&) = delete;
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  /// Writes a Schema record now; returns its id.
  std::uint16_t add_schema(const std::string& name, const std::string& encoding,
                           const std::string& data);
  /// Writes a Channel record now; returns its id. schema_id 0 or one add_schema gave
  /// (std::invalid_argument otherwise).
  std::uint16_t add_channel(std::uint16_t schema_id, const std::string& topic,
                            const std::string& message_encoding,
                            const std::map<std::string, std::string>& metadata = {});
  /// Writes a Metadata record now (outside chunks).
  void add_metadata(const std::string& name, const std::map<std::string, std::string>& values);
  /// Puts the message into the open chunk; writes the chunk out when it is full.
  /// std::invalid_argument when the channel id is not one add_channel gave.
  void write(const Message& m);
  /// Writes the open chunk and its message indexes out: a kill after flush() loses nothing
  /// written before it.
  void flush();
  /// The last chunk, DataEnd, the summary, the summary offsets, the footer and the magic; then
  /// the file is closed. Calls after it (but close()) throw std::logic_error.
  void close();
  /// Messages written so far.
  std::uint64_t messages() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// A record that could not be read: where it starts (bytes from the start of the file) and what
/// is wrong.
struct Problem {
  std::uint64_t offset = 0;
  std::string what;
};

/// "offset 1234: chunk: truncated (record says 5000 bytes, 812 left)".
std::string to_string(const Problem& problem);

/// What a file holds, read record by record from the start.
struct Contents {
  std::string profile, library;
  std::vector<Schema> schemas;  // in file order
  std::vector<Channel> channels;
  std::vector<Message> messages;  // in file order (log_time order within our files)
  std::map<std::string, std::map<std::string, std::string>> metadata;
  bool summary = false;           // a summary section and footer were found intact (and they agree
                                  // with the data: statistics, chunk and metadata indexes)
  std::uint64_t chunks = 0;       // chunks read intact
  std::string compression;        // of those chunks: "zstd", "" (none), or "mixed"
  std::vector<Problem> problems;  // empty: the file is intact; else the first broken record
};

/// Whether the file starts with the MCAP magic.
bool is_mcap(const std::string& path);

/// Reads every record; stops at the first broken one (truncated record, bad CRC, bad zstd frame,
/// unknown schema/channel id, a summary that disagrees with the data), keeping everything before
/// it (nothing of a broken chunk). Checks chunk CRCs, message indexes, the data section's CRC and
/// the summary. with_messages false: messages keep their channel, sequence and times but no
/// data. InputError only when the file is missing, unreadable, empty or not MCAP at all (a file
/// of fewer than 8 bytes that are the magic's first is a cut-off MCAP: a problem at offset 0).
Contents read(const std::string& path, bool with_messages = true);

}  // namespace narrate::mcap
