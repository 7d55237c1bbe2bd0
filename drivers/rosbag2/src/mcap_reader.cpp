// MCAP reader (vsgrasp/rosbag2/mcap.h), from the specification at
// https://mcap.dev/spec. Every length, offset and count a file declares is
// checked against the bytes that are left before it is used.
#include <fcntl.h>
#include <lz4frame.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zstd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <string_view>
#include <tuple>
#include <unordered_set>

#include "mcap_format.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/rosbag2/mcap.h"

namespace vsgrasp::mcap {

namespace f = format;

std::string opcodeName(std::uint8_t op) {
  static const char* const kNames[] = {nullptr,      "Header",        "Footer",          "Schema",
                                       "Channel",    "Message",       "Chunk",           "MessageIndex",
                                       "ChunkIndex", "Attachment",    "AttachmentIndex", "Statistics",
                                       "Metadata",   "MetadataIndex", "SummaryOffset",   "DataEnd"};
  if (op >= 1 && op <= 0x0F) return kNames[op];
  char buf[16];
  std::snprintf(buf, sizeof buf, "opcode 0x%02X", unsigned(op));
  return buf;
}

namespace {

constexpr std::uint64_t kNoChunk = MessageRef::kNoChunk;

// Where a record is, for error messages; the text is only built when throwing.
struct Where {
  const std::string* file = nullptr;
  std::uint8_t op = 0;
  std::uint64_t offset = 0;        // of the record, in the file or in the chunk
  std::uint64_t chunk = kNoChunk;  // offset of the Chunk record holding it
};

std::string describe(const Where& w) {
  std::string s = *w.file + ": " + opcodeName(w.op) + " record at byte " + std::to_string(w.offset);
  if (w.chunk != kNoChunk) s += " of the Chunk at byte " + std::to_string(w.chunk);
  return s;
}

[[noreturn]] void fail(const Where& w, const std::string& what) { throw Error(describe(w) + ": " + what); }

std::string num(std::uint64_t v) { return std::to_string(v); }

// Reads a record's fields in order; extra bytes after the known fields are left unread.
class Fields {
 public:
  Fields(const std::uint8_t* p, std::uint64_t n, const Where& w) : p_(p), left_(n), w_(w) {}  // w is copied

  const std::uint8_t* take(std::uint64_t n, const char* field) {
    if (n > left_)
      fail(w_, std::string(field) + " needs " + num(n) + " bytes, " + num(left_) + " are left in the record");
    const std::uint8_t* q = p_;
    p_ += n;
    left_ -= n;
    return q;
  }
  std::uint8_t u8(const char* field) { return *take(1, field); }
  std::uint16_t u16(const char* field) { return f::getU16(take(2, field)); }
  std::uint32_t u32(const char* field) { return f::getU32(take(4, field)); }
  std::uint64_t u64(const char* field) { return f::getU64(take(8, field)); }

  // A length-prefixed run of bytes (uint32 or uint64 prefix).
  std::pair<const std::uint8_t*, std::uint64_t> run(std::uint64_t len, const char* field) {
    if (len > left_)
      fail(w_, std::string(field) + " length " + num(len) + " is more than the " + num(left_) +
                   " bytes left in the record");
    return {take(len, field), len};
  }
  std::string_view stringView(const char* field) {
    auto [q, n] = run(u32(field), field);
    return {reinterpret_cast<const char*>(q), std::size_t(n)};
  }
  std::string string(const char* field) { return std::string(stringView(field)); }
  Bytes bytes32(const char* field) {
    auto [q, n] = run(u32(field), field);
    return Bytes(q, q + n);
  }
  Bytes bytes64(const char* field) {
    auto [q, n] = run(u64(field), field);
    return Bytes(q, q + n);
  }
  // The map or array behind a uint32 byte length, as Fields of its own.
  Fields sub(const char* field) {
    auto [q, n] = run(u32(field), field);
    return Fields(q, n, w_);
  }
  StringMap stringMap(const char* field) {
    Fields m = sub(field);
    StringMap out;
    while (m.left_ > 0) {
      std::string key = m.string(field);
      out[std::move(key)] = m.string(field);
    }
    return out;
  }
  std::map<std::uint16_t, std::uint64_t> idMap(const char* field) {
    Fields m = sub(field);
    std::map<std::uint16_t, std::uint64_t> out;
    while (m.left_ > 0) {
      const std::uint16_t key = m.u16(field);
      out[key] = m.u64(field);
    }
    return out;
  }
  std::uint64_t left() const { return left_; }
  const std::uint8_t* here() const { return p_; }

