// MCAP writer (vsgrasp/rosbag2/mcap.h): chunked, indexed, with a summary and
// every CRC, from the specification at https://mcap.dev/spec.
//
// Layout: Header; then chunks, each holding the Schema and Channel records its
// messages need (so each chunk reads on its own) and followed by one
// MessageIndex per channel; Attachment and Metadata records between chunks;
// DataEnd; the summary (schemas, channels, statistics, chunk, attachment and
// metadata indexes); one SummaryOffset per group; Footer; magic.
#include <fcntl.h>
#include <lz4frame.h>
#include <unistd.h>
#include <zstd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <set>
#include <string_view>

#include "mcap_format.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/rosbag2/mcap.h"

namespace vsgrasp::mcap {

namespace f = format;

namespace {

// Appends records to a byte buffer: begin() writes the opcode and a length
// that end() fills in.
class RecordBuilder {
 public:
  explicit RecordBuilder(Bytes& out) : out_(out) {}
  RecordBuilder& begin(Opcode op) {
    out_.push_back(std::uint8_t(op));
    start_ = out_.size();
    return u64(0);
  }
  void end() { f::putU64(out_.data() + start_, std::uint64_t(out_.size() - start_ - 8)); }
  RecordBuilder& u8(std::uint8_t v) {
    out_.push_back(v);
    return *this;
  }
  RecordBuilder& u16(std::uint16_t v) { return fixed(&v, 2); }
  RecordBuilder& u32(std::uint32_t v) { return fixed(&v, 4); }
  RecordBuilder& u64(std::uint64_t v) { return fixed(&v, 8); }
  RecordBuilder& raw(const void* p, std::size_t n) {
    const auto* b = static_cast<const std::uint8_t*>(p);
    out_.insert(out_.end(), b, b + n);
    return *this;
  }
  RecordBuilder& str(std::string_view s) { return u32(std::uint32_t(s.size())).raw(s.data(), s.size()); }
  RecordBuilder& stringMap(const StringMap& m) {
    const std::size_t at = out_.size();
    u32(0);
    for (const auto& [k, v] : m) str(k).str(v);
    f::putU32(out_.data() + at, std::uint32_t(out_.size() - at - 4));
    return *this;
  }
  RecordBuilder& idMap(const std::map<std::uint16_t, std::uint64_t>& m) {
    u32(std::uint32_t(m.size() * 10));
    for (const auto& [k, v] : m) u16(k).u64(v);
    return *this;
  }
  std::size_t size() const { return out_.size(); }

 private:
  RecordBuilder& fixed(const void* v, std::size_t n) {  // little-endian hosts, see mcap_format.h
    return raw(v, n);
  }
  Bytes& out_;
  std::size_t start_ = 0;
};

// Buffered writes to a file descriptor with a running CRC of every byte.
class Output {
 public:
  void open(const std::string& path, const std::string& name) {
    name_ = name;
    fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd_ < 0) throw Error(name + ": cannot create " + path + ": " + std::strerror(errno));
    buf_.reserve(kBuffer);
  }
  ~Output() { closeFd(); }
  void write(const std::uint8_t* p, std::size_t n) {
    crc_ = f::crc32Update(crc_, p, n);
    pos_ += n;
    if (buf_.size() + n > kBuffer || n >= kBuffer / 2) flush();
    if (n >= kBuffer / 2)
      writeAll(p, n);  // large payloads straight from the caller's memory
    else
      buf_.insert(buf_.end(), p, p + n);
  }
  void write(const Bytes& b) { write(b.data(), b.size()); }
  std::uint64_t pos() const { return pos_; }
  std::uint32_t crc() const { return crc_; }
  void restartCrc() { crc_ = 0; }
  void flush() {
    writeAll(buf_.data(), buf_.size());
    buf_.clear();
  }
  void close() {
    flush();
    const int fd = fd_;
    fd_ = -1;
    if (::close(fd) != 0) throw Error(name_ + ": cannot write: " + std::strerror(errno));
  }
  void closeFd() {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
  }

