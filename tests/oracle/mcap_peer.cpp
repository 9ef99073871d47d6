// Our MCAP writer and reader (server/files/mcap) behind a command line, for the oracle test
// tests/oracle/mcap/files.mjs, where @mcap/core reads what we write and we read what it writes:
//   mcap_peer write OUT.mcap --compression zstd|lz4|none --chunk-size BYTES --seed N
//       writes a file whose content follows from the seed (schemas, channels with metadata,
//       messages of varied sizes, empty ones and ones larger than a chunk, log times out of order
//       across channels, attachments, metadata) and prints its manifest (JSON: what it wrote);
//   mcap_peer read IN.mcap
//       prints the manifest of what our reader found (messages in file order), or exits 1 with
//       the reader's fault (its byte offset first) on stderr, after printing what it read.
// Times are decimal strings (u64 ns), bytes base64.
#include <cstdint>
#include <iostream>
#include <nlohmann/json.hpp>
#include <random>
#include <string>

#include "server/files/mcap/mcap_reader.hpp"
#include "server/files/mcap/mcap_writer.hpp"
#include "tests/common/base64.hpp"

using nlohmann::json;
using namespace gpa::mcap;
using gpa::test::base64Encode;

namespace {

json mapJson(const StringMap& m) {
  json j = json::object();
  for (const auto& [k, v] : m) j[k] = v;
  return j;
}

json schemaJson(const Schema& s) {
  return {{"id", s.id},
          {"name", s.name},
          {"encoding", s.encoding},
          {"data_base64", base64Encode(s.data)}};
}
json channelJson(const Channel& c) {
  return {{"id", c.id},
          {"schema_id", c.schema_id},
          {"topic", c.topic},
          {"message_encoding", c.message_encoding},
          {"metadata", mapJson(c.metadata)}};
}
json messageJson(const Message& m) {
  return {{"channel_id", m.channel_id},
          {"sequence", m.sequence},
          {"log_time", std::to_string(m.log_time)},
          {"publish_time", std::to_string(m.publish_time)},
          {"data_base64", base64Encode(m.data)}};
}
json attachmentJson(const Attachment& a) {
  return {{"name", a.name},
          {"media_type", a.media_type},
          {"log_time", std::to_string(a.log_time)},
          {"create_time", std::to_string(a.create_time)},
          {"data_base64", base64Encode(a.data)}};
}
json metadataJson(const Metadata& m) {
  return {{"name", m.name}, {"metadata", mapJson(m.metadata)}};
}

json emptyManifest() {
  return {{"schemas", json::array()},
          {"channels", json::array()},
          {"messages", json::array()},
          {"attachments", json::array()},
          {"metadata", json::array()}};
}

int write(const std::string& path, Compression compression, std::size_t chunk_size,
          std::uint32_t seed) {
  std::mt19937 rng(seed);
  WriterOptions options;
  options.compression = compression;
  options.chunk_size = chunk_size;
  options.profile = "";
  options.library = "gpa-console mcap_peer";
  McapWriter writer(path, options);
  json manifest = emptyManifest();
  manifest["profile"] = options.profile;
  manifest["library"] = options.library;

  Attachment scenario;
  scenario.name = "scenario.json";
  scenario.media_type = "application/json";
  scenario.log_time = 1'700'000'000'000'000'000ull + seed;
  scenario.create_time = scenario.log_time - 5;
  scenario.data = R"({"name":"racing","seed":)" + std::to_string(seed) + "}";
  writer.attach(scenario);
  manifest["attachments"].push_back(attachmentJson(scenario));

  struct Kind {
    const char* name;
    const char* encoding;
    std::string data;
  };
  const Kind kinds[] = {
      {"gpa.VehicleState", "jsonschema",
       R"({"type":"object","properties":{"t":{"type":"number"}}})"},
      {"foxglove.CompressedImage", "jsonschema", R"({"type":"object"})"},
      {"gpa.Bytes", "text", "opaque bytes"},
  };
  std::vector<std::uint16_t> schema_ids;
  for (const Kind& k : kinds) {
    Schema s;
    s.id = writer.addSchema(k.name, k.encoding, k.data);
    s.name = k.name;
    s.encoding = k.encoding;
    s.data = k.data;
    schema_ids.push_back(s.id);
    manifest["schemas"].push_back(schemaJson(s));
  }
  const int channel_count = 4 + static_cast<int>(rng() % 3);
  std::vector<Channel> channels;
  for (int i = 0; i < channel_count; ++i) {
    Channel c;
    c.schema_id = i == channel_count - 1 ? 0 : schema_ids[i % schema_ids.size()];
    c.topic = "/topic/" + std::to_string(i);
    c.message_encoding = c.schema_id == schema_ids[2] || c.schema_id == 0 ? "raw" : "json";
    if (i % 2 == 0) c.metadata = {{"rate_hz", std::to_string(10 * (i + 1))}, {"k", "v"}};
    c.id = writer.addChannel(c.schema_id, c.topic, c.message_encoding, c.metadata);
    channels.push_back(c);
    manifest["channels"].push_back(channelJson(c));
  }

  const int message_count = 2000 + static_cast<int>(rng() % 1000);
  std::vector<std::uint32_t> sequence(channels.size(), 0);
  int oversized = 0;
  std::uint64_t t = 1'700'000'000'000'000'000ull;
  for (int n = 0; n < message_count; ++n) {
    const std::size_t ch = rng() % channels.size();
    t += rng() % 5'000'000;
    Message m;
    m.channel_id = channels[ch].id;
    m.sequence = sequence[ch]++;
    // Log times out of order across channels: some channels lag by up to 40 ms.
    m.log_time = t - (ch % 2 == 1 ? rng() % 40'000'000 : 0);
    m.publish_time = m.log_time + rng() % 1000;
    const std::uint32_t size_kind = rng() % 100;
    const std::size_t size = size_kind < 3 ? 0
                             : size_kind < 5 && oversized++ < 8
                                 ? chunk_size + rng() % 5000  // larger than a chunk (a few)
                             : size_kind < 30 ? 1000 + rng() % 20000
                                              : rng() % 200;
    m.data.resize(size);
    if (channels[ch].message_encoding == "json") {
      std::string text = R"({"t":)" + std::to_string(m.log_time) + R"(,"pad":")";
      while (text.size() + 2 < size) text.push_back(static_cast<char>('a' + rng() % 26));
      text += "\"}";
      m.data = text;
    } else {
      for (char& b : m.data) b = static_cast<char>(rng() % 7 == 0 ? rng() : 0);
    }
    writer.write(m);
    manifest["messages"].push_back(messageJson(m));
    if (n == message_count / 2) {
      Metadata meta;
      meta.name = "midway";
      meta.metadata = {{"written", std::to_string(n)}, {"seed", std::to_string(seed)}};
      writer.addMetadata(meta);
      manifest["metadata"].push_back(metadataJson(meta));
    }
  }
  Metadata session;
  session.name = "session";
  session.metadata = {
      {"scenario", "racing"}, {"volunteer", "v" + std::to_string(seed)}, {"empty", ""}};
  writer.addMetadata(session);
  manifest["metadata"].push_back(metadataJson(session));
  Attachment config;
  config.name = "config.json";
  config.media_type = "application/json";
  config.log_time = t;
  config.create_time = t;
  config.data = "";
  writer.attach(config);
  manifest["attachments"].push_back(attachmentJson(config));
  writer.close();
  std::cout << manifest.dump() << "\n";
  return 0;
}