 private:
  const std::uint8_t* p_;
  std::uint64_t left_;
  Where w_;
};

// One record's frame: opcode, content, and where it is.
struct RawRecord {
  std::uint8_t op = 0;
  const std::uint8_t* body = nullptr;
  std::uint64_t length = 0;
  std::uint64_t offset = 0;  // of the opcode byte
  std::uint64_t end() const { return offset + f::kRecordPrefix + length; }
};

// The record at `pos` of [base, base + end); `w` names the region for errors.
RawRecord frameAt(const std::uint8_t* base, std::uint64_t pos, std::uint64_t end, Where w) {
  w.offset = pos;
  if (end - pos < f::kRecordPrefix) {
    w.op = base[pos];
    fail(w, "record prefix needs 9 bytes, " + num(end - pos) + " are left");
  }
  RawRecord r;
  r.op = base[pos];
  r.offset = pos;
  r.length = f::getU64(base + pos + 1);
  r.body = base + pos + f::kRecordPrefix;
  w.op = r.op;
  if (r.length > end - pos - f::kRecordPrefix)
    fail(w, "length " + num(r.length) + " runs past the end of the " + (w.chunk == kNoChunk ? "file" : "chunk") + " (" +
                num(end - pos - f::kRecordPrefix) + " bytes left)");
  return r;
}

// An index entry of which only the place is known.
template <typename Index>
Index placeOf(const RawRecord& r) {
  Index i;
  i.offset = r.offset;
  i.length = r.end() - r.offset;
  return i;
}

Where whereOf(const std::string& file, const RawRecord& r, std::uint64_t chunk = kNoChunk) {
  return Where{&file, r.op, r.offset, chunk};
}

Header parseHeader(Fields& in) {
  Header h;
  h.profile = in.string("profile");
  h.library = in.string("library");
  return h;
}
Footer parseFooter(Fields& in) {
  Footer r;
  r.summary_start = in.u64("summary_start");
  r.summary_offset_start = in.u64("summary_offset_start");
  r.summary_crc = in.u32("summary_crc");
  return r;
}
Schema parseSchema(Fields& in) {
  Schema s;
  s.id = in.u16("id");
  s.name = in.string("name");
  s.encoding = in.string("encoding");
  s.data = in.bytes32("data");
  return s;
}
Channel parseChannel(Fields& in) {
  Channel c;
  c.id = in.u16("id");
  c.schema_id = in.u16("schema_id");
  c.topic = in.string("topic");
  c.message_encoding = in.string("message_encoding");
  c.metadata = in.stringMap("metadata");
  return c;
}
MessageView parseMessageView(Fields& in) {
  MessageView m;
  m.channel_id = in.u16("channel_id");
  m.sequence = in.u32("sequence");
  m.log_time = in.u64("log_time");
  m.publish_time = in.u64("publish_time");
  m.size = std::size_t(in.left());
  m.data = in.take(in.left(), "data");
  return m;
}
Message parseMessage(Fields& in) {
  const MessageView v = parseMessageView(in);
  return Message{v.channel_id, v.sequence, v.log_time, v.publish_time, Bytes(v.data, v.data + v.size)};
}

// A Chunk's fields, its records left where they are.
struct ChunkView {
  std::uint64_t message_start_time = 0, message_end_time = 0, uncompressed_size = 0;
  std::uint32_t uncompressed_crc = 0;
  std::string_view compression;
  const std::uint8_t* records = nullptr;
  std::uint64_t records_size = 0;
};
ChunkView parseChunkView(Fields& in) {
  ChunkView c;
  c.message_start_time = in.u64("message_start_time");
  c.message_end_time = in.u64("message_end_time");
  c.uncompressed_size = in.u64("uncompressed_size");
  c.uncompressed_crc = in.u32("uncompressed_crc");
  c.compression = in.stringView("compression");
  std::tie(c.records, c.records_size) = in.run(in.u64("records"), "records");
  return c;
}
MessageIndex parseMessageIndex(Fields& in) {
  MessageIndex m;
  m.channel_id = in.u16("channel_id");
  Fields a = in.sub("records");
  m.records.reserve(std::size_t(a.left() / 16));
  while (a.left() > 0) {
    const std::uint64_t t = a.u64("records");
    m.records.emplace_back(t, a.u64("records"));
  }
  return m;
}
ChunkIndex parseChunkIndex(Fields& in) {
  ChunkIndex c;
  c.message_start_time = in.u64("message_start_time");
  c.message_end_time = in.u64("message_end_time");
  c.chunk_start_offset = in.u64("chunk_start_offset");
  c.chunk_length = in.u64("chunk_length");
  c.message_index_offsets = in.idMap("message_index_offsets");
  c.message_index_length = in.u64("message_index_length");
  c.compression = in.string("compression");
  c.compressed_size = in.u64("compressed_size");
  c.uncompressed_size = in.u64("uncompressed_size");
  return c;
}
// The CRC covers every field before it: from the record's content start to here.
Attachment parseAttachment(Fields& in, const Where& w, bool check_crc) {
  const std::uint8_t* start = in.here();
  Attachment a;
  a.log_time = in.u64("log_time");
  a.create_time = in.u64("create_time");
  a.name = in.string("name");
  a.media_type = in.string("media_type");
  a.data = in.bytes64("data");
  const std::uint64_t covered = std::uint64_t(in.here() - start);
  a.crc = in.u32("crc");
  if (check_crc && a.crc != 0) {
    const std::uint32_t got = f::crc32(start, std::size_t(covered));
    if (got != a.crc) fail(w, "crc " + num(a.crc) + " does not match the content's CRC " + num(got));
  }
  return a;
}
AttachmentIndex parseAttachmentIndex(Fields& in) {
  AttachmentIndex a;
  a.offset = in.u64("offset");
  a.length = in.u64("length");
  a.log_time = in.u64("log_time");
  a.create_time = in.u64("create_time");
  a.data_size = in.u64("data_size");
  a.name = in.string("name");
  a.media_type = in.string("media_type");
  return a;
}
Statistics parseStatistics(Fields& in) {
  Statistics s;
  s.message_count = in.u64("message_count");
  s.schema_count = in.u16("schema_count");
  s.channel_count = in.u32("channel_count");
  s.attachment_count = in.u32("attachment_count");
  s.metadata_count = in.u32("metadata_count");
  s.chunk_count = in.u32("chunk_count");
  s.message_start_time = in.u64("message_start_time");
  s.message_end_time = in.u64("message_end_time");
  s.channel_message_counts = in.idMap("channel_message_counts");
  return s;
}
Metadata parseMetadata(Fields& in) {
  Metadata m;
  m.name = in.string("name");
  m.metadata = in.stringMap("metadata");
  return m;
}
MetadataIndex parseMetadataIndex(Fields& in) {
  MetadataIndex m;
  m.offset = in.u64("offset");
  m.length = in.u64("length");
  m.name = in.string("name");
  return m;
}
SummaryOffset parseSummaryOffset(Fields& in) {
  SummaryOffset s;
  s.group_opcode = in.u8("group_opcode");
  s.group_start = in.u64("group_start");
  s.group_length = in.u64("group_length");
  return s;
}

// Any known record but Message and Chunk (which callers read as views); nullopt for unknown opcodes.
std::optional<Record> parseRecord(const RawRecord& r, const Where& w, bool check_crcs) {
  Fields in(r.body, r.length, w);
  switch (Opcode(r.op)) {
    case Opcode::Header:
      return parseHeader(in);
    case Opcode::Footer:
      return parseFooter(in);
    case Opcode::Schema:
      return parseSchema(in);
    case Opcode::Channel:
      return parseChannel(in);
    case Opcode::Message:
      return parseMessage(in);
    case Opcode::MessageIndex:
      return parseMessageIndex(in);
    case Opcode::ChunkIndex:
      return parseChunkIndex(in);
    case Opcode::Attachment:
      return parseAttachment(in, w, check_crcs);
    case Opcode::AttachmentIndex:
      return parseAttachmentIndex(in);
    case Opcode::Statistics:
      return parseStatistics(in);
    case Opcode::Metadata:
      return parseMetadata(in);
    case Opcode::MetadataIndex:
      return parseMetadataIndex(in);
    case Opcode::SummaryOffset:
      return parseSummaryOffset(in);
    case Opcode::DataEnd:
      return DataEnd{in.u32("data_section_crc")};
    case Opcode::Chunk: {
      const ChunkView v = parseChunkView(in);
      return Chunk{v.message_start_time, v.message_end_time,         v.uncompressed_size,
                   v.uncompressed_crc,   std::string(v.compression), Bytes(v.records, v.records + v.records_size)};
    }
  }
  return std::nullopt;
}

// A growable buffer that is not zero-filled: decompression writes every byte.
struct Scratch {
  std::unique_ptr<std::uint8_t[]> data;
  std::size_t capacity = 0;
  std::uint8_t* reserve(std::size_t n) {
    if (n > capacity) {
      data.reset(new std::uint8_t[n]);
      capacity = n;
    }
    return data.get();
  }
};

void decompressLz4(const ChunkView& c, std::uint8_t* out, const Where& w) {
  LZ4F_dctx* ctx = nullptr;
  if (LZ4F_isError(LZ4F_createDecompressionContext(&ctx, LZ4F_VERSION))) fail(w, "cannot start lz4");
  std::unique_ptr<LZ4F_dctx, decltype(&LZ4F_freeDecompressionContext)> guard(ctx, LZ4F_freeDecompressionContext);
  std::uint64_t in_pos = 0, out_pos = 0;
  for (;;) {
    std::size_t in_n = std::size_t(c.records_size - in_pos), out_n = std::size_t(c.uncompressed_size - out_pos);
    const std::size_t hint = LZ4F_decompress(ctx, out + out_pos, &out_n, c.records + in_pos, &in_n, nullptr);
    if (LZ4F_isError(hint)) fail(w, std::string("lz4 records do not decompress: ") + LZ4F_getErrorName(hint));
    in_pos += in_n;
    out_pos += out_n;
    if (hint == 0) break;  // the frame ended
    if (in_n == 0 && out_n == 0) {
      if (in_pos == c.records_size)
        fail(w, "lz4 records end inside the frame, after " + num(out_pos) + " of uncompressed_size " +
                    num(c.uncompressed_size) + " bytes");
      fail(w, "lz4 records decompress to more than uncompressed_size " + num(c.uncompressed_size));
    }
  }
  if (out_pos != c.uncompressed_size)
    fail(w, "lz4 records decompress to " + num(out_pos) + " bytes, not uncompressed_size " + num(c.uncompressed_size));
}

// A frame that declares more than uncompressed_size is refused before the output is allocated.
void checkZstdContentSize(const ChunkView& c, const Where& w) {
  const unsigned long long declared = ZSTD_getFrameContentSize(c.records, std::size_t(c.records_size));
  if (declared == ZSTD_CONTENTSIZE_ERROR) fail(w, "zstd records do not start with a zstd frame");
  if (declared != ZSTD_CONTENTSIZE_UNKNOWN && declared > c.uncompressed_size)
    fail(w, "zstd frame holds " + num(declared) + " bytes, more than uncompressed_size " + num(c.uncompressed_size));
}

void decompressZstd(const ChunkView& c, std::uint8_t* out, const Where& w) {
  const std::size_t n = ZSTD_decompress(out, std::size_t(c.uncompressed_size), c.records, std::size_t(c.records_size));
  if (ZSTD_isError(n)) fail(w, std::string("zstd records do not decompress: ") + ZSTD_getErrorName(n));
  if (n != c.uncompressed_size)
    fail(w, "zstd records decompress to " + num(n) + " bytes, not uncompressed_size " + num(c.uncompressed_size));
}

// The most one compressed byte can stand for (lz4: 255 per length byte; zstd:
// a 4-byte RLE block gives 128 KiB), plus a frame's worth: a declared size
// beyond it is corrupt and never allocated.
std::uint64_t bestRatioLimit(std::string_view compression, std::uint64_t compressed) {
  const std::uint64_t ratio = compression == "lz4" ? 256 : 32768;
  return compressed > (std::uint64_t(1) << 40) ? ~std::uint64_t(0) : compressed * ratio + 1024;
}

// A chunk's uncompressed records: `c.records` itself, or decompressed into `scratch`.
std::pair<const std::uint8_t*, std::size_t> chunkRecords(const ChunkView& c, Scratch& scratch,
                                                         const McapReadOptions& opt, const Where& w) {
  if (c.compression != "" && c.compression != "lz4" && c.compression != "zstd")
    fail(w, "compression \"" + std::string(c.compression) + "\" is not one of \"\", lz4 or zstd");
  if (c.uncompressed_size > opt.max_chunk_bytes)
    fail(w,
         "uncompressed_size " + num(c.uncompressed_size) + " is more than max_chunk_bytes " + num(opt.max_chunk_bytes));
  if (c.compression.empty()) {
    if (c.uncompressed_size != c.records_size)
      fail(w, "uncompressed_size " + num(c.uncompressed_size) + " differs from the " + num(c.records_size) +
                  " bytes of uncompressed records");
    return {c.records, std::size_t(c.records_size)};
  }
  if (c.uncompressed_size > bestRatioLimit(c.compression, c.records_size))
    fail(w, "uncompressed_size " + num(c.uncompressed_size) + " is more than " + std::string(c.compression) +
                " can make of " + num(c.records_size) + " bytes");
  if (c.compression == "zstd") checkZstdContentSize(c, w);
  std::uint8_t* out = scratch.reserve(std::max<std::size_t>(1, std::size_t(c.uncompressed_size)));
  if (c.compression == "lz4")
    decompressLz4(c, out, w);
  else
    decompressZstd(c, out, w);
  return {out, std::size_t(c.uncompressed_size)};
}

void checkChunkCrc(const ChunkView& c, const std::uint8_t* data, std::size_t n, const Where& w) {
  if (c.uncompressed_crc == 0) return;
  const std::uint32_t got = f::crc32(data, n);
  if (got != c.uncompressed_crc)
    fail(w, "uncompressed_crc " + num(c.uncompressed_crc) + " does not match the records' CRC " + num(got));
}

// The file's bytes: a read-only mapping, or a buffer of our own.
class FileBytes {
 public:
  FileBytes() = default;
  FileBytes(const FileBytes&) = delete;
  FileBytes& operator=(const FileBytes&) = delete;
  ~FileBytes() {
    if (map_) ::munmap(map_, map_size_);
  }
  void adopt(Bytes owned) { owned_ = std::move(owned); }
  void open(const std::string& path) {
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) throw Error(path + ": cannot open: " + std::strerror(errno));
    struct stat st {};
    if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
      ::close(fd);
      throw Error(path + ": not a regular file");
    }
    map_size_ = std::size_t(st.st_size);
    void* m = map_size_ > 0 ? ::mmap(nullptr, map_size_, PROT_READ, MAP_PRIVATE, fd, 0) : MAP_FAILED;
    if (m != MAP_FAILED) {
      map_ = m;
    } else {
      readAll(fd, path);
    }
    ::close(fd);
  }
  const std::uint8_t* data() const { return map_ ? static_cast<const std::uint8_t*>(map_) : owned_.data(); }
  std::uint64_t size() const { return map_ ? map_size_ : owned_.size(); }