 private:
  static constexpr std::size_t kBuffer = 1 << 20;
  void writeAll(const std::uint8_t* p, std::size_t n) {
    while (n > 0) {
      const ssize_t w = ::write(fd_, p, n);
      if (w < 0 && errno == EINTR) continue;
      if (w <= 0) throw Error(name_ + ": cannot write: " + std::strerror(errno));
      p += w;
      n -= std::size_t(w);
    }
  }
  std::string name_;
  int fd_ = -1;
  std::vector<std::uint8_t> buf_;
  std::uint64_t pos_ = 0;
  std::uint32_t crc_ = 0;
};

struct Group {
  Opcode op;
  std::uint64_t start = 0, length = 0;
};

}  // namespace

struct McapWriter::Impl {
  std::string path, tmp;
  McapWriteOptions options;
  Output out;
  bool closed = false;

  std::vector<Schema> schemas;  // id = index + 1
  std::vector<Channel> channels;
  std::set<std::uint16_t> schemas_written, channels_written;  // in the data section anywhere

  // The open chunk.
  Bytes chunk;
  std::set<std::uint16_t> chunk_schemas, chunk_channels;
  std::map<std::uint16_t, std::vector<std::pair<std::uint64_t, std::uint64_t>>> chunk_index;
  std::uint64_t chunk_start = 0, chunk_end = 0;
  bool chunk_has_messages = false;
  Bytes compressed, record;
  ZSTD_CCtx* zstd = nullptr;

  Statistics stats;
  std::vector<ChunkIndex> chunk_indexes;
  std::vector<AttachmentIndex> attachment_indexes;
  std::vector<MetadataIndex> metadata_indexes;

  ~Impl() {
    if (zstd) ZSTD_freeCCtx(zstd);
  }
  void addSchemaRecord(Bytes& to, const Schema& s) const;
  void addChannelRecord(Bytes& to, const Channel& c) const;
  void useChannel(std::uint16_t id);
  void writeChunk();
  std::pair<const std::uint8_t*, std::size_t> compress();
  void writeMessageIndexes(ChunkIndex& ci);
  void writeRecord() {
    out.write(record);
    record.clear();
  }
  void writeSummary();
  Group writeGroup(Opcode op, const std::function<void(RecordBuilder&)>& records);
  [[noreturn]] void fail(const std::string& what) const { throw Error(path + ": " + what); }
};

void McapWriter::Impl::addSchemaRecord(Bytes& to, const Schema& s) const {
  RecordBuilder b(to);
  b.begin(Opcode::Schema).u16(s.id).str(s.name).str(s.encoding).u32(std::uint32_t(s.data.size()));
  b.raw(s.data.data(), s.data.size()).end();
}

void McapWriter::Impl::addChannelRecord(Bytes& to, const Channel& c) const {
  RecordBuilder b(to);
  b.begin(Opcode::Channel).u16(c.id).u16(c.schema_id).str(c.topic).str(c.message_encoding);
  b.stringMap(c.metadata).end();
}

// The channel's Schema and Channel records into the open chunk, once per chunk.
void McapWriter::Impl::useChannel(std::uint16_t id) {
  if (chunk_channels.count(id)) return;
  const Channel& c = channels[id - 1];
  if (c.schema_id != 0 && chunk_schemas.insert(c.schema_id).second) {
    addSchemaRecord(chunk, schemas[c.schema_id - 1]);
    schemas_written.insert(c.schema_id);
  }
  addChannelRecord(chunk, c);
  chunk_channels.insert(id);
  channels_written.insert(id);
}

