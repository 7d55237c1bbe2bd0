// The MCAP container (vsgrasp/rosbag2/mcap.h): the MCAP project's conformance
// suite (VSGRASP_DATA/mcap/conformance), round trips through our writer, and
// corrupt files, which must give vsgrasp::Error naming the file and record.
//
// The suite's .mcap files are stored with Git LFS; where a copy holds only the
// LFS pointer, the file is rebuilt here from its JSON with the suite's generator
// rules (tests/conformance/scripts/generate-inputs.ts upstream). The JSON holds
// the original's data_section_crc, summary_crc, offsets and lengths, so the
// record comparison passes only if the rebuilt bytes are the original's.
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <set>

#include "../../test_util.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/rosbag2/mcap.h"

namespace fs = std::filesystem;
using nlohmann::json;
using vsgrasp::test::TempDir;

namespace vsgrasp::mcap {
namespace {

// ---- Records as the conformance suite's JSON writes them ----

json str(std::uint64_t v) { return std::to_string(v); }
json bytesJson(const Bytes& b) {
  json a = json::array();
  for (std::uint8_t x : b) a.push_back(std::to_string(x));
  return a;
}
json mapJson(const StringMap& m) {
  json o = json::object();
  for (const auto& [k, v] : m) o[k] = v;
  return o;
}
json idMapJson(const std::map<std::uint16_t, std::uint64_t>& m) {
  json o = json::object();
  for (const auto& [k, v] : m) o[std::to_string(k)] = str(v);
  return o;
}
json recordJson(const char* type, std::vector<std::pair<std::string, json>> fields) {
  std::sort(fields.begin(), fields.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  json list = json::array();
  for (auto& [name, value] : fields) list.push_back(json::array({name, value}));
  return json{{"type", type}, {"fields", list}};
}

json jsonOf(const Header& r) { return recordJson("Header", {{"library", r.library}, {"profile", r.profile}}); }
json jsonOf(const Footer& r) {
  return recordJson("Footer", {{"summary_crc", str(r.summary_crc)},
                               {"summary_offset_start", str(r.summary_offset_start)},
                               {"summary_start", str(r.summary_start)}});
}
json jsonOf(const Schema& r) {
  return recordJson("Schema",
                    {{"data", bytesJson(r.data)}, {"encoding", r.encoding}, {"id", str(r.id)}, {"name", r.name}});
}
json jsonOf(const Channel& r) {
  return recordJson("Channel", {{"id", str(r.id)},
                                {"message_encoding", r.message_encoding},
                                {"metadata", mapJson(r.metadata)},
                                {"schema_id", str(r.schema_id)},
                                {"topic", r.topic}});
}
json jsonOf(const Message& r) {
  return recordJson("Message", {{"channel_id", str(r.channel_id)},
                                {"data", bytesJson(r.data)},
                                {"log_time", str(r.log_time)},
                                {"publish_time", str(r.publish_time)},
                                {"sequence", str(r.sequence)}});
}
json jsonOf(const Chunk&) { return recordJson("Chunk", {}); }
json jsonOf(const MessageIndex&) { return recordJson("MessageIndex", {}); }
json jsonOf(const ChunkIndex& r) {
  return recordJson("ChunkIndex", {{"chunk_length", str(r.chunk_length)},
                                   {"chunk_start_offset", str(r.chunk_start_offset)},
                                   {"compressed_size", str(r.compressed_size)},
                                   {"compression", r.compression},
                                   {"message_end_time", str(r.message_end_time)},
                                   {"message_index_length", str(r.message_index_length)},
                                   {"message_index_offsets", idMapJson(r.message_index_offsets)},
                                   {"message_start_time", str(r.message_start_time)},
                                   {"uncompressed_size", str(r.uncompressed_size)}});
}
json jsonOf(const Attachment& r) {
  return recordJson("Attachment", {{"create_time", str(r.create_time)},
                                   {"data", bytesJson(r.data)},
                                   {"log_time", str(r.log_time)},
                                   {"media_type", r.media_type},
                                   {"name", r.name}});
}
json jsonOf(const AttachmentIndex& r) {
  return recordJson("AttachmentIndex", {{"create_time", str(r.create_time)},
                                        {"data_size", str(r.data_size)},
                                        {"length", str(r.length)},
                                        {"log_time", str(r.log_time)},
                                        {"media_type", r.media_type},
                                        {"name", r.name},
                                        {"offset", str(r.offset)}});
}
json jsonOf(const Statistics& r) {
  return recordJson("Statistics", {{"attachment_count", str(r.attachment_count)},
                                   {"channel_count", str(r.channel_count)},
                                   {"channel_message_counts", idMapJson(r.channel_message_counts)},
                                   {"chunk_count", str(r.chunk_count)},
                                   {"message_count", str(r.message_count)},
                                   {"message_end_time", str(r.message_end_time)},
                                   {"message_start_time", str(r.message_start_time)},
                                   {"metadata_count", str(r.metadata_count)},
                                   {"schema_count", str(r.schema_count)}});
}
json jsonOf(const Metadata& r) { return recordJson("Metadata", {{"metadata", mapJson(r.metadata)}, {"name", r.name}}); }
json jsonOf(const MetadataIndex& r) {
  return recordJson("MetadataIndex", {{"length", str(r.length)}, {"name", r.name}, {"offset", str(r.offset)}});
}
json jsonOf(const SummaryOffset& r) {
  return recordJson("SummaryOffset", {{"group_length", str(r.group_length)},
                                      {"group_opcode", str(r.group_opcode)},
                                      {"group_start", str(r.group_start)}});
}
json jsonOf(const DataEnd& r) { return recordJson("DataEnd", {{"data_section_crc", str(r.data_section_crc)}}); }

json toJson(const Record& rec) {
  return std::visit([](const auto& r) { return jsonOf(r); }, rec);
}

// ---- A little MCAP encoder of the test's own (independent of the writer) ----

std::uint32_t crc32(const std::uint8_t* p, std::size_t n, std::uint32_t crc = 0) {
  crc = ~crc;
  for (std::size_t i = 0; i < n; ++i) {
    crc ^= p[i];
    for (int k = 0; k < 8; ++k) crc = (crc & 1) ? (crc >> 1) ^ 0xEDB88320u : crc >> 1;
  }
  return ~crc;
}
std::uint32_t crc32(const Bytes& b) { return crc32(b.data(), b.size()); }

const Bytes kMagic = {0x89, 'M', 'C', 'A', 'P', 0x30, '\r', '\n'};

struct Enc {
  Bytes b;
  Enc& u8(std::uint8_t v) {
    b.push_back(v);
    return *this;
  }
  Enc& uint(std::uint64_t v, int n) {
    for (int i = 0; i < n; ++i) b.push_back(std::uint8_t(v >> (8 * i)));
    return *this;
  }
  Enc& u16(std::uint64_t v) { return uint(v, 2); }
  Enc& u32(std::uint64_t v) { return uint(v, 4); }
  Enc& u64(std::uint64_t v) { return uint(v, 8); }
  Enc& raw(const Bytes& v) {
    b.insert(b.end(), v.begin(), v.end());
    return *this;
  }
  Enc& text(const std::string& s) { return u32(s.size()).raw(Bytes(s.begin(), s.end())); }
  // A record: begin() returns where its length goes, end() fills it in ("pad": three extra bytes).
  std::size_t begin(Opcode op) {
    u8(std::uint8_t(op));
    u64(0);
    return b.size() - 8;
  }
  std::uint64_t end(std::size_t at, bool pad = false) {
    if (pad) u8(0x01).u8(0xFF).u8(0xFF);
    const std::uint64_t len = b.size() - at - 8;
    for (int i = 0; i < 8; ++i) b[at + i] = std::uint8_t(len >> (8 * i));
    return len + 9;
  }
  std::size_t size() const { return b.size(); }
};

// Fields of a conformance JSON record.
const json& field(const json& rec, const std::string& name) {
  for (const json& f : rec["fields"])
    if (f[0] == name) return f[1];
  throw std::runtime_error("no field " + name + " in " + rec.dump());
}
std::uint64_t num(const json& rec, const std::string& name) { return std::stoull(field(rec, name).get<std::string>()); }
std::string text(const json& rec, const std::string& name) { return field(rec, name).get<std::string>(); }
Bytes bytesOf(const json& rec, const std::string& name) {
  Bytes out;
  for (const json& v : field(rec, name)) out.push_back(std::uint8_t(std::stoul(v.get<std::string>())));
  return out;
}
void stringMap(Enc& e, const json& m) {
  Enc inner;
  for (const auto& [k, v] : m.items()) inner.text(k).text(v.get<std::string>());
  e.u32(inner.size()).raw(inner.b);
}

// The generator's records (padded only where it pads them).
void encodeSchema(Enc& e, const json& r, bool pad) {
  const std::size_t at = e.begin(Opcode::Schema);
  const Bytes data = bytesOf(r, "data");
  e.u16(num(r, "id")).text(text(r, "name")).text(text(r, "encoding")).u32(data.size()).raw(data);
  e.end(at, pad);
}
void encodeChannel(Enc& e, const json& r, bool pad) {
  const std::size_t at = e.begin(Opcode::Channel);
  e.u16(num(r, "id")).u16(num(r, "schema_id")).text(text(r, "topic")).text(text(r, "message_encoding"));
  stringMap(e, field(r, "metadata"));
  e.end(at, pad);
}
void encodeMessage(Enc& e, const json& r) {
  const std::size_t at = e.begin(Opcode::Message);
  e.u16(num(r, "channel_id")).u32(num(r, "sequence")).u64(num(r, "log_time")).u64(num(r, "publish_time"));
  e.raw(bytesOf(r, "data")).end(at);
}

// generate-inputs.ts's file layout for one feature set, from the data records.
class ConformanceBuilder {
 public:
  explicit ConformanceBuilder(std::set<std::string> features) : features_(std::move(features)) {}
  Bytes build(const json& records);

 private:
  bool has(const char* f) const { return features_.count(f) > 0; }
  void dataRecord(const json& r);
  void attachment(const json& r);
  void metadata(const json& r);
  void chunk();
  void summary();
  void footer(std::uint64_t summary_start, bool has_summary, std::uint64_t summary_offset_start);

  std::set<std::string> features_;
  bool pad_ = false;
  Enc out_, chunk_;
  std::vector<std::pair<std::uint16_t, std::vector<std::pair<std::uint64_t, std::uint64_t>>>> indexes_;
  std::vector<json> schemas_, channels_;
  std::vector<std::pair<std::uint16_t, std::uint64_t>> channel_counts_;
  std::uint64_t messages_ = 0, start_ = 0, end_ = 0, chunk_start_ = 0, chunk_end_ = 0;
  std::uint64_t attachments_ = 0, metadata_count_ = 0;
  Enc attachment_index_, metadata_index_, chunk_index_;
};

void ConformanceBuilder::dataRecord(const json& r) {
  const std::string type = r["type"];
  Enc& to = has("ch") ? chunk_ : out_;
  if (type == "Schema") {
    schemas_.push_back(r);
    encodeSchema(to, r, pad_ && !has("ch"));
  } else if (type == "Channel") {
    channels_.push_back(r);
    const auto id = std::uint16_t(num(r, "id"));
    if (has("ch") && has("mx") &&
        std::none_of(indexes_.begin(), indexes_.end(), [&](auto& i) { return i.first == id; }))
      indexes_.push_back({id, {}});
    encodeChannel(to, r, pad_ && !has("ch"));
  } else if (type == "Message") {
    const auto id = std::uint16_t(num(r, "channel_id"));
    const std::uint64_t t = num(r, "log_time");
    auto count = std::find_if(channel_counts_.begin(), channel_counts_.end(), [&](auto& c) { return c.first == id; });
    if (count == channel_counts_.end()) count = channel_counts_.insert(channel_counts_.end(), {id, 0});
    ++count->second;
    if (has("ch")) {
      chunk_start_ = messages_ == 0 ? t : std::min(chunk_start_, t);
      chunk_end_ = messages_ == 0 ? t : std::max(chunk_end_, t);
      auto i = std::find_if(indexes_.begin(), indexes_.end(), [&](auto& x) { return x.first == id; });
      if (has("mx") && i == indexes_.end()) i = indexes_.insert(indexes_.end(), {id, {}});
      if (has("mx")) i->second.emplace_back(t, chunk_.size());
    }
    start_ = messages_ == 0 ? t : std::min(start_, t);
    end_ = messages_ == 0 ? t : std::max(end_, t);
    ++messages_;
    encodeMessage(to, r);
  } else if (type == "Attachment") {
    attachment(r);
  } else if (type == "Metadata") {
    metadata(r);
  }
}

void ConformanceBuilder::attachment(const json& r) {
  ++attachments_;
  const std::uint64_t offset = out_.size();
  const std::size_t at = out_.begin(Opcode::Attachment);
  const Bytes data = bytesOf(r, "data");
  out_.u64(num(r, "log_time")).u64(num(r, "create_time")).text(text(r, "name")).text(text(r, "media_type"));
  out_.u64(data.size()).raw(data);
  out_.u32(crc32(out_.b.data() + at + 8, out_.size() - at - 8));
  const std::uint64_t length = out_.end(at, pad_);
  if (!has("ax")) return;
  const std::size_t ia = attachment_index_.begin(Opcode::AttachmentIndex);
  attachment_index_.u64(offset).u64(length).u64(num(r, "log_time")).u64(num(r, "create_time")).u64(data.size());
  attachment_index_.text(text(r, "name")).text(text(r, "media_type")).end(ia, pad_);
}

void ConformanceBuilder::metadata(const json& r) {
  ++metadata_count_;
  const std::uint64_t offset = out_.size();
  const std::size_t at = out_.begin(Opcode::Metadata);
  out_.text(text(r, "name"));
  stringMap(out_, field(r, "metadata"));
  const std::uint64_t length = out_.end(at, pad_);
  if (!has("mdx")) return;
  const std::size_t ia = metadata_index_.begin(Opcode::MetadataIndex);
  metadata_index_.u64(offset).u64(length).text(text(r, "name")).end(ia, pad_);
}

void ConformanceBuilder::chunk() {
  const std::uint64_t chunk_offset = out_.size();
  const std::size_t at = out_.begin(Opcode::Chunk);
  out_.u64(chunk_start_).u64(chunk_end_).u64(chunk_.size()).u32(crc32(chunk_.b)).text("");
  out_.u64(chunk_.size()).raw(chunk_.b);
  const std::uint64_t chunk_length = out_.end(at);
  Enc offsets;
  std::uint64_t index_length = 0;
  for (const auto& [id, entries] : indexes_) {
    offsets.u16(id).u64(out_.size());
    const std::size_t mi = out_.begin(Opcode::MessageIndex);
    out_.u16(id).u32(entries.size() * 16);
    for (const auto& [t, o] : entries) out_.u64(t).u64(o);
    index_length += out_.end(mi, pad_);
  }
  if (!has("chx")) return;
  const std::size_t ci = chunk_index_.begin(Opcode::ChunkIndex);
  chunk_index_.u64(chunk_start_).u64(chunk_end_).u64(chunk_offset).u64(chunk_length);
  chunk_index_.u32(offsets.size()).raw(offsets.b).u64(index_length).text("").u64(chunk_.size()).u64(chunk_.size());
  chunk_index_.end(ci, pad_);
}

void ConformanceBuilder::summary() {
  const std::uint64_t summary_start = out_.size();
  std::vector<std::tuple<Opcode, std::uint64_t, std::uint64_t>> groups;
  auto group = [&](Opcode op, const std::function<void()>& write) {
    const std::uint64_t start = out_.size();
    write();
    if (out_.size() != start) groups.emplace_back(op, start, out_.size() - start);
  };
  group(Opcode::Schema, [&] {
    for (const json& s : has("rsh") ? schemas_ : std::vector<json>{}) encodeSchema(out_, s, pad_);
  });
  group(Opcode::Channel, [&] {
    for (const json& c : has("rch") ? channels_ : std::vector<json>{}) encodeChannel(out_, c, pad_);
  });
  group(Opcode::Statistics, [&] {
    if (!has("st")) return;
    const std::size_t at = out_.begin(Opcode::Statistics);
    out_.u64(messages_).u16(schemas_.size()).u32(channels_.size()).u32(attachments_).u32(metadata_count_);
    out_.u32(has("ch") ? 1 : 0).u64(start_).u64(end_).u32(channel_counts_.size() * 10);
    for (const auto& [id, n] : channel_counts_) out_.u16(id).u64(n);
    out_.end(at, pad_);
  });
  group(Opcode::MetadataIndex, [&] { out_.raw(metadata_index_.b); });
  group(Opcode::AttachmentIndex, [&] { out_.raw(attachment_index_.b); });
  group(Opcode::ChunkIndex, [&] { out_.raw(chunk_index_.b); });
  const bool has_summary = out_.size() != summary_start;
  std::uint64_t summary_offset_start = 0;
  if (has("sum")) {
    summary_offset_start = out_.size();
    for (const auto& [op, start, length] : groups) {
      const std::size_t at = out_.begin(Opcode::SummaryOffset);
      out_.u8(std::uint8_t(op)).u64(start).u64(length).end(at, pad_);
    }
  }
  footer(summary_start, has_summary, summary_offset_start);
}

void ConformanceBuilder::footer(std::uint64_t summary_start, bool has_summary, std::uint64_t summary_offset_start) {
  const std::size_t crc_from = summary_start;
  out_.u8(std::uint8_t(Opcode::Footer)).u64(20).u64(has_summary ? summary_start : 0).u64(summary_offset_start);
  out_.u32(crc32(out_.b.data() + crc_from, out_.size() - crc_from));
  out_.raw(kMagic);
}

Bytes ConformanceBuilder::build(const json& records) {
  pad_ = has("pad");
  out_.raw(kMagic);
  const std::size_t h = out_.begin(Opcode::Header);
  out_.text("").text("").end(h, pad_);
  for (const json& r : records) {
    if (r["type"] == "DataEnd") break;
    dataRecord(r);
  }
  if (has("ch")) chunk();
  const std::uint32_t data_crc = crc32(out_.b);
  out_.u8(std::uint8_t(Opcode::DataEnd)).u64(4).u32(data_crc);
  summary();
  return out_.b;
}

// ---- Helpers ----

Bytes readFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return Bytes(std::istreambuf_iterator<char>(in), {});
}
// SHA-256 (FIPS 180-4), to check a rebuilt file against its LFS pointer's oid.
// The constants are the first 32 bits of the fractional parts of the square
// roots (h) and cube roots (k) of the first primes, computed here.
std::string sha256Hex(const Bytes& data) {
  std::vector<std::uint32_t> k, h;
  for (int n = 2; k.size() < 64; ++n) {
    bool prime = true;
    for (int d = 2; d * d <= n; ++d) prime = prime && n % d != 0;
    if (!prime) continue;
    auto frac32 = [](long double x) { return std::uint32_t((x - std::floor(x)) * 4294967296.0L); };
    if (h.size() < 8) h.push_back(frac32(std::sqrt((long double)n)));
    k.push_back(frac32(std::cbrt((long double)n)));
  }
  Bytes m = data;
  m.push_back(0x80);
  while (m.size() % 64 != 56) m.push_back(0);
  for (int i = 7; i >= 0; --i) m.push_back(std::uint8_t((std::uint64_t(data.size()) * 8) >> (8 * i)));
  auto rotr = [](std::uint32_t x, int n) { return (x >> n) | (x << (32 - n)); };
  for (std::size_t off = 0; off < m.size(); off += 64) {
    std::uint32_t w[64], v[8];
    for (int i = 0; i < 16; ++i)
      w[i] =
          std::uint32_t(m[off + 4 * i]) << 24 | m[off + 4 * i + 1] << 16 | m[off + 4 * i + 2] << 8 | m[off + 4 * i + 3];
    for (int i = 16; i < 64; ++i)
      w[i] = w[i - 16] + (rotr(w[i - 15], 7) ^ rotr(w[i - 15], 18) ^ (w[i - 15] >> 3)) + w[i - 7] +
             (rotr(w[i - 2], 17) ^ rotr(w[i - 2], 19) ^ (w[i - 2] >> 10));
    std::copy(h.begin(), h.end(), v);
    for (int i = 0; i < 64; ++i) {
      const std::uint32_t t1 =
          v[7] + (rotr(v[4], 6) ^ rotr(v[4], 11) ^ rotr(v[4], 25)) + ((v[4] & v[5]) ^ (~v[4] & v[6])) + k[i] + w[i];
      const std::uint32_t t2 =
          (rotr(v[0], 2) ^ rotr(v[0], 13) ^ rotr(v[0], 22)) + ((v[0] & v[1]) ^ (v[0] & v[2]) ^ (v[1] & v[2]));
      std::copy_backward(v, v + 7, v + 8);
      v[4] += t1;
      v[0] = t1 + t2;
    }
    for (int i = 0; i < 8; ++i) h[i] += v[i];
  }
  char hex[65];
  for (int i = 0; i < 8; ++i) std::snprintf(hex + 8 * i, 9, "%08x", h[i]);
  return hex;
}

// The "oid sha256:..." of a Git LFS pointer file.
std::string lfsOid(const Bytes& pointer) {
  const std::string text(pointer.begin(), pointer.end());
  const std::size_t at = text.find("oid sha256:");
  return at == std::string::npos ? "" : text.substr(at + 11, 64);
}

bool isLfsPointer(const Bytes& b) {
  static const std::string kLfs = "version https://git-lfs";
  return b.size() >= kLfs.size() && std::equal(kLfs.begin(), kLfs.end(), b.begin());
}

std::vector<json> streamedRecords(const McapReader& r) {
  std::vector<json> out;
  r.forEachRecord([&](const Record& rec) { out.push_back(toJson(rec)); });
  return out;
}

// The indexed view (messages() + read()) must list the stream's messages, sorted by log time.
void expectIndexedMatchesStream(McapReader& reader, const std::string& what) {
  std::vector<Message> streamed;
  reader.forEachRecord([&](const Record& rec) {
    if (auto* m = std::get_if<Message>(&rec)) streamed.push_back(*m);
  });
  std::stable_sort(streamed.begin(), streamed.end(),
                   [](const Message& a, const Message& b) { return a.log_time < b.log_time; });
  const std::vector<MessageRef>& refs = reader.messages();
  ASSERT_EQ(refs.size(), streamed.size()) << what;
  for (std::size_t i = 0; i < refs.size(); ++i) {
    const MessageView v = reader.read(refs[i]);
    const Message& s = streamed[i];
    EXPECT_EQ(refs[i].log_time, v.log_time) << what << " message " << i;
    EXPECT_EQ(refs[i].channel_id, v.channel_id) << what << " message " << i;
    EXPECT_TRUE(v.channel_id == s.channel_id && v.sequence == s.sequence && v.log_time == s.log_time &&
                v.publish_time == s.publish_time && Bytes(v.data, v.data + v.size) == s.data)
        << what << " message " << i << " differs from the stream's";
  }
}

struct FeatureCount {
  int passed = 0, total = 0;
};

// One conformance file: true when its records are the JSON's.
bool checkConformanceFile(const fs::path& mcap, bool& rebuilt, std::map<std::string, FeatureCount>& counts) {
  const json expected = json::parse(std::ifstream(fs::path(mcap).replace_extension(".json")));
  std::set<std::string> features;
  for (const json& feat : expected["meta"]["variant"]["features"]) features.insert(feat.get<std::string>());
  Bytes bytes = readFile(mcap.string());
  rebuilt = isLfsPointer(bytes);
  if (rebuilt) {
    const std::string oid = lfsOid(bytes);
    bytes = ConformanceBuilder(features).build(expected["records"]);
    EXPECT_EQ(sha256Hex(bytes), oid) << mcap.filename() << ": the rebuilt file is not the original";
  }
  bool ok = false;
  try {
    McapReader reader(bytes, mcap.filename().string());
    const std::vector<json> got = streamedRecords(reader);
    const json& want = expected["records"];
    std::size_t i = 0;
    while (i < got.size() && i < want.size() && got[i] == want[i]) ++i;
    ok = i == got.size() && i == want.size();
    if (!ok)
      ADD_FAILURE() << mcap.filename() << (rebuilt ? " (rebuilt)" : "") << ": record " << i << " differs:\n  got  "
                    << (i < got.size() ? got[i].dump() : "(none)") << "\n  want "
                    << (i < want.size() ? want[i].dump() : "(none)");
    expectIndexedMatchesStream(reader, mcap.filename().string());
  } catch (const Error& e) {
    ADD_FAILURE() << mcap.filename() << (rebuilt ? " (rebuilt)" : "") << ": " << e.what();
  }
  for (const std::string& feat : features) {
    counts[feat].total += 1;
    counts[feat].passed += ok;
  }
  return ok;
}

TEST(Mcap, Conformance) {
  const fs::path root = fs::path(VSGRASP_SHARED_DATA) / "mcap" / "conformance";
  if (!fs::is_directory(root))
    GTEST_SKIP() << "the MCAP conformance suite is not at " << root << " (scripts/fetch_datasets.sh fetches it)";
  std::vector<fs::path> files;
  for (const auto& e : fs::recursive_directory_iterator(root))
    if (e.path().extension() == ".mcap") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  ASSERT_FALSE(files.empty()) << "no .mcap under " << root;
  std::map<std::string, FeatureCount> counts;
  int passed = 0, rebuilt_count = 0;
  for (const fs::path& p : files) {
    bool rebuilt = false;
    passed += checkConformanceFile(p, rebuilt, counts);
    rebuilt_count += rebuilt;
  }
  std::printf(
      "MCAP conformance: %d of %zu files match (%d rebuilt from their JSON, as the copies are LFS pointers; "
      "each rebuilt file's sha256 is checked against its pointer's)\n",
      passed, files.size(), rebuilt_count);
  for (const auto& [feat, c] : counts) std::printf("  %-4s %3d / %3d\n", feat.c_str(), c.passed, c.total);
  EXPECT_EQ(std::size_t(passed), files.size());
}

TEST(Mcap, Sha256KnownAnswers) {
  EXPECT_EQ(sha256Hex({}), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(sha256Hex({'a', 'b', 'c'}), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
}

TEST(Mcap, ConformanceBuilderMatchesKnownCrcs) {
  // The rebuild's own check, without the reader: TenMessages' full variant's CRCs.
  const fs::path json_path =
      fs::path(VSGRASP_SHARED_DATA) / "mcap/conformance/TenMessages/TenMessages-ch-chx-mx-pad-rch-rsh-st-sum.json";
  if (!fs::exists(json_path)) GTEST_SKIP() << json_path << " not found (scripts/fetch_datasets.sh)";
  const json expected = json::parse(std::ifstream(json_path));
  std::set<std::string> features;
  for (const json& feat : expected["meta"]["variant"]["features"]) features.insert(feat.get<std::string>());
  const Bytes b = ConformanceBuilder(features).build(expected["records"]);
  const json& footer = expected["records"].back();
  EXPECT_EQ(num(footer, "summary_crc"), std::uint32_t(b[b.size() - 12] | b[b.size() - 11] << 8 |
                                                      b[b.size() - 10] << 16 | std::uint32_t(b[b.size() - 9]) << 24));
}

// ---- Round trips through our writer ----

Bytes bytesOf(const std::string& s) { return Bytes(s.begin(), s.end()); }

struct Sample {
  std::vector<Schema> schemas;
  std::vector<Channel> channels;
  std::vector<Message> messages;  // in write order
  std::vector<Attachment> attachments;
  std::vector<Metadata> metadata;
};

Bytes pattern(std::size_t n, std::uint32_t seed) {
  Bytes b(n);
  std::mt19937 rng(seed);
  for (std::size_t i = 0; i < n; i += 64) b[i] = std::uint8_t(rng());  // compressible, not constant
  for (std::size_t i = 0; i < n; ++i) b[i] = std::uint8_t(b[i - i % 64] + i % 7);
  return b;
}

// Three channels (one without a schema), log times out of order and with ties.
Sample writeSample(const std::string& path, const McapWriteOptions& opt, int count, std::size_t size,
                   bool extras = true) {
  Sample s;
  McapWriter w(path, opt);
  const std::uint16_t cloud = w.addSchema("sensor_msgs/msg/PointCloud2", "ros2msg", "uint32 height\nuint32 width");
  const std::uint16_t image = w.addSchema("sensor_msgs/msg/Image", "ros2msg", "uint32 height");
  s.schemas = {Schema{cloud, "sensor_msgs/msg/PointCloud2", "ros2msg", bytesOf("uint32 height\nuint32 width")},
               Schema{image, "sensor_msgs/msg/Image", "ros2msg", bytesOf("uint32 height")}};
  const StringMap qos = {{"offered_qos_profiles", "- history: 3"}};
  s.channels = {Channel{w.addChannel(cloud, "/points", "cdr", qos), cloud, "/points", "cdr", qos},
                Channel{w.addChannel(image, "/image", "cdr"), image, "/image", "cdr", {}},
                Channel{w.addChannel(0, "/log", "json"), 0, "/log", "json", {}}};
  std::vector<std::uint32_t> sequence(4, 0);
  for (int i = 0; i < count; ++i) {
    const std::uint16_t ch = std::uint16_t(1 + i % 3);
    const std::uint64_t t = 1000 + std::uint64_t((i * 7919) % 50) * 10;  // repeats: ties
    Message m{ch, sequence[ch]++, t, t + 5, pattern(ch == 3 ? 17 : size, std::uint32_t(i))};
    w.write(m.channel_id, m.log_time, m.publish_time, m.data.data(), m.data.size());
    s.messages.push_back(std::move(m));
    if (extras && i == count / 2) {
      s.attachments.push_back(Attachment{7, 3, "calib.yaml", "text/yaml", bytesOf("fx: 500\n"), 0});
      w.addAttachment(s.attachments.back());
      s.metadata.push_back(Metadata{"run", {{"robot", "panda"}, {"site", "lab"}}});
      w.addMetadata(s.metadata.back());
    }
  }
  if (extras) {
    s.attachments.push_back(Attachment{9, 0, "empty.bin", "application/octet-stream", {}, 0});
    w.addAttachment(s.attachments.back());
  }
  w.close();
  return s;
}

void expectStatistics(const McapReader& r, const Sample& s, const std::string& what) {
  ASSERT_TRUE(r.statistics().has_value()) << what;
  const Statistics& st = *r.statistics();
  EXPECT_EQ(st.message_count, s.messages.size()) << what;
  EXPECT_EQ(st.schema_count, s.schemas.size()) << what;
  EXPECT_EQ(st.channel_count, s.channels.size()) << what;
  EXPECT_EQ(st.attachment_count, s.attachments.size()) << what;
  EXPECT_EQ(st.metadata_count, s.metadata.size()) << what;
  EXPECT_EQ(st.chunk_count > 0, !s.messages.empty()) << what;
  std::map<std::uint16_t, std::uint64_t> counts;
  std::uint64_t lo = ~0ull, hi = 0;
  for (const Message& m : s.messages) {
    ++counts[m.channel_id];
    lo = std::min(lo, m.log_time);
    hi = std::max(hi, m.log_time);
  }
  EXPECT_EQ(st.channel_message_counts, counts) << what;
  EXPECT_EQ(st.message_start_time, s.messages.empty() ? 0 : lo) << what;
  EXPECT_EQ(st.message_end_time, hi) << what;
}

void expectReadsAsWritten(const std::string& path, const Sample& s, const std::string& what) {
  McapReader r(path);
  ASSERT_EQ(r.schemas().size(), s.schemas.size()) << what;
  for (const Schema& want : s.schemas) {
    const Schema& got = r.schemas().at(want.id);
    EXPECT_TRUE(got.name == want.name && got.encoding == want.encoding && got.data == want.data) << what;
  }
  ASSERT_EQ(r.channels().size(), s.channels.size()) << what;
  for (const Channel& want : s.channels) {
    const Channel& got = r.channels().at(want.id);
    EXPECT_TRUE(got.schema_id == want.schema_id && got.topic == want.topic &&
                got.message_encoding == want.message_encoding && got.metadata == want.metadata)
        << what << " channel " << want.id;
  }
  std::vector<Message> sorted = s.messages;
  std::stable_sort(sorted.begin(), sorted.end(), [](auto& a, auto& b) { return a.log_time < b.log_time; });
  ASSERT_EQ(r.messages().size(), sorted.size()) << what;
  for (std::size_t i = 0; i < sorted.size(); ++i) {
    const MessageView v = r.read(r.messages()[i]);
    const Message& m = sorted[i];
    ASSERT_TRUE(v.channel_id == m.channel_id && v.sequence == m.sequence && v.log_time == m.log_time &&
                v.publish_time == m.publish_time && v.size == m.data.size() &&
                std::equal(m.data.begin(), m.data.end(), v.data))
        << what << " message " << i;
  }
  const std::vector<Attachment> attachments = r.attachments();
  ASSERT_EQ(attachments.size(), s.attachments.size()) << what;
  for (std::size_t i = 0; i < attachments.size(); ++i) {
    const Attachment& a = attachments[i];
    const Attachment& b = s.attachments[i];
    EXPECT_TRUE(a.name == b.name && a.media_type == b.media_type && a.log_time == b.log_time &&
                a.create_time == b.create_time && a.data == b.data && a.crc != 0)
        << what << " attachment " << i;
  }
  const std::vector<Metadata> metadata = r.metadata();
  ASSERT_EQ(metadata.size(), s.metadata.size()) << what;
  for (std::size_t i = 0; i < metadata.size(); ++i)
    EXPECT_TRUE(metadata[i].name == s.metadata[i].name && metadata[i].metadata == s.metadata[i].metadata) << what;
  expectStatistics(r, s, what);
  expectIndexedMatchesStream(r, what);  // forEachRecord with every CRC checked
}

TEST(Mcap, RoundTripEachCompressionAndChunkSize) {
  TempDir dir;
  for (const std::string compression : {"", "lz4", "zstd"}) {
    for (const std::uint64_t chunk_bytes : {std::uint64_t(300), std::uint64_t(4) << 20}) {
      McapWriteOptions opt;
      opt.compression = compression;
      opt.chunk_bytes = chunk_bytes;
      const std::string what = "compression '" + compression + "', chunk_bytes " + std::to_string(chunk_bytes);
      const std::string path = dir / "round.mcap";
      const Sample s = writeSample(path, opt, 90, 100);
      expectReadsAsWritten(path, s, what);
      const std::optional<Statistics> stats = McapReader(path).statistics();
      if (chunk_bytes == 300) {
        EXPECT_GT(stats->chunk_count, 20u) << what;
      } else {
        EXPECT_EQ(stats->chunk_count, 1u) << what;
      }
    }
  }
  // Nothing but the file itself: the temporary was renamed.
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.path()), fs::directory_iterator()), 1);
}

TEST(Mcap, RoundTripBigMessages) {
  TempDir dir;
  for (const std::string compression : {"", "lz4", "zstd"}) {
    McapWriteOptions opt;
    opt.compression = compression;
    const std::string path = dir / "big.mcap";
    const Sample s = writeSample(path, opt, 6, std::size_t(3) << 20, false);
    expectReadsAsWritten(path, s, "big messages, compression '" + compression + "'");
  }
}

TEST(Mcap, RoundTripEmptyFile) {
  TempDir dir;
  McapWriter w(dir / "empty.mcap");
  w.close();
  McapReader r(dir / "empty.mcap");
  EXPECT_EQ(r.header().profile, "ros2");
  EXPECT_EQ(r.header().library, "vsgrasp");
  EXPECT_TRUE(r.messages().empty() && r.channels().empty() && r.schemas().empty());
  EXPECT_TRUE(r.attachments().empty() && r.metadata().empty());
  ASSERT_TRUE(r.statistics().has_value());
  EXPECT_EQ(r.statistics()->message_count, 0u);
  std::vector<std::string> types;
  r.forEachRecord([&](const Record& rec) { types.push_back(toJson(rec)["type"]); });
  EXPECT_EQ(types, (std::vector<std::string>{"Header", "DataEnd", "Statistics", "SummaryOffset", "Footer"}));
}

TEST(Mcap, WriterLeavesNothingHalfWritten) {
  TempDir dir;
  {
    McapWriter w(dir / "abandoned.mcap");
    const std::uint16_t ch = w.addChannel(0, "/t", "json");
    w.write(ch, 1, 1, reinterpret_cast<const std::uint8_t*>("{}"), 2);
  }  // no close(): the temporary goes, nothing appears
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.path()), fs::directory_iterator()), 0);
  McapWriteOptions opt;
  opt.compression = "brotli";
  EXPECT_ERROR_MENTIONS(McapWriter(dir / "x.mcap", opt), "x.mcap", "brotli");
  EXPECT_ERROR_MENTIONS(McapWriter(dir / "missing/x.mcap"), "missing");
  McapWriter w(dir / "ids.mcap");
  EXPECT_ERROR_MENTIONS(w.addChannel(4, "/t", "cdr"), "ids.mcap", "schema 4");
  EXPECT_ERROR_MENTIONS(w.write(9, 0, 0, nullptr, 0), "ids.mcap", "channel 9");
}