 private:
  void readAll(int fd, const std::string& path) {
    owned_.resize(map_size_);
    std::size_t got = 0;
    while (got < owned_.size()) {
      const ssize_t n = ::read(fd, owned_.data() + got, owned_.size() - got);
      if (n <= 0) {
        ::close(fd);
        throw Error(path + ": cannot read: " + (n < 0 ? std::strerror(errno) : "file shrank while reading"));
      }
      got += std::size_t(n);
    }
    map_size_ = 0;
  }
  Bytes owned_;
  void* map_ = nullptr;
  std::size_t map_size_ = 0;
};

}  // namespace

struct McapReader::Impl {
  std::string name;
  McapReadOptions options;
  FileBytes file;
  const std::uint8_t* base = nullptr;
  std::uint64_t size = 0;

  Header header;
  Footer footer;
  std::uint64_t data_start = 0;  // after the Header
  std::uint64_t data_end = 0;    // the summary's start, else the Footer's
  std::uint64_t footer_pos = 0;
  std::map<std::uint16_t, Schema> schemas;
  std::map<std::uint16_t, Channel> channels;
  std::optional<Statistics> statistics;
  std::vector<ChunkIndex> chunk_indexes;
  std::vector<std::uint64_t> chunk_index_at;  // each ChunkIndex record's offset, for errors
  std::vector<AttachmentIndex> attachment_indexes;
  std::vector<MetadataIndex> metadata_indexes;
  std::vector<std::uint64_t> attachment_index_at, metadata_index_at;  // kNoChunk: found by a scan
  bool summary_has_attachment_index = false, summary_has_metadata_index = false;
  bool scanned = false;  // attachment_indexes and metadata_indexes hold every such record's place
  std::vector<MessageRef> messages;