int read(const std::string& path) {
  McapReader reader(path);
  json manifest = emptyManifest();
  ScanVisitor v;
  v.message = [&](const Message& m) { manifest["messages"].push_back(messageJson(m)); };
  v.attachment = [&](const Attachment& a) { manifest["attachments"].push_back(attachmentJson(a)); };
  v.metadata = [&](const Metadata& m) { manifest["metadata"].push_back(metadataJson(m)); };
  const ScanResult r = reader.scan(v);
  // Every definition the file holds, those of the summary only included.
  for (const auto& [id, schema] : r.schemas) manifest["schemas"].push_back(schemaJson(schema));
  for (const auto& [id, channel] : r.channels) manifest["channels"].push_back(channelJson(channel));
  manifest["profile"] = r.header.profile;
  manifest["library"] = r.header.library;
  manifest["complete"] = r.complete;
  manifest["good_bytes"] = r.good_bytes;
  std::cout << manifest.dump() << "\n";
  if (r.fault) {
    std::cerr << path << ": " << describe(*r.fault) << "\n";
    return 1;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string usage =
      "usage: mcap_peer write OUT.mcap --compression zstd|lz4|none --chunk-size BYTES --seed N\n"
      "       mcap_peer read IN.mcap\n";
  try {
    if (argc == 3 && std::string(argv[1]) == "read") return read(argv[2]);
    if (argc >= 3 && std::string(argv[1]) == "write") {
      Compression compression = Compression::kZstd;
      std::size_t chunk_size = 1 << 20;
      std::uint32_t seed = 1;
      for (int i = 3; i + 1 < argc; i += 2) {
        const std::string flag = argv[i], value = argv[i + 1];
        if (flag == "--compression") {
          if (!parseCompression(value, compression)) throw McapError("--compression: " + value);
        } else if (flag == "--chunk-size") {
          chunk_size = std::stoul(value);
        } else if (flag == "--seed") {
          seed = static_cast<std::uint32_t>(std::stoul(value));
        } else {
          throw McapError("unknown option " + flag);
        }
      }
      if (argc % 2 == 0) throw McapError("an option lacks its value");
      return write(argv[2], compression, chunk_size, seed);
    }
    std::cerr << usage;
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "mcap_peer: " << e.what() << "\n";
    return 2;
  }
}