TEST(Mcap, ReaderSkipsUnknownRecordsAndReadsUnchunkedMessages) {
  Enc e;
  e.raw(kMagic);
  std::size_t at = e.begin(Opcode::Header);
  e.text("").text("lib").end(at, true);
  e.u8(0x80).u64(3).u8(1).u8(2).u8(3);  // a private record
  e.u8(0x42).u64(0);                    // a reserved opcode
  at = e.begin(Opcode::Channel);
  e.u16(1).u16(0).text("/t").text("json").u32(0).end(at, true);
  at = e.begin(Opcode::Message);
  e.u16(1).u32(0).u64(5).u64(5).raw(bytesOf("{}")).end(at);
  const std::uint32_t data_crc = crc32(e.b);
  e.u8(std::uint8_t(Opcode::DataEnd)).u64(4).u32(data_crc);
  e.u8(std::uint8_t(Opcode::Footer)).u64(20).u64(0).u64(0).u32(0).raw(kMagic);
  McapReader r(e.b, "hand.mcap");
  ASSERT_EQ(r.messages().size(), 1u);
  EXPECT_EQ(r.messages()[0].chunk_offset, MessageRef::kNoChunk);
  const MessageView v = r.read(r.messages()[0]);
  EXPECT_EQ(std::string(reinterpret_cast<const char*>(v.data), v.size), "{}");
  EXPECT_EQ(streamedRecords(r).size(), 5u);  // Header, Channel, Message, DataEnd, Footer
  EXPECT_EQ(opcodeName(0x80), "opcode 0x80");
  EXPECT_EQ(opcodeName(0x06), "Chunk");
}