  // read(): the last chunk's records, and the chunks whose CRC has been checked.
  std::uint64_t cached_chunk = kNoChunk;
  const std::uint8_t* cached_records = nullptr;
  std::size_t cached_size = 0;
  Scratch cache;
  std::unordered_set<std::uint64_t> crc_checked;

  void open();
  void readFrame();
  void checkSummaryCrc() const;
  void readSummary();
  void addSummaryRecord(const RawRecord& r);
  bool indexMessages();
  void indexChunk(const ChunkIndex& ci, std::uint64_t at, std::vector<MessageRef>& out) const;
  void scan();
  void scanChunk(const RawRecord& r, Scratch& scratch);
  void noteMessage(std::uint16_t channel_id, std::uint64_t log_time, std::uint64_t chunk, std::uint64_t offset,
                   const Where& w);
  void checkDataCrc(const RawRecord& r) const;
  std::pair<const std::uint8_t*, std::size_t> chunkAt(std::uint64_t offset);
  struct Place {
    std::uint64_t offset, length;
    std::uint64_t index_at;  // the index record's offset; kNoChunk when found by walking the data section
  };
  std::vector<Place> placesOf(Opcode op) const;
  RawRecord recordAt(Opcode op, const Place& p) const;
  void visitChunk(const RawRecord& r, Scratch& scratch, const std::function<void(const Record&)>& visit) const;
  void walk(std::uint64_t from, std::uint64_t to, const std::function<void(const RawRecord&)>& visit) const;
  Where fileWhere(std::uint8_t op, std::uint64_t offset) const { return Where{&name, op, offset, kNoChunk}; }
};

