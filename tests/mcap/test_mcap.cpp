// MCAP bags (components/mcap): what is written reads back field for field, compressed or not;
// paths are never overwritten; a file cut off anywhere (a killed recorder) or damaged gives back
// a prefix of its messages and names where it breaks; and the official readers (@mcap/core and
// the Foxglove ROS 2 libraries, tests/npm/read_mcap.mjs) read our ROS 2 bags as we wrote them.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <bit>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>

#include "crc32.hpp"
#include "narrate/core/error.hpp"
#include "narrate/mcap/mcap.hpp"

namespace narrate {
namespace {

using ::testing::HasSubstr;
namespace fs = std::filesystem;

static_assert(std::endian::native == std::endian::little, "the byte helpers below assume it");

std::string temp_path(const std::string& what) {
  const std::string p =
      ::testing::TempDir() + "test-mcap-" + what + "-" + std::to_string(getpid()) + ".mcap";
  fs::remove(p);
  return p;
}

std::vector<std::uint8_t> bytes_of(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

void put_file(const std::string& path, const std::vector<std::uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()),
            static_cast<std::streamsize>(bytes.size()));
}

// A copy of the file's first n bytes (what a recorder killed there leaves).
std::string cut_copy(const std::string& path, std::size_t n, const std::string& what) {
  std::vector<std::uint8_t> b = bytes_of(path);
  b.resize(std::min(n, b.size()));
  const std::string copy = temp_path(what);
  put_file(copy, b);
  return copy;
}

std::string problems_of(const mcap::Contents& c) {
  std::string s;
  for (const mcap::Problem& p : c.problems) s += mcap::to_string(p) + "\n";
  return s;
}

// The top-level records of a file, walked by their opcode and length only.
struct RecordAt {
  std::uint8_t op = 0;
  std::uint64_t offset = 0, length = 0;  // length: opcode and length prefix included
};

std::vector<RecordAt> records_of(const std::vector<std::uint8_t>& b) {
  std::vector<RecordAt> out;
  std::uint64_t at = 8;
  while (at + 9 <= b.size()) {
    std::uint64_t n = 0;
    std::memcpy(&n, b.data() + at + 1, 8);
    out.push_back({b[at], at, 9 + n});
    if (b[at] == 0x02) break;  // footer
    at += 9 + n;
  }
  return out;
}

std::vector<RecordAt> records_of(const std::vector<std::uint8_t>& b, std::uint8_t op) {
  std::vector<RecordAt> out;
  for (const RecordAt& r : records_of(b))
    if (r.op == op) out.push_back(r);
  return out;
}

// A message payload the round trip can tell apart: k's bytes, of a length that varies (0 too).
std::vector<std::uint8_t> payload(int k) {
  std::vector<std::uint8_t> d(static_cast<std::size_t>((k * 37) % 90));
  for (std::size_t i = 0; i < d.size(); ++i) d[i] = static_cast<std::uint8_t>(k * 7 + i);
  return d;
}

// What a test bag holds, as it was written.
struct Written {
  std::vector<mcap::Schema> schemas;
  std::vector<mcap::Channel> channels;
  std::vector<mcap::Message> messages;
  std::map<std::string, std::map<std::string, std::string>> metadata;
};

// Two schemas, three channels, n messages round-robin over them (times rising), two metadata.
Written write_sample(mcap::Writer& w, int n) {
  Written out;
  out.schemas.push_back({0, "narrate_test/msg/A", "ros2msg", "int32 a\n"});
  out.schemas.push_back({0, "narrate_test/msg/B", "ros2msg", std::string("float64 b\0x", 11)});
  for (mcap::Schema& s : out.schemas) s.id = w.add_schema(s.name, s.encoding, s.data);
  out.channels.push_back({0, out.schemas[0].id, "/a", "cdr", {{"offered_qos_profiles", "- x"}}});
  out.channels.push_back({0, out.schemas[1].id, "/b", "cdr", {}});
  out.channels.push_back({0, 0, "/no_schema", "json", {{"k", "v"}, {"k2", ""}}});
  for (mcap::Channel& c : out.channels)
    c.id = w.add_channel(c.schema_id, c.topic, c.message_encoding, c.metadata);
  out.metadata["run"] = {{"scene", "two_cubes"}, {"seed", "7"}};
  w.add_metadata("run", out.metadata["run"]);
  for (int k = 0; k < n; ++k) {
    mcap::Message m;
    m.channel_id = out.channels[static_cast<std::size_t>(k) % 3].id;
    m.sequence = static_cast<std::uint32_t>(1000 + k);
    m.log_time = 1'700'000'000'000'000'000ull + 1'000'000ull * static_cast<std::uint64_t>(k);
    m.publish_time = m.log_time - 17;
    m.data = payload(k);
    w.write(m);
    out.messages.push_back(m);
    if (k == n / 2) {
      out.metadata["half"] = {{"k", std::to_string(k)}};
      w.add_metadata("half", out.metadata["half"]);
    }
  }
  return out;
}

mcap::WriterOptions options_with(mcap::Compression c, std::size_t chunk_size) {
  mcap::WriterOptions o;
  o.compression = c;
  o.chunk_size = chunk_size;
  return o;
}

// Whether the messages read are the first of those written, field for field; names the first
// that differs.
::testing::AssertionResult is_prefix(const std::vector<mcap::Message>& read,
                                     const std::vector<mcap::Message>& written) {
  if (read.size() > written.size())
    return ::testing::AssertionFailure()
           << read.size() << " messages read, " << written.size() << " written";
  for (std::size_t i = 0; i < read.size(); ++i) {
    const mcap::Message &a = read[i], &b = written[i];
    if (a.channel_id != b.channel_id || a.sequence != b.sequence || a.log_time != b.log_time ||
        a.publish_time != b.publish_time || a.data != b.data)
      return ::testing::AssertionFailure() << "message " << i << " differs";
  }
  return ::testing::AssertionSuccess();
}

std::string name_of(const ::testing::TestParamInfo<mcap::Compression>& p) {
  return p.param == mcap::Compression::Zstd ? "Zstd" : "None";
}

TEST(Crc32, IsTheZlibCrcAndChains) {
  const std::string check = "123456789";
  EXPECT_EQ(mcap::crc32(0, check.data(), check.size()), 0xCBF43926u);
  EXPECT_EQ(mcap::crc32(0, nullptr, 0), 0u);
  // A long buffer against the bit-at-a-time definition, and chained in uneven pieces.
  std::vector<std::uint8_t> b(1000);
  for (std::size_t i = 0; i < b.size(); ++i) b[i] = static_cast<std::uint8_t>(i * 131 + 7);
  std::uint32_t c = 0xFFFFFFFFu;
  for (std::uint8_t x : b) {
    c ^= x;
    for (int k = 0; k < 8; ++k) c = (c & 1u) ? (c >> 1) ^ 0xEDB88320u : c >> 1;
  }
  const std::uint32_t whole = ~c;
  EXPECT_EQ(mcap::crc32(0, b.data(), b.size()), whole);
  const std::uint32_t part = mcap::crc32(0, b.data(), 13);
  EXPECT_EQ(mcap::crc32(part, b.data() + 13, b.size() - 13), whole);
}

class RoundTrip : public ::testing::TestWithParam<mcap::Compression> {};

TEST_P(RoundTrip, EveryFieldReadsBackAsWritten) {
  const std::string path = temp_path("roundtrip-" + name_of({GetParam(), 0}));
  Written in;
  {
    mcap::Writer w(path, options_with(GetParam(), 200));  // a chunk every few messages
    in = write_sample(w, 120);
    EXPECT_EQ(w.messages(), 120u);
    w.close();
  }
  const mcap::Contents c = mcap::read(path);
  EXPECT_TRUE(c.problems.empty()) << problems_of(c);
  EXPECT_TRUE(c.summary);
  EXPECT_EQ(c.profile, "ros2");
  EXPECT_EQ(c.library, "narrate");
  EXPECT_GT(c.chunks, 20u);
  EXPECT_EQ(records_of(bytes_of(path), 0x06).size(), c.chunks);
  EXPECT_EQ(c.compression, GetParam() == narrate::mcap::Compression::Zstd ? "zstd" : "");
  ASSERT_EQ(c.schemas.size(), in.schemas.size());
  for (std::size_t i = 0; i < in.schemas.size(); ++i) {
    EXPECT_EQ(c.schemas[i].id, in.schemas[i].id);
    EXPECT_EQ(c.schemas[i].name, in.schemas[i].name);
    EXPECT_EQ(c.schemas[i].encoding, in.schemas[i].encoding);
    EXPECT_EQ(c.schemas[i].data, in.schemas[i].data);
  }
  ASSERT_EQ(c.channels.size(), in.channels.size());
  for (std::size_t i = 0; i < in.channels.size(); ++i) {
    EXPECT_EQ(c.channels[i].id, in.channels[i].id);
    EXPECT_EQ(c.channels[i].schema_id, in.channels[i].schema_id);
    EXPECT_EQ(c.channels[i].topic, in.channels[i].topic);
    EXPECT_EQ(c.channels[i].message_encoding, in.channels[i].message_encoding);
    EXPECT_EQ(c.channels[i].metadata, in.channels[i].metadata);
  }
  ASSERT_EQ(c.messages.size(), in.messages.size());
  EXPECT_TRUE(is_prefix(c.messages, in.messages));
  EXPECT_EQ(c.metadata, in.metadata);

  // Without the payloads: the same messages, their data left out.
  const mcap::Contents bare = mcap::read(path, false);
  EXPECT_TRUE(bare.problems.empty()) << problems_of(bare);
  ASSERT_EQ(bare.messages.size(), in.messages.size());
  for (std::size_t i = 0; i < in.messages.size(); ++i) {
    EXPECT_EQ(bare.messages[i].log_time, in.messages[i].log_time);
    EXPECT_EQ(bare.messages[i].sequence, in.messages[i].sequence);
    EXPECT_TRUE(bare.messages[i].data.empty());
  }
}

INSTANTIATE_TEST_SUITE_P(Mcap, RoundTrip,
                         ::testing::Values(mcap::Compression::None, mcap::Compression::Zstd),
                         name_of);

TEST(Mcap, MessagesWaitInOneChunkUntilItIsFull) {
  const std::string path = temp_path("one-chunk");
  mcap::Writer w(path);  // 1 MiB chunks
  const Written in = write_sample(w, 50);
  w.close();
  const mcap::Contents c = mcap::read(path);
  EXPECT_TRUE(c.problems.empty()) << problems_of(c);
  EXPECT_EQ(c.chunks, 1u);
  EXPECT_EQ(c.messages.size(), 50u);
  // A compressed chunk of such payloads is smaller than they are.
  std::size_t raw = 0;
  for (const mcap::Message& m : in.messages) raw += m.data.size();
  EXPECT_LT(records_of(bytes_of(path), 0x06).at(0).length, raw);
}

TEST(Mcap, AnEmptyBagIsIntact) {
  const std::string path = temp_path("empty");
  mcap::Writer(path).close();
  const mcap::Contents c = mcap::read(path);
  EXPECT_TRUE(c.problems.empty()) << problems_of(c);
  EXPECT_TRUE(c.summary);
  EXPECT_TRUE(c.messages.empty());
  EXPECT_EQ(c.chunks, 0u);
}

TEST(Mcap, AnExistingPathIsRefusedAndLeftUntouched) {
  const std::string path = temp_path("exists");
  put_file(path, {'k', 'e', 'e', 'p'});
  try {
    mcap::Writer w(path);
    FAIL() << "the writer opened an existing file";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr(path));
    EXPECT_THAT(e.what(), HasSubstr("exists"));
  }
  EXPECT_EQ(bytes_of(path), (std::vector<std::uint8_t>{'k', 'e', 'e', 'p'}));
}