// ---- Corrupt files ----

// A top-level record of a file: opcode, where it starts, content length.
struct Raw {
  std::uint8_t op;
  std::size_t offset;
  std::uint64_t length;
  std::size_t content() const { return offset + 9; }
};
std::vector<Raw> topLevel(const Bytes& b) {
  std::vector<Raw> out;
  for (std::size_t pos = 8; pos + 8 < b.size();) {
    std::uint64_t len = 0;
    for (int i = 0; i < 8; ++i) len |= std::uint64_t(b[pos + 1 + i]) << (8 * i);
    out.push_back(Raw{b[pos], pos, len});
    pos += 9 + len;
  }
  return out;
}
// The nth top-level record of type op (from the end when nth < 0).
Raw find(const Bytes& b, Opcode op, int nth = 0) {
  std::vector<Raw> all;
  for (const Raw& r : topLevel(b))
    if (r.op == std::uint8_t(op)) all.push_back(r);
  if (all.empty()) throw std::runtime_error("no " + opcodeName(std::uint8_t(op)));
  return nth >= 0 ? all.at(std::size_t(nth)) : all.at(all.size() - std::size_t(-nth));
}
void patch(Bytes& b, std::size_t at, std::uint64_t v, int n) {
  for (int i = 0; i < n; ++i) b.at(at + std::size_t(i)) = std::uint8_t(v >> (8 * i));
}
void zeroSummaryCrc(Bytes& b) { patch(b, b.size() - 12, 0, 4); }