// Records of [from, to) of the file in order.
void McapReader::Impl::walk(std::uint64_t from, std::uint64_t to,
                            const std::function<void(const RawRecord&)>& visit) const {
  for (std::uint64_t pos = from; pos < to;) {
    const RawRecord r = frameAt(base, pos, to, fileWhere(0, pos));
    visit(r);
    pos = r.end();
  }
}

void McapReader::Impl::open() {
  base = file.data();
  size = file.size();
  readFrame();
  checkSummaryCrc();
  if (footer.summary_start != 0) readSummary();
  if (!indexMessages()) scan();
}

// Magic at both ends, the Header first and the Footer last.
void McapReader::Impl::readFrame() {
  const std::uint64_t least = 2 * f::kMagicSize + f::kRecordPrefix + 8 + f::kFooterRecord;
  if (size < least) throw Error(name + ": " + num(size) + " bytes is too short for an MCAP file (" + num(least) + ")");
  if (std::memcmp(base, f::kMagic, f::kMagicSize) != 0) throw Error(name + ": no MCAP magic at the start");
  if (std::memcmp(base + size - f::kMagicSize, f::kMagic, f::kMagicSize) != 0)
    throw Error(name + ": no MCAP magic at the end (truncated?)");
  footer_pos = size - f::kMagicSize - f::kFooterRecord;
  const Where fw = fileWhere(std::uint8_t(Opcode::Footer), footer_pos);
  if (base[footer_pos] != std::uint8_t(Opcode::Footer) || f::getU64(base + footer_pos + 1) != f::kFooterContent)
    throw Error(name + ": no Footer record before the closing magic (byte " + num(footer_pos) + ")");
  Fields ff(base + footer_pos + f::kRecordPrefix, f::kFooterContent, fw);
  footer = parseFooter(ff);

  const RawRecord h = frameAt(base, f::kMagicSize, footer_pos, fileWhere(0, f::kMagicSize));
  if (h.op != std::uint8_t(Opcode::Header))
    throw Error(name + ": the first record is " + opcodeName(h.op) + ", not Header");
  Fields hf(h.body, h.length, whereOf(name, h));
  header = parseHeader(hf);
  data_start = h.end();

  data_end = footer_pos;
  if (footer.summary_start != 0) {
    if (footer.summary_start < data_start || footer.summary_start > footer_pos)
      fail(fw, "summary_start " + num(footer.summary_start) + " is outside the file's records (" + num(data_start) +
                   ".." + num(footer_pos) + ")");
    data_end = footer.summary_start;
  }
  if (footer.summary_offset_start != 0 &&
      (footer.summary_offset_start < data_end || footer.summary_offset_start > footer_pos))
    fail(fw, "summary_offset_start " + num(footer.summary_offset_start) + " is outside the summary (" + num(data_end) +
                 ".." + num(footer_pos) + ")");
}

// From the summary's start (none: the Footer's) through the Footer's summary_offset_start.
void McapReader::Impl::checkSummaryCrc() const {
  if (!options.check_crcs || footer.summary_crc == 0) return;
  const std::uint64_t start = footer.summary_start != 0 ? footer.summary_start : footer_pos;
  const std::uint64_t end = footer_pos + f::kRecordPrefix + 16;
  const std::uint32_t got = f::crc32(base + start, std::size_t(end - start));
  if (got != footer.summary_crc)
    fail(fileWhere(std::uint8_t(Opcode::Footer), footer_pos),
         "summary_crc " + num(footer.summary_crc) + " does not match the summary's CRC " + num(got));
}

void McapReader::Impl::readSummary() {
  const std::uint64_t end = footer.summary_offset_start != 0 ? footer.summary_offset_start : footer_pos;
  walk(footer.summary_start, end, [&](const RawRecord& r) { addSummaryRecord(r); });
}