TEST(Mcap, AnUnwritablePathIsAnInputErrorNamingIt) {
  const std::string path =
      ::testing::TempDir() + "test-mcap-no-such-dir-" + std::to_string(getpid()) + "/bag.mcap";
  try {
    mcap::Writer w(path);
    FAIL() << "the writer created " << path;
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr(path));
    EXPECT_THAT(e.what(), HasSubstr("No such file or directory"));
  }
}

TEST(Mcap, TheDestructorFinishesAFileNotClosed) {
  const std::string path = temp_path("destructor");
  {
    mcap::Writer w(path, options_with(mcap::Compression::Zstd, 300));
    write_sample(w, 30);
  }
  const mcap::Contents c = mcap::read(path);
  EXPECT_TRUE(c.problems.empty()) << problems_of(c);
  EXPECT_TRUE(c.summary);
  EXPECT_EQ(c.messages.size(), 30u);
}

TEST(Mcap, UnknownIdsAndCallsAfterCloseAreRefused) {
  const std::string path = temp_path("refused");
  mcap::Writer w(path);
  EXPECT_THROW(w.add_channel(1, "/x", "cdr"), std::invalid_argument);  // no schema 1 yet
  mcap::Message m;
  m.channel_id = 1;
  EXPECT_THROW(w.write(m), std::invalid_argument);  // no channel 1 yet
  const std::uint16_t s = w.add_schema("a/msg/B", "ros2msg", "int8 x\n");
  m.channel_id = w.add_channel(s, "/x", "cdr");
  w.write(m);
  w.close();
  EXPECT_THROW(w.write(m), std::logic_error);
  EXPECT_NO_THROW(w.close());
  EXPECT_EQ(mcap::read(path).messages.size(), 1u);
}