std::pair<const std::uint8_t*, std::size_t> McapWriter::Impl::compress() {
  if (options.compression.empty()) return {chunk.data(), chunk.size()};
  if (options.compression == "lz4") {
    LZ4F_preferences_t prefs{};
    prefs.frameInfo.contentSize = chunk.size();
    compressed.resize(LZ4F_compressFrameBound(chunk.size(), &prefs));
    const std::size_t n = LZ4F_compressFrame(compressed.data(), compressed.size(), chunk.data(), chunk.size(), &prefs);
    if (LZ4F_isError(n)) fail(std::string("lz4 compression failed: ") + LZ4F_getErrorName(n));
    return {compressed.data(), n};
  }
  if (!zstd && !(zstd = ZSTD_createCCtx())) fail("cannot start zstd");
  compressed.resize(ZSTD_compressBound(chunk.size()));
  const std::size_t n =
      ZSTD_compressCCtx(zstd, compressed.data(), compressed.size(), chunk.data(), chunk.size(), options.zstd_level);
  if (ZSTD_isError(n)) fail(std::string("zstd compression failed: ") + ZSTD_getErrorName(n));
  return {compressed.data(), n};
}

void McapWriter::Impl::writeChunk() {
  if (chunk.empty()) return;
  ChunkIndex ci;
  ci.message_start_time = chunk_has_messages ? chunk_start : 0;
  ci.message_end_time = chunk_has_messages ? chunk_end : 0;
  ci.chunk_start_offset = out.pos();
  ci.compression = options.compression;
  ci.uncompressed_size = chunk.size();
  const std::uint32_t crc = f::crc32(chunk.data(), chunk.size());
  const auto [data, n] = compress();
  ci.compressed_size = n;
  RecordBuilder b(record);
  b.begin(Opcode::Chunk).u64(ci.message_start_time).u64(ci.message_end_time).u64(chunk.size()).u32(crc);
  b.str(ci.compression).u64(n);
  f::putU64(record.data() + 1, std::uint64_t(record.size() - f::kRecordPrefix + n));
  writeRecord();
  out.write(data, n);
  ci.chunk_length = out.pos() - ci.chunk_start_offset;
  writeMessageIndexes(ci);
  chunk_indexes.push_back(std::move(ci));
  ++stats.chunk_count;
  chunk.clear();
  chunk_schemas.clear();
  chunk_channels.clear();
  chunk_index.clear();
  chunk_has_messages = false;
}

void McapWriter::Impl::writeMessageIndexes(ChunkIndex& ci) {
  const std::uint64_t start = out.pos();
  for (const auto& [channel, entries] : chunk_index) {
    ci.message_index_offsets[channel] = out.pos();
    RecordBuilder b(record);
    b.begin(Opcode::MessageIndex).u16(channel).u32(std::uint32_t(entries.size() * 16));
    for (const auto& [log_time, offset] : entries) b.u64(log_time).u64(offset);
    b.end();
    writeRecord();
  }
  ci.message_index_length = out.pos() - start;
}

Group McapWriter::Impl::writeGroup(Opcode op, const std::function<void(RecordBuilder&)>& records) {
  RecordBuilder b(record);
  records(b);
  Group g{op, out.pos(), record.size()};
  writeRecord();
  return g;
}