// Everything a user of the reader calls.
void readEverything(const Bytes& b) {
  McapReader r(b, "corrupt.mcap");
  for (const MessageRef& m : r.messages()) r.read(m);
  r.attachments();
  r.metadata();
  r.forEachRecord([](const Record&) {});
}

Bytes sampleBytes(const TempDir& dir, const std::string& compression) {
  McapWriteOptions opt;
  opt.compression = compression;
  opt.chunk_bytes = 2000;
  writeSample(dir / "good.mcap", opt, 40, 120);
  const Bytes b = readFile(dir / "good.mcap");
  readEverything(b);  // the unmutated file is fine
  return b;
}

TEST(Mcap, CorruptTruncated) {
  TempDir dir;
  for (const std::string compression : {"", "zstd"}) {
    const Bytes good = sampleBytes(dir, compression);
    for (std::size_t n = 0; n < good.size(); n += 37) {
      const Bytes cut(good.begin(), good.begin() + std::ptrdiff_t(n));
      EXPECT_ERROR_MENTIONS(readEverything(cut), "corrupt.mcap");
    }
  }
}

TEST(Mcap, CorruptCrcs) {
  TempDir dir;
  const Bytes good = sampleBytes(dir, "");
  const Raw chunk = find(good, Opcode::Chunk, 1);
  Bytes b = good;
  b[chunk.content() + 40 + 30] ^= 0x10;  // inside the second chunk's records
  EXPECT_ERROR_MENTIONS(readEverything(b), "corrupt.mcap", "Chunk record at byte " + std::to_string(chunk.offset),
                        "uncompressed_crc");
  b = good;
  const Raw channel = find(good, Opcode::Channel, -1);  // the summary's last
  b[channel.content() + 8] ^= 0x01;                     // a letter of its topic
  EXPECT_ERROR_MENTIONS(readEverything(b), "corrupt.mcap", "Footer record", "summary_crc");
  b = good;
  b[8 + 9 + 4 + 4 + 4 + 1] ^= 0x20;  // a letter of the Header's library
  EXPECT_ERROR_MENTIONS(readEverything(b), "corrupt.mcap", "DataEnd record", "data_section_crc");
  b = good;
  const Raw att = find(good, Opcode::Attachment);
  b[att.content() + 16 + 4 + 10 + 4 + 9 + 8 + 5] ^= 0x01;  // its data "fx: 500\n" becomes "fx: 510\n"
  EXPECT_ERROR_MENTIONS(readEverything(b), "corrupt.mcap", "Attachment record at byte " + std::to_string(att.offset),
                        "crc");
  // A CRC of zero is "not written": the same flip then passes.
  patch(b, att.content() + att.length - 4, 0, 4);
  McapReader r(b, "corrupt.mcap");
  EXPECT_EQ(r.attachments().at(0).data, bytesOf("fx: 510\n"));
}