// A recorder killed after flush(): a copy of its file taken then holds every message written
// before the flush, none of the open chunk's, and says it was not closed.
TEST(Mcap, ACopyTakenAfterFlushHoldsEveryMessageFlushed) {
  const std::string path = temp_path("flushed");
  mcap::Writer w(path);  // 1 MiB chunks: nothing is written out but by flush()
  Written in = write_sample(w, 10);
  w.flush();
  for (int k = 10; k < 15; ++k) {
    mcap::Message m = in.messages.back();
    m.sequence += 1;
    m.log_time += 1000;
    w.write(m);
    in.messages.push_back(m);
  }
  const std::string copy = cut_copy(path, SIZE_MAX, "flushed-copy");
  const std::uint64_t copied = fs::file_size(copy);
  const mcap::Contents c = mcap::read(copy);
  EXPECT_EQ(c.messages.size(), 10u);
  EXPECT_TRUE(is_prefix(c.messages, in.messages));
  EXPECT_EQ(c.channels.size(), 3u);
  EXPECT_EQ(c.metadata.size(), 2u);
  EXPECT_FALSE(c.summary);
  ASSERT_EQ(c.problems.size(), 1u);
  EXPECT_EQ(c.problems[0].offset, copied);
  EXPECT_THAT(c.problems[0].what, HasSubstr("without a footer"));

  w.close();
  const mcap::Contents all = mcap::read(path);
  EXPECT_TRUE(all.problems.empty()) << problems_of(all);
  EXPECT_EQ(all.messages.size(), 15u);
  EXPECT_TRUE(is_prefix(all.messages, in.messages));
}