void McapWriter::Impl::writeSummary() {
  std::vector<Group> groups;
  groups.push_back(writeGroup(Opcode::Schema, [&](RecordBuilder&) {
    for (const Schema& s : schemas) addSchemaRecord(record, s);
  }));
  groups.push_back(writeGroup(Opcode::Channel, [&](RecordBuilder&) {
    for (const Channel& c : channels) addChannelRecord(record, c);
  }));
  groups.push_back(writeGroup(Opcode::Statistics, [&](RecordBuilder& b) {
    const Statistics& s = stats;
    b.begin(Opcode::Statistics).u64(s.message_count).u16(s.schema_count).u32(s.channel_count);
    b.u32(s.attachment_count).u32(s.metadata_count).u32(s.chunk_count).u64(s.message_start_time);
    b.u64(s.message_end_time).idMap(s.channel_message_counts).end();
  }));
  groups.push_back(writeGroup(Opcode::ChunkIndex, [&](RecordBuilder& b) {
    for (const ChunkIndex& c : chunk_indexes) {
      b.begin(Opcode::ChunkIndex).u64(c.message_start_time).u64(c.message_end_time).u64(c.chunk_start_offset);
      b.u64(c.chunk_length).idMap(c.message_index_offsets).u64(c.message_index_length).str(c.compression);
      b.u64(c.compressed_size).u64(c.uncompressed_size).end();
    }
  }));
  groups.push_back(writeGroup(Opcode::AttachmentIndex, [&](RecordBuilder& b) {
    for (const AttachmentIndex& a : attachment_indexes) {
      b.begin(Opcode::AttachmentIndex).u64(a.offset).u64(a.length).u64(a.log_time).u64(a.create_time);
      b.u64(a.data_size).str(a.name).str(a.media_type).end();
    }
  }));
  groups.push_back(writeGroup(Opcode::MetadataIndex, [&](RecordBuilder& b) {
    for (const MetadataIndex& m : metadata_indexes)
      b.begin(Opcode::MetadataIndex).u64(m.offset).u64(m.length).str(m.name).end();
  }));
  const std::uint64_t summary_offset_start = out.pos();
  for (const Group& g : groups) {
    if (g.length == 0) continue;
    RecordBuilder(record).begin(Opcode::SummaryOffset).u8(std::uint8_t(g.op)).u64(g.start).u64(g.length).end();
    writeRecord();
  }
  // The summary CRC runs through the Footer's summary_offset_start.
  RecordBuilder(record).begin(Opcode::Footer).u64(groups.front().start).u64(summary_offset_start);
  f::putU64(record.data() + 1, f::kFooterContent);
  writeRecord();
  RecordBuilder(record).u32(out.crc());
  writeRecord();
  out.write(f::kMagic, f::kMagicSize);
}

McapWriter::McapWriter(const std::string& path, McapWriteOptions options) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.path = path;
  m.options = std::move(options);
  const std::string& c = m.options.compression;
  if (c != "" && c != "lz4" && c != "zstd") m.fail("compression \"" + c + "\" is not one of \"\", lz4 or zstd");
  namespace fs = std::filesystem;
  const fs::path dest(path);
  std::error_code ec;
  if (dest.has_parent_path() && !fs::is_directory(dest.parent_path(), ec))
    m.fail("folder " + dest.parent_path().string() + " does not exist");
  m.tmp = (dest.parent_path() / (".tmp-" + dest.filename().string())).string();
  m.out.open(m.tmp, path);
  m.out.write(f::kMagic, f::kMagicSize);
  RecordBuilder(m.record).begin(Opcode::Header).str(m.options.profile).str(m.options.library).end();
  m.writeRecord();
  m.chunk.reserve(std::size_t(std::min<std::uint64_t>(m.options.chunk_bytes, 64u << 20)) + 4096);
}

McapWriter::~McapWriter() {
  if (!impl_ || impl_->closed) return;
  impl_->out.closeFd();
  std::error_code ec;
  std::filesystem::remove(impl_->tmp, ec);
}

std::uint16_t McapWriter::addSchema(const std::string& name, const std::string& encoding, const std::string& data) {
  Impl& m = *impl_;
  if (m.closed) m.fail("addSchema after close()");
  if (m.schemas.size() >= 0xFFFF) m.fail("more than 65535 schemas");
  Schema s;
  s.id = std::uint16_t(m.schemas.size() + 1);
  s.name = name;
  s.encoding = encoding;
  s.data.assign(data.begin(), data.end());
  m.schemas.push_back(std::move(s));
  ++m.stats.schema_count;
  return m.schemas.back().id;
}

std::uint16_t McapWriter::addChannel(std::uint16_t schema_id, const std::string& topic,
                                     const std::string& message_encoding, const StringMap& metadata) {
  Impl& m = *impl_;
  if (m.closed) m.fail("addChannel after close()");
  if (schema_id > m.schemas.size()) m.fail("addChannel " + topic + ": no schema " + std::to_string(schema_id));
  if (m.channels.size() >= 0xFFFF) m.fail("more than 65535 channels");
  Channel c;
  c.id = std::uint16_t(m.channels.size() + 1);
  c.schema_id = schema_id;
  c.topic = topic;
  c.message_encoding = message_encoding;
  c.metadata = metadata;
  m.channels.push_back(std::move(c));
  ++m.stats.channel_count;
  return m.channels.back().id;
}