TEST(Mcap, CorruptCompressedChunk) {
  TempDir dir;
  for (const std::string compression : {"lz4", "zstd"}) {
    const Bytes good = sampleBytes(dir, compression);
    const Raw chunk = find(good, Opcode::Chunk, 1);
    const std::size_t header = chunk.content() + 28 + 4 + compression.size() + 8;
    const std::string where = "Chunk record at byte " + std::to_string(chunk.offset);
    Bytes b = good;
    b[header + 20] ^= 0x5A;  // inside the compressed records
    EXPECT_ERROR_MENTIONS(readEverything(b), "corrupt.mcap", where);
    b = good;
    patch(b, chunk.content() + 16, 9000000000000000000ull, 8);  // uncompressed_size
    EXPECT_ERROR_MENTIONS(readEverything(b), "corrupt.mcap", where, "uncompressed_size 9000000000000000000",
                          "max_chunk_bytes");
    b = good;
    std::uint64_t size = 0;
    for (int i = 0; i < 8; ++i) size |= std::uint64_t(good[chunk.content() + 16 + i]) << (8 * i);
    patch(b, chunk.content() + 16, size + 1, 8);
    EXPECT_ERROR_MENTIONS(readEverything(b), "corrupt.mcap", where, compression);
    b = good;
    patch(b, chunk.content() + 16, size - 1, 8);
    EXPECT_ERROR_MENTIONS(readEverything(b), "corrupt.mcap", where, compression);
  }
}