// The file cut every 37 bytes (and one byte short): never a throw, always a prefix of the
// messages, one problem at or before the cut. Once the cut is in the summary, every message.
TEST(Mcap, ACutAnywhereGivesAPrefixAndNamesWhere) {
  const std::string path = temp_path("cut-source");
  Written in;
  {
    mcap::Writer w(path, options_with(mcap::Compression::Zstd, 300));
    in = write_sample(w, 60);
  }
  const std::vector<std::uint8_t> whole = bytes_of(path);
  const std::uint64_t data_end = records_of(whole, 0x0F).at(0).offset;
  std::vector<std::size_t> cuts;
  for (std::size_t n = 1; n < whole.size(); n += 37) cuts.push_back(n);
  cuts.push_back(whole.size() - 1);
  std::size_t before = 0;
  int complete = 0;
  for (std::size_t n : cuts) {
    SCOPED_TRACE("cut at " + std::to_string(n) + " of " + std::to_string(whole.size()));
    const std::string copy = cut_copy(path, n, "cut");
    mcap::Contents c;
    ASSERT_NO_THROW(c = mcap::read(copy));
    EXPECT_FALSE(c.summary);
    ASSERT_EQ(c.problems.size(), 1u);
    EXPECT_LE(c.problems[0].offset, n);
    EXPECT_TRUE(is_prefix(c.messages, in.messages));
    EXPECT_GE(c.messages.size(), before);
    before = c.messages.size();
    if (n > data_end) {
      EXPECT_EQ(c.messages.size(), in.messages.size());
      ++complete;
    }
    fs::remove(copy);
  }
  EXPECT_GT(complete, 0);
  EXPECT_GT(cuts.size(), 40u);
}

class Damage : public ::testing::TestWithParam<mcap::Compression> {};