void McapWriter::write(std::uint16_t channel_id, std::uint64_t log_time, std::uint64_t publish_time,
                       const std::uint8_t* data, std::size_t size) {
  Impl& m = *impl_;
  if (m.closed) m.fail("write after close()");
  if (channel_id == 0 || channel_id > m.channels.size()) m.fail("write: no channel " + std::to_string(channel_id));
  m.useChannel(channel_id);
  const std::uint64_t offset = m.chunk.size();
  std::uint64_t& count = m.stats.channel_message_counts[channel_id];
  RecordBuilder b(m.chunk);
  b.begin(Opcode::Message).u16(channel_id).u32(std::uint32_t(count)).u64(log_time).u64(publish_time);
  b.raw(data, size).end();
  ++count;
  m.chunk_index[channel_id].emplace_back(log_time, offset);
  m.chunk_start = m.chunk_has_messages ? std::min(m.chunk_start, log_time) : log_time;
  m.chunk_end = m.chunk_has_messages ? std::max(m.chunk_end, log_time) : log_time;
  m.chunk_has_messages = true;
  Statistics& s = m.stats;
  s.message_start_time = s.message_count ? std::min(s.message_start_time, log_time) : log_time;
  s.message_end_time = s.message_count ? std::max(s.message_end_time, log_time) : log_time;
  ++s.message_count;
  if (m.chunk.size() >= m.options.chunk_bytes) m.writeChunk();
}

void McapWriter::addAttachment(const Attachment& a) {
  Impl& m = *impl_;
  if (m.closed) m.fail("addAttachment after close()");
  AttachmentIndex index{m.out.pos(), 0, a.log_time, a.create_time, a.data.size(), a.name, a.media_type};
  RecordBuilder b(m.record);
  b.begin(Opcode::Attachment).u64(a.log_time).u64(a.create_time).str(a.name).str(a.media_type);
  b.u64(a.data.size()).raw(a.data.data(), a.data.size());
  b.u32(f::crc32(m.record.data() + f::kRecordPrefix, m.record.size() - f::kRecordPrefix)).end();
  index.length = m.record.size();
  m.writeRecord();
  m.attachment_indexes.push_back(std::move(index));
  ++m.stats.attachment_count;
}

void McapWriter::addMetadata(const Metadata& md) {
  Impl& m = *impl_;
  if (m.closed) m.fail("addMetadata after close()");
  MetadataIndex index{m.out.pos(), 0, md.name};
  RecordBuilder(m.record).begin(Opcode::Metadata).str(md.name).stringMap(md.metadata).end();
  index.length = m.record.size();
  m.writeRecord();
  m.metadata_indexes.push_back(std::move(index));
  ++m.stats.metadata_count;
}

void McapWriter::close() {
  Impl& m = *impl_;
  if (m.closed) return;
  try {
    m.writeChunk();
    // Schemas and channels no message used: in the data section too, as the summary repeats them.
    for (const Schema& s : m.schemas)
      if (!m.schemas_written.count(s.id)) m.addSchemaRecord(m.record, s);
    for (const Channel& c : m.channels)
      if (!m.channels_written.count(c.id)) m.addChannelRecord(m.record, c);
    m.writeRecord();
    RecordBuilder(m.record).begin(Opcode::DataEnd).u32(m.out.crc()).end();
    m.writeRecord();
    m.out.restartCrc();
    m.writeSummary();
    m.out.close();
  } catch (...) {
    m.out.closeFd();
    std::error_code ec;
    std::filesystem::remove(m.tmp, ec);
    m.closed = true;
    throw;
  }
  m.closed = true;
  std::error_code ec;
  std::filesystem::rename(m.tmp, m.path, ec);
  if (ec) {
    std::filesystem::remove(m.tmp, ec);
    m.fail("cannot move the written file into place: " + ec.message());
  }
}

}  // namespace vsgrasp::mcap