TEST(Mcap, CorruptStructure) {
  TempDir dir;
  const Bytes good = sampleBytes(dir, "");
  Bytes b = good;
  b[1] = 'X';
  EXPECT_ERROR_MENTIONS(readEverything(b), "corrupt.mcap", "magic");
  b = good;
  b.back() = 0;
  EXPECT_ERROR_MENTIONS(readEverything(b), "corrupt.mcap", "magic");
  b = good;
  const Raw chunk = find(good, Opcode::Chunk, 2);
  patch(b, chunk.offset + 1, std::uint64_t(1) << 62, 8);
  EXPECT_ERROR_MENTIONS(readEverything(b), "corrupt.mcap", "Chunk record at byte " + std::to_string(chunk.offset),
                        "length 4611686018427387904");
  b = good;
  const Raw index = find(good, Opcode::ChunkIndex, 1);
  patch(b, index.content() + 16, std::uint64_t(1) << 40, 8);  // chunk_start_offset
  zeroSummaryCrc(b);
  EXPECT_ERROR_MENTIONS(readEverything(b), "corrupt.mcap", "ChunkIndex record", "chunk_start_offset 1099511627776");
  b = good;
  patch(b, index.content() + 16, 8, 8);  // the Header, not a chunk
  zeroSummaryCrc(b);
  EXPECT_ERROR_MENTIONS(readEverything(b), "corrupt.mcap", "ChunkIndex record", "chunk_start_offset 8");
  b = good;
  patch(b, 8 + 9, 0xFFFFFF00u, 4);  // the Header's profile length
  EXPECT_ERROR_MENTIONS(readEverything(b), "corrupt.mcap", "Header record at byte 8", "profile length 4294967040");
  b = good;
  const Raw channel = find(good, Opcode::Channel, -1);
  patch(b, channel.content() + 4, 1000, 4);  // its topic length
  zeroSummaryCrc(b);
  EXPECT_ERROR_MENTIONS(readEverything(b), "corrupt.mcap", "Channel record at byte " + std::to_string(channel.offset),
                        "topic length 1000");
  b = good;
  const Raw footer = find(good, Opcode::Footer);
  patch(b, footer.content(), good.size() + 5, 8);  // summary_start
  EXPECT_ERROR_MENTIONS(readEverything(b), "corrupt.mcap", "Footer record", "summary_start");
}

TEST(Mcap, CorruptUnknownCompression) {
  Enc e;
  e.raw(kMagic);
  std::size_t at = e.begin(Opcode::Header);
  e.text("").text("").end(at);
  const std::size_t chunk_offset = e.size();
  at = e.begin(Opcode::Chunk);
  e.u64(0).u64(0).u64(10).u32(0).text("brotli").u64(4).u32(0xDEADBEEF).end(at);
  e.u8(std::uint8_t(Opcode::DataEnd)).u64(4).u32(0);
  e.u8(std::uint8_t(Opcode::Footer)).u64(20).u64(0).u64(0).u32(0).raw(kMagic);
  EXPECT_ERROR_MENTIONS(readEverything(e.b), "corrupt.mcap", "Chunk record at byte " + std::to_string(chunk_offset),
                        "compression \"brotli\"");
}

}  // namespace
}  // namespace vsgrasp::mcap