// A byte flipped inside the second chunk's records: reported at that chunk, with every message
// before it and none of its own.
TEST_P(Damage, AFlippedByteInAChunkIsReportedAtTheChunk) {
  const std::string path = temp_path("flip-" + name_of({GetParam(), 0}));
  Written in;
  {
    mcap::Writer w(path, options_with(GetParam(), 300));
    in = write_sample(w, 40);
  }
  std::vector<std::uint8_t> b = bytes_of(path);
  const std::vector<RecordAt> chunks = records_of(b, 0x06);
  ASSERT_GT(chunks.size(), 3u);
  const RecordAt second = chunks[1];
  b[second.offset + second.length - 10] ^= 0x5A;
  const std::string damaged = temp_path("flip-damaged-" + name_of({GetParam(), 0}));
  put_file(damaged, b);

  const mcap::Contents c = mcap::read(damaged);
  ASSERT_EQ(c.problems.size(), 1u);
  EXPECT_EQ(c.problems[0].offset, second.offset) << problems_of(c);
  EXPECT_THAT(c.problems[0].what, HasSubstr("chunk"));
  EXPECT_THAT(c.problems[0].what, ::testing::AnyOf(HasSubstr("CRC"), HasSubstr("zstd")));
  EXPECT_FALSE(c.summary);
  EXPECT_EQ(c.chunks, 1u);
  const mcap::Contents first = mcap::read(cut_copy(path, second.offset, "flip-first"));
  EXPECT_EQ(c.messages.size(), first.messages.size());
  EXPECT_GT(c.messages.size(), 0u);
  EXPECT_TRUE(is_prefix(c.messages, in.messages));
}

INSTANTIATE_TEST_SUITE_P(Mcap, Damage,
                         ::testing::Values(mcap::Compression::None, mcap::Compression::Zstd),
                         name_of);

TEST(Mcap, ASummaryThatWasChangedIsCaughtByItsCrc) {
  const std::string path = temp_path("summary-crc");
  {
    mcap::Writer w(path, options_with(mcap::Compression::Zstd, 300));
    write_sample(w, 20);
  }
  std::vector<std::uint8_t> b = bytes_of(path);
  const RecordAt stats = records_of(b, 0x0B).at(0);
  b[stats.offset + 9] ^= 0x01;  // message_count's low byte
  const RecordAt footer = records_of(b, 0x02).at(0);
  const std::string damaged = temp_path("summary-crc-damaged");
  put_file(damaged, b);
  const mcap::Contents c = mcap::read(damaged);
  EXPECT_EQ(c.messages.size(), 20u);  // the data is whole
  EXPECT_FALSE(c.summary);
  ASSERT_EQ(c.problems.size(), 1u);
  EXPECT_EQ(c.problems[0].offset, footer.offset);
  EXPECT_THAT(c.problems[0].what, HasSubstr("CRC"));
}

// A little MCAP of records made by hand: messages outside chunks are read, and one on a channel
// the file never defined ends the reading there.
class Hand {
 public:
  std::vector<std::uint8_t> b{0x89, 'M', 'C', 'A', 'P', 0x30, '\r', '\n'};
  template <class T>
  void put(T v) {
    const auto* p = reinterpret_cast<const std::uint8_t*>(&v);
    b.insert(b.end(), p, p + sizeof v);
  }
  void str(const std::string& s) {
    put(static_cast<std::uint32_t>(s.size()));
    b.insert(b.end(), s.begin(), s.end());
  }
  std::size_t begin(std::uint8_t op) {
    b.push_back(op);
    put(std::uint64_t{0});
    return b.size() - 9;
  }
  void end(std::size_t at) {
    const std::uint64_t n = b.size() - at - 9;
    std::memcpy(b.data() + at + 1, &n, 8);
  }
  std::size_t message(std::uint16_t channel, std::uint64_t t) {
    const std::size_t at = begin(0x05);
    put(channel);
    put(std::uint32_t{1});
    put(t);
    put(t);
    b.insert(b.end(), {'x', 'y', 'z'});  // the data: the rest of the record
    end(at);
    return at;
  }
};