void McapReader::Impl::addSummaryRecord(const RawRecord& r) {
  const Where w = whereOf(name, r);
  Fields in(r.body, r.length, w);
  switch (Opcode(r.op)) {
    case Opcode::Schema: {
      Schema s = parseSchema(in);
      if (s.id != 0) schemas.emplace(s.id, std::move(s));
      break;
    }
    case Opcode::Channel: {
      Channel c = parseChannel(in);
      channels.emplace(c.id, std::move(c));
      break;
    }
    case Opcode::Statistics:
      statistics = parseStatistics(in);
      break;
    case Opcode::ChunkIndex:
      chunk_indexes.push_back(parseChunkIndex(in));
      chunk_index_at.push_back(r.offset);
      break;
    case Opcode::AttachmentIndex:
      attachment_indexes.push_back(parseAttachmentIndex(in));
      attachment_index_at.push_back(r.offset);
      summary_has_attachment_index = true;
      break;
    case Opcode::MetadataIndex:
      metadata_indexes.push_back(parseMetadataIndex(in));
      metadata_index_at.push_back(r.offset);
      summary_has_metadata_index = true;
      break;
    default:
      break;  // other and unknown records: not needed to index the file
  }
}

// The messages from the chunk and message indexes alone; false when they are
// not enough (no chunk index, a chunk without message indexes, channels or
// schemas missing from the summary, counts that disagree): then scan().
bool McapReader::Impl::indexMessages() {
  if (chunk_indexes.empty()) return false;
  for (const ChunkIndex& ci : chunk_indexes)
    if (ci.message_index_offsets.empty()) return false;
  for (const auto& [id, c] : channels)
    if (c.schema_id != 0 && !schemas.count(c.schema_id)) return false;
  std::vector<MessageRef> refs;
  for (std::size_t i = 0; i < chunk_indexes.size(); ++i) indexChunk(chunk_indexes[i], chunk_index_at[i], refs);
  for (const MessageRef& m : refs)
    if (!channels.count(m.channel_id)) return false;
  if (statistics && statistics->message_count != refs.size()) return false;
  std::sort(refs.begin(), refs.end(), [](const MessageRef& a, const MessageRef& b) {
    return std::tie(a.log_time, a.chunk_offset, a.record_offset) <
           std::tie(b.log_time, b.chunk_offset, b.record_offset);
  });
  messages = std::move(refs);
  return true;
}

void McapReader::Impl::indexChunk(const ChunkIndex& ci, std::uint64_t at, std::vector<MessageRef>& out) const {
  const Where w{&name, std::uint8_t(Opcode::ChunkIndex), at, kNoChunk};
  if (ci.chunk_start_offset < data_start || ci.chunk_start_offset >= data_end ||
      ci.chunk_length > data_end - ci.chunk_start_offset)
    fail(w, "chunk_start_offset " + num(ci.chunk_start_offset) + " + chunk_length " + num(ci.chunk_length) +
                " is outside the data section (" + num(data_start) + ".." + num(data_end) + ")");
  const RawRecord chunk = frameAt(base, ci.chunk_start_offset, data_end, w);
  if (chunk.op != std::uint8_t(Opcode::Chunk) || chunk.end() - chunk.offset != ci.chunk_length)
    fail(w, "chunk_start_offset " + num(ci.chunk_start_offset) + " is not a Chunk record of chunk_length " +
                num(ci.chunk_length));
  for (const auto& [channel, offset] : ci.message_index_offsets) {
    if (offset < chunk.end() || offset >= data_end)
      fail(w, "message_index_offsets: offset " + num(offset) + " of channel " + num(channel) +
                  " is outside the data section after its chunk");
    const RawRecord r = frameAt(base, offset, data_end, w);
    const Where rw = whereOf(name, r);
    if (r.op != std::uint8_t(Opcode::MessageIndex))
      fail(rw, "message_index_offsets points here, not to a MessageIndex");
    Fields in(r.body, r.length, rw);
    const MessageIndex mi = parseMessageIndex(in);
    if (mi.channel_id != channel) fail(rw, "channel_id " + num(mi.channel_id) + " is not " + num(channel));
    for (const auto& [log_time, record_offset] : mi.records) {
      if (record_offset >= ci.uncompressed_size)
        fail(rw, "records: offset " + num(record_offset) + " is past the chunk's uncompressed_size " +
                     num(ci.uncompressed_size));
      out.push_back(MessageRef{channel, log_time, ci.chunk_start_offset, record_offset});
    }
  }
}

void McapReader::Impl::noteMessage(std::uint16_t channel_id, std::uint64_t log_time, std::uint64_t chunk,
                                   std::uint64_t offset, const Where& w) {
  if (!channels.count(channel_id)) fail(w, "channel_id " + num(channel_id) + " has no Channel record before it");
  messages.push_back(MessageRef{channel_id, log_time, chunk, offset});
}

void McapReader::Impl::checkDataCrc(const RawRecord& r) const {
  Fields in(r.body, r.length, whereOf(name, r));
  const std::uint32_t want = in.u32("data_section_crc");
  if (!options.check_crcs || want == 0) return;
  const std::uint32_t got = f::crc32(base, std::size_t(r.offset));
  if (got != want)
    fail(whereOf(name, r), "data_section_crc " + num(want) + " does not match the data section's CRC " + num(got));
}

