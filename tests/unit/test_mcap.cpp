// Our MCAP writer and checking reader (server/files/mcap): round trips in every compression, and
// the reader against damaged files: cut at every chunk boundary and at random offsets, every single
// byte flipped, absurd lengths. Each damaged file must give a fault naming its offset (never a
// crash, never an allocation of the absurd length: the sanitizer build runs these too), and what
// the reader delivers before the fault must be a prefix of what was written. (The independent
// reader, @mcap/core, is the oracle test tests/oracle/mcap/files.mjs.)
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "server/files/mcap/mcap_reader.hpp"
#include "server/files/mcap/mcap_writer.hpp"

namespace gpa::mcap {
namespace {

namespace fs = std::filesystem;

fs::path tempFile(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("gpa-test-mcap-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return dir / name;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}
void dump(const fs::path& p, const std::string& bytes) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

struct Written {
  std::vector<Message> messages;
  Statistics statistics;
};

// A small flight-like file: two JSON channels and a binary one, messages of 0..3000 bytes.
Written writeSample(const fs::path& path, Compression compression, std::size_t chunk_size,
                    int count, std::uint32_t seed = 7) {
  WriterOptions o;
  o.compression = compression;
  o.chunk_size = chunk_size;
  McapWriter w(path, o);
  Attachment a;
  a.name = "scenario.json";
  a.media_type = "application/json";
  a.data = R"({"name":"racing"})";
  w.attach(a);
  const std::uint16_t s = w.addSchema("gpa.VehicleState", "jsonschema", R"({"type":"object"})");
  const std::uint16_t state = w.addChannel(s, "/vehicle/state", "json", {{"rate", "50"}});
  const std::uint16_t image = w.addChannel(0, "/fpv/image", "raw");
  const std::uint16_t stats = w.addChannel(s, "/plan/stats", "json");
  std::mt19937 rng(seed);
  Written out;
  std::uint32_t seq[3] = {0, 0, 0};
  for (int i = 0; i < count; ++i) {
    Message m;
    const int k = static_cast<int>(rng() % 3);
    m.channel_id = k == 0 ? state : k == 1 ? image : stats;
    m.sequence = seq[k]++;
    m.log_time = 1000 + 10 * static_cast<std::uint64_t>(i) - (k == 1 ? rng() % 25 : 0);
    m.publish_time = m.log_time + 1;
    m.data.assign(k == 1 ? rng() % 3000 : rng() % 80, 'x');
    for (char& c : m.data) c = static_cast<char>('a' + rng() % 26);
    w.write(m);
    out.messages.push_back(m);
  }
  w.addMetadata({"session", {{"scenario", "racing"}}});
  w.close();
  out.statistics = w.statistics();
  return out;
}

std::vector<Message> readAll(const fs::path& path, ScanResult* result = nullptr) {
  McapReader r(path);
  std::vector<Message> got;
  ScanVisitor v;
  v.message = [&](const Message& m) { got.push_back(m); };
  ScanResult s = r.scan(v);
  if (result) *result = std::move(s);
  return got;
}

bool same(const Message& a, const Message& b) {
  return a.channel_id == b.channel_id && a.sequence == b.sequence && a.log_time == b.log_time &&
         a.publish_time == b.publish_time && a.data == b.data;
}

bool isPrefix(const std::vector<Message>& part, const std::vector<Message>& whole) {
  if (part.size() > whole.size()) return false;
  for (std::size_t i = 0; i < part.size(); ++i)
    if (!same(part[i], whole[i])) return false;
  return true;
}

TEST(Mcap, RoundTripsInEveryCompression) {
  for (Compression c : {Compression::kZstd, Compression::kLz4, Compression::kNone}) {
    SCOPED_TRACE(compressionName(c));
    const fs::path p = tempFile(std::string("round-") + compressionName(c) + ".mcap");
    const Written w = writeSample(p, c, 8192, 600);
    ScanResult r;
    std::vector<Attachment> attachments;
    std::vector<Metadata> metadata;
    McapReader reader(p);
    std::vector<Message> got;
    ScanVisitor v;
    v.message = [&](const Message& m) { got.push_back(m); };
    v.attachment = [&](const Attachment& a) { attachments.push_back(a); };
    v.metadata = [&](const Metadata& m) { metadata.push_back(m); };
    r = reader.scan(v);
    ASSERT_FALSE(r.fault) << describe(*r.fault);
    EXPECT_TRUE(r.complete);
    EXPECT_EQ(r.good_bytes, reader.fileSize());
    ASSERT_EQ(got.size(), w.messages.size());
    EXPECT_TRUE(isPrefix(got, w.messages));
    ASSERT_TRUE(r.summary_statistics);
    EXPECT_EQ(r.summary_statistics->message_count, 600u);
    EXPECT_EQ(r.summary_statistics->chunk_count, r.chunks.size());
    EXPECT_GT(r.chunks.size(), 5u);
    EXPECT_EQ(r.channels.size(), 3u);
    EXPECT_EQ(r.channels.at(1).metadata.at("rate"), "50");
    ASSERT_EQ(attachments.size(), 1u);
    EXPECT_EQ(attachments[0].data, R"({"name":"racing"})");
    ASSERT_EQ(metadata.size(), 1u);
    EXPECT_EQ(metadata[0].metadata.at("scenario"), "racing");
    for (const ChunkIndex& chunk : r.chunks) EXPECT_EQ(chunk.compression, compressionName(c));
    // Each chunk read on its own gives the same messages, in the same order.
    std::vector<Message> again;
    for (const ChunkIndex& chunk : r.chunks) {
      const auto f = reader.readChunk(chunk, [&](const Message& m) { again.push_back(m); });
      ASSERT_FALSE(f) << describe(*f);
    }
    ASSERT_EQ(again.size(), got.size());
    EXPECT_TRUE(isPrefix(again, got));
  }
}

TEST(Mcap, AFileWithoutMessagesIsComplete) {
  const fs::path p = tempFile("empty.mcap");
  {
    McapWriter w(p);
    w.addChannel(0, "/nothing", "json");
    w.close();
  }
  ScanResult r;
  EXPECT_TRUE(readAll(p, &r).empty());
  EXPECT_FALSE(r.fault) << describe(*r.fault);
  EXPECT_TRUE(r.complete);
  EXPECT_EQ(r.chunks.size(), 0u);
  ASSERT_TRUE(r.summary_statistics);
  EXPECT_EQ(r.summary_statistics->channel_count, 1u);
}

TEST(Mcap, AFileCutAtAChunksEndReadsToThatChunk) {
  const fs::path p = tempFile("whole.mcap");
  const Written w = writeSample(p, Compression::kZstd, 4096, 500);
  ScanResult whole;
  readAll(p, &whole);
  ASSERT_TRUE(whole.complete);
  const std::string bytes = slurp(p);
  std::size_t before = 0;
  for (const ChunkIndex& chunk : whole.chunks) {
    const std::uint64_t end =
        chunk.chunk_start_offset + chunk.chunk_length + chunk.message_index_length;
    const fs::path cut = tempFile("cut.mcap");
    dump(cut, bytes.substr(0, end));
    ScanResult r;
    const std::vector<Message> got = readAll(cut, &r);
    ASSERT_TRUE(r.fault);
    EXPECT_EQ(r.fault->offset, end) << describe(*r.fault);
    EXPECT_NE(r.fault->what.find("cut short"), std::string::npos) << r.fault->what;
    EXPECT_EQ(r.good_bytes, end);
    EXPECT_FALSE(r.complete);
    EXPECT_GT(got.size(), before);  // each chunk brings messages
    before = got.size();
    EXPECT_TRUE(isPrefix(got, w.messages));
  }
}

TEST(Mcap, AFileCutAnywhereGivesAPrefixAndTheOffset) {
  const fs::path p = tempFile("whole-lz4.mcap");
  const Written w = writeSample(p, Compression::kLz4, 4096, 400);
  const std::string bytes = slurp(p);
  std::mt19937 rng(11);
  for (int trial = 0; trial < 300; ++trial) {
    const std::size_t at = rng() % bytes.size();
    const fs::path cut = tempFile("cut-anywhere.mcap");
    dump(cut, bytes.substr(0, at));
    ScanResult r;
    const std::vector<Message> got = readAll(cut, &r);
    ASSERT_TRUE(r.fault) << "cut at " << at;
    EXPECT_LE(r.fault->offset, at);
    EXPECT_LE(r.good_bytes, at);
    EXPECT_FALSE(r.complete);
    EXPECT_TRUE(isPrefix(got, w.messages)) << "cut at " << at;
  }
}

TEST(Mcap, EveryFlippedByteIsFound) {
  // Every byte of a file is covered by a check: the chunk CRCs, the data section's CRC (Data
  // End), the summary's CRC (Footer), the magic, or the structure itself.
  for (Compression c : {Compression::kNone, Compression::kZstd}) {
    SCOPED_TRACE(compressionName(c));
    const fs::path p = tempFile("flip-source.mcap");
    const Written w = writeSample(p, c, 1024, 40);
    const std::string bytes = slurp(p);
    ASSERT_LT(bytes.size(), 40000u);
    const fs::path flipped = tempFile("flipped.mcap");
    dump(flipped, bytes);
    std::fstream file(flipped, std::ios::binary | std::ios::in | std::ios::out);
    auto put = [&](std::size_t at, char c) {
      file.seekp(static_cast<std::streamoff>(at));
      file.put(c);
      file.flush();
    };
    for (std::size_t i = 0; i < bytes.size(); ++i) {
      put(i, static_cast<char>(bytes[i] ^ (1 << (i % 8))));
      ScanResult r;
      const std::vector<Message> got = readAll(flipped, &r);
      ASSERT_TRUE(r.fault) << "byte " << i << " flipped went unnoticed";
      EXPECT_FALSE(r.complete);
      EXPECT_LE(r.fault->offset, bytes.size());
      // The records a flip can reach undetected until a later CRC (a chunk's time range, a
      // message index) are not messages: what was delivered is what was written.
      EXPECT_TRUE(isPrefix(got, w.messages)) << "byte " << i << ": " << describe(*r.fault);
      put(i, bytes[i]);
    }
  }
}

TEST(Mcap, AbsurdLengthsAreFaultsNotAllocations) {
  const fs::path p = tempFile("absurd-source.mcap");
  writeSample(p, Compression::kZstd, 4096, 100);
  ScanResult whole;
  readAll(p, &whole);
  ASSERT_TRUE(whole.complete);
  const std::string bytes = slurp(p);
  const std::uint64_t chunk = whole.chunks.at(0).chunk_start_offset;
  auto put64 = [](std::string& b, std::uint64_t at, std::uint64_t v) {
    for (int i = 0; i < 8; ++i) b[at + i] = static_cast<char>((v >> (8 * i)) & 0xFF);
  };
  const fs::path damaged = tempFile("absurd.mcap");
  {  // the chunk record's length
    std::string b = bytes;
    put64(b, chunk + 1, 1ull << 62);
    dump(damaged, b);
    ScanResult r;
    readAll(damaged, &r);
    ASSERT_TRUE(r.fault);
    EXPECT_EQ(r.fault->offset, chunk) << describe(*r.fault);
  }
  {  // its uncompressed size (after the two times)
    std::string b = bytes;
    put64(b, chunk + 9 + 16, 1ull << 62);
    dump(damaged, b);
    ScanResult r;
    readAll(damaged, &r);
    ASSERT_TRUE(r.fault);
    EXPECT_EQ(r.fault->offset, chunk + 9) << describe(*r.fault);
    EXPECT_NE(r.fault->what.find("exceeds the reader's limit"), std::string::npos);
  }
  {  // its records' length
    std::string b = bytes;
    const std::uint64_t compression_length_at = chunk + 9 + 28;
    put64(b, compression_length_at + 4 + 4, (1ull << 63) + 5);
    dump(damaged, b);
    ScanResult r;
    readAll(damaged, &r);
    ASSERT_TRUE(r.fault);
    EXPECT_GE(r.fault->offset, chunk);
    EXPECT_NE(r.fault->what.find("Chunk.records"), std::string::npos) << r.fault->what;
  }
  {  // the header's library string
    std::string b = bytes;
    b[8 + 9 + 4] = '\xff';  // the library's u32 length (the profile is empty)
    b[8 + 9 + 4 + 3] = '\x7f';
    dump(damaged, b);
    ScanResult r;
    readAll(damaged, &r);
    ASSERT_TRUE(r.fault);
    EXPECT_NE(r.fault->what.find("Header.library"), std::string::npos) << r.fault->what;
  }
}

TEST(Mcap, NotAnMcapFileOrNoFileAtAll) {
  const fs::path p = tempFile("text.mcap");
  dump(p, "just some text, not a recording\n");
  ScanResult r;
  readAll(p, &r);
  ASSERT_TRUE(r.fault);
  EXPECT_EQ(r.fault->offset, 0u);
  EXPECT_NE(describe(*r.fault).find("not an MCAP file"), std::string::npos);
  EXPECT_THROW(McapReader(tempFile("absent.mcap")), McapError);
  try {
    McapWriter w(tempFile("no-such-dir") / "x" / "y.mcap");
    FAIL() << "a writer into a missing folder";
  } catch (const McapError& e) {
    EXPECT_NE(std::string(e.what()).find("y.mcap"), std::string::npos) << e.what();
  }
  McapWriter w(tempFile("calls.mcap"));
  EXPECT_THROW(w.write(3, 0, 0, 0, "x"), McapError);       // no such channel
  EXPECT_THROW(w.addChannel(9, "/t", "json"), McapError);  // no such schema
  w.close();
  EXPECT_THROW(w.write(1, 0, 0, 0, "x"), McapError);  // closed
}

}  // namespace
}  // namespace gpa::mcap