TEST(Mcap, MessagesOutsideChunksAreReadAndAnUnknownChannelStops) {
  Hand h;
  std::size_t at = h.begin(0x01);
  h.str("x-test");
  h.str("by hand");
  h.end(at);
  at = h.begin(0x03);
  h.put(std::uint16_t{1});
  h.str("a/B");
  h.str("ros2msg");
  h.str("int8 x\n");
  h.end(at);
  at = h.begin(0x04);
  h.put(std::uint16_t{4});
  h.put(std::uint16_t{1});
  h.str("/t");
  h.str("cdr");
  h.put(std::uint32_t{0});  // no metadata
  h.end(at);
  h.message(4, 10);
  const std::size_t unknown = h.message(7, 11);
  h.message(4, 12);
  const std::string path = temp_path("by-hand");
  put_file(path, h.b);
  const mcap::Contents c = mcap::read(path);
  EXPECT_EQ(c.profile, "x-test");
  ASSERT_EQ(c.channels.size(), 1u);
  EXPECT_EQ(c.channels[0].id, 4u);
  ASSERT_EQ(c.messages.size(), 1u);
  EXPECT_EQ(c.messages[0].data, (std::vector<std::uint8_t>{'x', 'y', 'z'}));
  ASSERT_EQ(c.problems.size(), 1u);
  EXPECT_EQ(c.problems[0].offset, unknown);
  EXPECT_THAT(c.problems[0].what, HasSubstr("unknown channel 7"));

  // A channel naming a schema the file never defined.
  Hand g;
  at = g.begin(0x01);
  g.str("");
  g.str("");
  g.end(at);
  const std::size_t channel = g.begin(0x04);
  g.put(std::uint16_t{1});
  g.put(std::uint16_t{9});
  g.str("/t");
  g.str("cdr");
  g.put(std::uint32_t{0});
  g.end(channel);
  put_file(path, g.b);
  const mcap::Contents d = mcap::read(path);
  ASSERT_EQ(d.problems.size(), 1u);
  EXPECT_EQ(d.problems[0].offset, channel);
  EXPECT_THAT(d.problems[0].what, HasSubstr("unknown schema 9"));
}

TEST(Mcap, OnlyMcapFilesAreRead) {
  const std::string bag = temp_path("is-mcap");
  mcap::Writer(bag).close();
  EXPECT_TRUE(mcap::is_mcap(bag));
  const std::string text = temp_path("not-mcap");
  put_file(text, {'h', 'e', 'l', 'l', 'o', ' ', 'w', 'o', 'r', 'l', 'd', '\n'});
  EXPECT_FALSE(mcap::is_mcap(text));
  EXPECT_FALSE(mcap::is_mcap(temp_path("missing")));
  for (const std::string& p : {text, temp_path("missing")}) {
    try {
      mcap::read(p);
      FAIL() << "read " << p;
    } catch (const InputError& e) {
      EXPECT_THAT(e.what(), HasSubstr(p));
    }
  }
}

// --- The independent reader --------------------------------------------------------------

// A CDR stream as ROS 2 writes one: the encapsulation header (CDR, little-endian), then the
// fields, each aligned to its size from the end of the header.
class Cdr {
 public:
  std::vector<std::uint8_t> b{0x00, 0x01, 0x00, 0x00};
  template <class T>
  void put(T v) {
    while ((b.size() - 4) % sizeof v != 0) b.push_back(0);
    const auto* p = reinterpret_cast<const std::uint8_t*>(&v);
    b.insert(b.end(), p, p + sizeof v);
  }
  void str(const std::string& s) {
    put(static_cast<std::uint32_t>(s.size() + 1));
    b.insert(b.end(), s.begin(), s.end());
    b.push_back(0);
  }
};

// A type with a dependency, its definition as rosbag2 writes it: the main definition, then for
// the dependency a line of 80 '=', "MSG: <package>/<Type>" and its definition.
const char kReadingName[] = "narrate_test/msg/Reading";
std::string reading_definition() {
  return "# A reading of a point.\n"
         "uint8 id\n"
         "narrate_test/Point point\n"
         "float32[] values\n"
         "string label\n"
         "\n" +
         std::string(80, '=') +
         "\n"
         "MSG: narrate_test/Point\n"
         "float64 x\n"
         "float64 y\n";
}

std::vector<std::uint8_t> reading_cdr(int k) {
  Cdr c;
  c.put(static_cast<std::uint8_t>(k));
  c.put(0.5 * k);
  c.put(-2.0 * k);
  c.put(std::uint32_t{2});
  c.put(1.5f * static_cast<float>(k));
  c.put(0.25f);
  c.str("reading " + std::to_string(k));
  return c.b;
}

std::vector<std::uint8_t> string_cdr(const std::string& s) {
  Cdr c;
  c.str(s);
  return c.b;
}