// Schemas, channels and messages from the data section itself, chunks decompressed.
void McapReader::Impl::scan() {
  messages.clear();
  Scratch scratch;
  for (std::uint64_t pos = data_start; pos < data_end;) {
    const RawRecord r = frameAt(base, pos, data_end, fileWhere(0, pos));
    const Where w = whereOf(name, r);
    Fields in(r.body, r.length, w);
    switch (Opcode(r.op)) {
      case Opcode::Schema: {
        Schema s = parseSchema(in);
        if (s.id != 0) schemas.emplace(s.id, std::move(s));
        break;
      }
      case Opcode::Channel: {
        Channel c = parseChannel(in);
        channels.emplace(c.id, std::move(c));
        break;
      }
      case Opcode::Message: {
        const MessageView m = parseMessageView(in);
        noteMessage(m.channel_id, m.log_time, kNoChunk, r.offset, w);
        break;
      }
      case Opcode::Chunk:
        scanChunk(r, scratch);
        break;
      case Opcode::Attachment:
        if (!summary_has_attachment_index) {
          attachment_indexes.push_back(placeOf<AttachmentIndex>(r));
          attachment_index_at.push_back(kNoChunk);
        }
        break;
      case Opcode::Metadata:
        if (!summary_has_metadata_index) {
          metadata_indexes.push_back(placeOf<MetadataIndex>(r));
          metadata_index_at.push_back(kNoChunk);
        }
        break;
      case Opcode::DataEnd:
        checkDataCrc(r);
        pos = data_end;
        continue;
      default:
        break;
    }
    pos = r.end();
  }
  scanned = true;
  std::stable_sort(messages.begin(), messages.end(),
                   [](const MessageRef& a, const MessageRef& b) { return a.log_time < b.log_time; });
}

void McapReader::Impl::scanChunk(const RawRecord& r, Scratch& scratch) {
  const Where w = whereOf(name, r);
  Fields in(r.body, r.length, w);
  const ChunkView c = parseChunkView(in);
  const auto [data, n] = chunkRecords(c, scratch, options, w);
  if (options.check_crcs) checkChunkCrc(c, data, n, w);
  crc_checked.insert(r.offset);
  for (std::uint64_t pos = 0; pos < n;) {
    const RawRecord inner = frameAt(data, pos, n, Where{&name, 0, pos, r.offset});
    const Where iw = whereOf(name, inner, r.offset);
    Fields fields(inner.body, inner.length, iw);
    if (inner.op == std::uint8_t(Opcode::Schema)) {
      Schema s = parseSchema(fields);
      if (s.id != 0) schemas.emplace(s.id, std::move(s));
    } else if (inner.op == std::uint8_t(Opcode::Channel)) {
      Channel ch = parseChannel(fields);
      channels.emplace(ch.id, std::move(ch));
    } else if (inner.op == std::uint8_t(Opcode::Message)) {
      const MessageView m = parseMessageView(fields);
      noteMessage(m.channel_id, m.log_time, r.offset, inner.offset, iw);
    }
    pos = inner.end();
  }
}

// The records of the Chunk at `offset`, decompressed once and kept; the CRC checked once per chunk.
std::pair<const std::uint8_t*, std::size_t> McapReader::Impl::chunkAt(std::uint64_t offset) {
  if (offset == cached_chunk) return {cached_records, cached_size};
  if (offset < data_start || offset >= data_end)
    throw Error(name + ": chunk offset " + num(offset) + " is outside the data section");
  const RawRecord r = frameAt(base, offset, data_end, fileWhere(0, offset));
  const Where w = whereOf(name, r);
  if (r.op != std::uint8_t(Opcode::Chunk)) fail(w, "a message's chunk offset points here, not to a Chunk");
  Fields in(r.body, r.length, w);
  const ChunkView c = parseChunkView(in);
  cached_chunk = kNoChunk;  // until the new records are whole
  std::tie(cached_records, cached_size) = chunkRecords(c, cache, options, w);
  if (options.check_crcs && !crc_checked.count(offset)) checkChunkCrc(c, cached_records, cached_size, w);
  crc_checked.insert(offset);
  cached_chunk = offset;
  return {cached_records, cached_size};
}

McapReader::McapReader(const std::string& path, McapReadOptions options) : impl_(std::make_unique<Impl>()) {
  impl_->name = path;
  impl_->options = options;
  impl_->file.open(path);
  impl_->open();
}

McapReader::McapReader(Bytes bytes, std::string name, McapReadOptions options) : impl_(std::make_unique<Impl>()) {
  impl_->name = std::move(name);
  impl_->options = options;
  impl_->file.adopt(std::move(bytes));
  impl_->open();
}

McapReader::~McapReader() = default;
McapReader::McapReader(McapReader&&) noexcept = default;
McapReader& McapReader::operator=(McapReader&&) noexcept = default;

const std::string& McapReader::name() const { return impl_->name; }
const Header& McapReader::header() const { return impl_->header; }
const std::map<std::uint16_t, Schema>& McapReader::schemas() const { return impl_->schemas; }
const std::map<std::uint16_t, Channel>& McapReader::channels() const { return impl_->channels; }
const std::optional<Statistics>& McapReader::statistics() const { return impl_->statistics; }
const std::vector<MessageRef>& McapReader::messages() const { return impl_->messages; }