struct NodeRun {
  int exit_code = -1;
  std::string out;
};

// node tests/npm/read_mcap.mjs FILE ARGS: its exit code and what it printed (stderr goes to the
// test's output).
NodeRun read_with_node(const std::string& path, const std::string& args = "") {
  const std::string command = std::string("'") + NARRATE_NODE + "' '" + NARRATE_NPM_DIR +
                              "/read_mcap.mjs' '" + path + "' " + args;
  NodeRun r;
  std::FILE* p = popen(command.c_str(), "r");
  if (p == nullptr) return r;
  char buf[4096];
  for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, p)) > 0;) r.out.append(buf, n);
  const int status = pclose(p);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

bool npm_installed() {
  return fs::exists(fs::path(NARRATE_NPM_DIR) / "node_modules" / "@mcap" / "core") &&
         fs::exists(fs::path(NARRATE_NPM_DIR) / "node_modules" / "@foxglove" /
                    "rosmsg2-serialization");
}

constexpr char kNoNpm[] =
    "tests/npm/node_modules is missing: run `make npm-deps` (npm ci from tests/npm's lock file)";

// Our ROS 2 bag: std_msgs/msg/String on /chatter, a type with a dependency on /reading.
std::string write_ros2_bag(const std::string& what, mcap::Compression compression) {
  const std::string path = temp_path(what);
  mcap::Writer w(path, options_with(compression, 128));
  const std::uint16_t string_schema =
      w.add_schema("std_msgs/msg/String", "ros2msg", "string data\n");
  const std::uint16_t reading_schema = w.add_schema(kReadingName, "ros2msg", reading_definition());
  const std::map<std::string, std::string> qos = {{"offered_qos_profiles", ""}};
  const std::uint16_t chatter = w.add_channel(string_schema, "/chatter", "cdr", qos);
  const std::uint16_t reading = w.add_channel(reading_schema, "/reading", "cdr", qos);
  w.add_metadata("narrate", {{"scene", "two_cubes"}});
  for (int k = 0; k < 5; ++k) {
    const std::uint64_t t = 1'000'000'000ull * static_cast<std::uint64_t>(k + 1);
    w.write(
        {chatter, static_cast<std::uint32_t>(k), t, t, string_cdr("hello " + std::to_string(k))});
    if (k < 4) w.write({reading, static_cast<std::uint32_t>(k), t + 5, t + 5, reading_cdr(k)});
  }
  w.close();
  return path;
}

class IndependentReader : public ::testing::TestWithParam<mcap::Compression> {};