MessageView McapReader::read(const MessageRef& ref) {
  Impl& m = *impl_;
  const std::uint8_t* base = m.base;
  std::uint64_t end = m.data_end;
  Where w{&m.name, std::uint8_t(Opcode::Message), ref.record_offset, ref.chunk_offset};
  if (ref.chunk_offset != kNoChunk) {
    std::size_t n = 0;
    std::tie(base, n) = m.chunkAt(ref.chunk_offset);
    end = n;
  } else if (ref.record_offset < m.data_start) {
    fail(w, "offset is before the data section");
  }
  if (ref.record_offset >= end)
    fail(w, "offset is past the end of the " + std::string(ref.chunk_offset == kNoChunk ? "data section" : "chunk"));
  const RawRecord r = frameAt(base, ref.record_offset, end, w);
  w.op = r.op;
  if (r.op != std::uint8_t(Opcode::Message)) fail(w, "a message's offset points here, not to a Message");
  Fields in(r.body, r.length, w);
  return parseMessageView(in);
}

// Where every Attachment or Metadata record is: from the summary's index or the
// scan when they have them, else from the data section's top-level records
// (chunks are skipped, not decompressed: neither record may be in one).
std::vector<McapReader::Impl::Place> McapReader::Impl::placesOf(Opcode op) const {
  std::vector<Place> out;
  const bool attachment = op == Opcode::Attachment;
  if (attachment ? summary_has_attachment_index || scanned : summary_has_metadata_index || scanned) {
    const std::size_t n = attachment ? attachment_indexes.size() : metadata_indexes.size();
    const std::vector<std::uint64_t>& at = attachment ? attachment_index_at : metadata_index_at;
    for (std::size_t i = 0; i < n; ++i)
      out.push_back(attachment ? Place{attachment_indexes[i].offset, attachment_indexes[i].length, at.at(i)}
                               : Place{metadata_indexes[i].offset, metadata_indexes[i].length, at.at(i)});
    return out;
  }
  for (std::uint64_t pos = data_start; pos < data_end;) {
    const RawRecord r = frameAt(base, pos, data_end, fileWhere(0, pos));
    if (r.op == std::uint8_t(Opcode::DataEnd)) break;
    if (r.op == std::uint8_t(op)) out.push_back(Place{r.offset, r.end() - r.offset, kNoChunk});
    pos = r.end();
  }
  return out;
}

// The record an index points to, checked to be what the index says it is.
RawRecord McapReader::Impl::recordAt(Opcode op, const Place& p) const {
  const Opcode index_op = op == Opcode::Attachment ? Opcode::AttachmentIndex : Opcode::MetadataIndex;
  const Where w =
      p.index_at != kNoChunk ? fileWhere(std::uint8_t(index_op), p.index_at) : fileWhere(std::uint8_t(op), p.offset);
  if (p.offset < data_start || p.offset >= data_end)
    fail(w,
         "offset " + num(p.offset) + " is outside the data section (" + num(data_start) + ".." + num(data_end) + ")");
  const RawRecord r = frameAt(base, p.offset, data_end, w);
  if (r.op != std::uint8_t(op) || r.end() - r.offset != p.length)
    fail(w, "offset " + num(p.offset) + " is not a " + opcodeName(std::uint8_t(op)) + " record of length " +
                num(p.length));
  return r;
}

std::vector<Attachment> McapReader::attachments() const {
  std::vector<Attachment> out;
  for (const Impl::Place& p : impl_->placesOf(Opcode::Attachment)) {
    const RawRecord r = impl_->recordAt(Opcode::Attachment, p);
    Fields in(r.body, r.length, whereOf(impl_->name, r));
    out.push_back(parseAttachment(in, whereOf(impl_->name, r), impl_->options.check_crcs));
  }
  return out;
}

std::vector<Metadata> McapReader::metadata() const {
  std::vector<Metadata> out;
  for (const Impl::Place& p : impl_->placesOf(Opcode::Metadata)) {
    const RawRecord r = impl_->recordAt(Opcode::Metadata, p);
    Fields in(r.body, r.length, whereOf(impl_->name, r));
    out.push_back(parseMetadata(in));
  }
  return out;
}

// A chunk's records, as a streaming reader reports them.
void McapReader::Impl::visitChunk(const RawRecord& r, Scratch& scratch,
                                  const std::function<void(const Record&)>& visit) const {
  const Where w = whereOf(name, r);
  Fields in(r.body, r.length, w);
  const ChunkView c = parseChunkView(in);
  const auto [data, n] = chunkRecords(c, scratch, options, w);
  if (options.check_crcs) checkChunkCrc(c, data, n, w);
  for (std::uint64_t pos = 0; pos < n;) {
    const RawRecord inner = frameAt(data, pos, n, Where{&name, 0, pos, r.offset});
    pos = inner.end();
    if (inner.op == std::uint8_t(Opcode::Chunk) || inner.op == std::uint8_t(Opcode::MessageIndex)) continue;
    if (auto rec = parseRecord(inner, whereOf(name, inner, r.offset), options.check_crcs)) visit(*rec);
  }
}

void McapReader::forEachRecord(const std::function<void(const Record&)>& visit) const {
  const Impl& m = *impl_;
  visit(m.header);
  Scratch scratch;
  m.walk(m.data_start, m.footer_pos, [&](const RawRecord& r) {
    if (r.op == std::uint8_t(Opcode::Chunk)) return m.visitChunk(r, scratch, visit);
    if (r.op == std::uint8_t(Opcode::MessageIndex)) return;
    if (r.op == std::uint8_t(Opcode::DataEnd)) m.checkDataCrc(r);
    if (auto rec = parseRecord(r, whereOf(m.name, r), m.options.check_crcs)) visit(*rec);
  });
  visit(m.footer);
}

}  // namespace vsgrasp::mcap