TEST_P(IndependentReader, ReadsOurRos2BagAsWeWroteIt) {
  if (!npm_installed()) FAIL() << kNoNpm;
  const std::string path = write_ros2_bag("ros2-" + name_of({GetParam(), 0}), GetParam());
  const mcap::Contents ours = mcap::read(path);
  ASSERT_TRUE(ours.problems.empty()) << problems_of(ours);

  const NodeRun run = read_with_node(path);
  ASSERT_EQ(run.exit_code, 0) << run.out;
  const nlohmann::json j = nlohmann::json::parse(run.out);
  EXPECT_EQ(j["profile"], "ros2");
  EXPECT_EQ(j["library"], "narrate");
  ASSERT_EQ(j["schemas"].size(), 2u);
  EXPECT_EQ(j["schemas"][0]["name"], "std_msgs/msg/String");
  EXPECT_EQ(j["schemas"][0]["encoding"], "ros2msg");
  EXPECT_EQ(j["schemas"][1]["name"], kReadingName);
  ASSERT_EQ(j["channels"].size(), 2u);
  EXPECT_EQ(j["channels"][0]["topic"], "/chatter");
  EXPECT_EQ(j["channels"][0]["schemaName"], "std_msgs/msg/String");
  EXPECT_EQ(j["channels"][0]["messageEncoding"], "cdr");
  EXPECT_EQ(j["channels"][0]["metadata"]["offered_qos_profiles"], "");
  EXPECT_EQ(j["channels"][0]["messages"], 5);
  EXPECT_EQ(j["channels"][1]["topic"], "/reading");
  EXPECT_EQ(j["channels"][1]["messages"], 4);
  EXPECT_EQ(j["streamedMessages"], 9);
  EXPECT_EQ(j["indexedMessages"], 9);
  EXPECT_EQ(j["chunkCount"], ours.chunks);
  EXPECT_GT(ours.chunks, 2u);
  EXPECT_EQ(j["statistics"]["messageCount"], "9");
  EXPECT_EQ(j["statistics"]["chunkCount"], ours.chunks);
  EXPECT_EQ(j["statistics"]["channelMessageCounts"]["2"], "4");
  EXPECT_EQ(j["statistics"]["messageStartTime"], "1000000000");
  EXPECT_EQ(j["statistics"]["messageEndTime"], "5000000000");
  EXPECT_EQ(j["metadata"]["narrate"]["scene"], "two_cubes");
  EXPECT_EQ(j["dataSectionCrc"]["ok"], true);
  EXPECT_NE(j["dataSectionCrc"]["stored"], 0);
  EXPECT_EQ(j["decodeErrors"].size(), 0u) << j["decodeErrors"].dump();
  EXPECT_EQ(j["decodeErrorCount"], 0);

  // The first 3 a topic by default.
  const nlohmann::json& chatter = j["decoded"]["/chatter"];
  ASSERT_EQ(chatter.size(), 3u);
  EXPECT_EQ(chatter[0]["data"], "hello 0");
  EXPECT_EQ(chatter[2]["data"], "hello 2");
  const nlohmann::json& reading = j["decoded"]["/reading"];
  ASSERT_EQ(reading.size(), 3u);
  EXPECT_EQ(reading[1]["id"], 1);
  EXPECT_EQ(reading[1]["point"]["x"], 0.5);
  EXPECT_EQ(reading[1]["point"]["y"], -2.0);
  EXPECT_EQ(reading[1]["values"], nlohmann::json::parse("[1.5, 0.25]"));
  EXPECT_EQ(reading[1]["label"], "reading 1");

  // Every message with --all.
  const NodeRun all = read_with_node(path, "--all");
  ASSERT_EQ(all.exit_code, 0) << all.out;
  const nlohmann::json a = nlohmann::json::parse(all.out);
  ASSERT_EQ(a["decoded"]["/chatter"].size(), 5u);
  EXPECT_EQ(a["decoded"]["/chatter"][4]["data"], "hello 4");
  ASSERT_EQ(a["decoded"]["/reading"].size(), 4u);
  for (int k = 0; k < 4; ++k) {
    const nlohmann::json& r = a["decoded"]["/reading"][static_cast<std::size_t>(k)];
    EXPECT_EQ(r["id"], k);
    EXPECT_EQ(r["point"]["x"], 0.5 * k);
    EXPECT_EQ(r["values"][0], 1.5 * k);
    EXPECT_EQ(r["label"], "reading " + std::to_string(k));
  }
}

INSTANTIATE_TEST_SUITE_P(Mcap, IndependentReader,
                         ::testing::Values(mcap::Compression::None, mcap::Compression::Zstd),
                         name_of);

// The judge can fail: a bag cut off before its summary is refused, and so is a wrong payload.
TEST(IndependentReaderFails, OnACutOffBagAndOnAPayloadThatIsNotItsType) {
  if (!npm_installed()) FAIL() << kNoNpm;
  const std::string path = write_ros2_bag("ros2-cut", mcap::Compression::Zstd);
  const std::uint64_t data_end = records_of(bytes_of(path), 0x0F).at(0).offset;
  const NodeRun cut = read_with_node(cut_copy(path, data_end, "ros2-cut-copy"));
  EXPECT_NE(cut.exit_code, 0) << cut.out;

  const std::string wrong = temp_path("ros2-wrong");
  {
    mcap::Writer w(wrong);
    const std::uint16_t s = w.add_schema(kReadingName, "ros2msg", reading_definition());
    const std::uint16_t c = w.add_channel(s, "/reading", "cdr");
    w.write({c, 0, 1, 1, string_cdr("hi")});  // a String where a Reading belongs: too short
  }
  const NodeRun run = read_with_node(wrong);
  ASSERT_EQ(run.exit_code, 0) << run.out;
  const nlohmann::json j = nlohmann::json::parse(run.out);
  EXPECT_EQ(j["decodeErrorCount"], 1);
  ASSERT_EQ(j["decodeErrors"].size(), 1u);
  EXPECT_EQ(j["decodeErrors"][0]["topic"], "/reading");
}

}  // namespace
}  // namespace narrate
