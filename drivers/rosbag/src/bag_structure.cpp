#include "bag_structure.h"

#include <bzlib.h>
#include <roslz4/lz4s.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <initializer_list>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "vsgrasp/clouds/error.h"

namespace vsgrasp {
namespace {

constexpr std::string_view kMagic = "#ROSBAG V2.0\n";
// Record headers and connection headers are read into memory; real ones are a
// few hundred bytes (a connection header, with its message definition, a few kB).
constexpr std::uint32_t kMaxHeaderBytes = 16u << 20;
// rosbag allocates a bz2 or lz4 chunk's uncompressed `size` before
// decompressing it. LZ4 cannot pack more than ~255:1; bz2 packs a zero-filled
// image far more than 1000:1, so the ratio only applies above 64 MiB.
constexpr std::uint64_t kMaxChunkBytes = 1ull << 30;
constexpr std::uint64_t kMaxChunkRatio = 1000;
constexpr std::uint64_t kRatioFloorBytes = 64ull << 20;

enum Op : int {
  kOpMsgDef = 0x01,
  kOpMsgData = 0x02,
  kOpBagHeader = 0x03,
  kOpIndexData = 0x04,
  kOpChunk = 0x05,
  kOpChunkInfo = 0x06,
  kOpConnection = 0x07,
};

const char* recordName(int op) {
  switch (op) {
    case kOpMsgDef:
      return "message definition record";
    case kOpMsgData:
      return "message data record";
    case kOpBagHeader:
      return "bag header record";
    case kOpIndexData:
      return "index data record";
    case kOpChunk:
      return "chunk record";
    case kOpChunkInfo:
      return "chunk info record";
    case kOpConnection:
      return "connection record";
    default:
      return "unknown record";
  }
}

std::string bytesText(std::uint64_t n) { return std::to_string(n) + (n == 1 ? " byte" : " bytes"); }
std::string num(std::uint64_t n) { return std::to_string(n); }

std::uint64_t littleEndian(const char* p, std::size_t bytes) {
  std::uint64_t v = 0;
  for (std::size_t i = bytes; i-- > 0;) v = (v << 8) | std::uint8_t(p[i]);
  return v;
}

struct Record {
  std::uint64_t pos = 0;  // of its header_len
  std::string at;         // its position as errors name it: "byte 9682", "byte 37 of the decompressed chunk"
  std::string what;       // "chunk record", "connection record 2 of 3", ...
  std::map<std::string, std::string> fields;
  int op = -1;
  std::uint64_t data_pos = 0;  // of its first data byte
  std::uint32_t data_len = 0;
  std::uint64_t end() const { return data_pos + data_len; }
};

// The end of the region a record must fit in, as errors name it.
struct Limit {
  std::uint64_t end;
  std::string name;
};

struct Chunk {
  std::uint64_t pos = 0;  // of its chunk record
  std::string compression;
  std::uint64_t buffer_bytes = 0;  // what rosbag decompresses it into (uncompressed: its data_len)
  int index_records = 0;           // the index data records after it
  bool walked = false;             // its records are known (not encrypted)
  // Walked: (offset in its uncompressed data, op) of each record inside, in
  // order; only while its index data records are read.
  std::vector<std::pair<std::uint32_t, int>> records;
  std::string name() const {
    return (compression == "none" ? std::string("uncompressed") : compression) + " chunk record at byte " + num(pos);
  }
};

// Where records are read from: the bag file, or one chunk's decompressed data.
class Bytes {
 public:
  virtual ~Bytes() = default;
  virtual std::uint64_t size() const = 0;
  // Bytes [pos, pos + n), which the walk has checked are inside.
  virtual void read(std::uint64_t pos, char* out, std::size_t n) = 0;
  virtual std::string byte(std::uint64_t pos) const = 0;  // "byte 9682", "byte 37 of the decompressed chunk"
  virtual const std::string& end() const = 0;             // "the end of the file (18194 bytes)"
  std::uint32_t u32(std::uint64_t pos) {
    char b[4];
    read(pos, b, 4);
    return std::uint32_t(littleEndian(b, 4));
  }
};

class FileBytes final : public Bytes {
 public:
  explicit FileBytes(const std::string& path) : path_(path) {
    file_.reset(std::fopen(path_.c_str(), "rb"));
    if (!file_) throw Error(path_ + ": cannot read (" + std::strerror(errno) + ")");
    if (fseeko(file_.get(), 0, SEEK_END) != 0) throw Error(path_ + ": cannot read (" + std::strerror(errno) + ")");
    size_ = std::uint64_t(ftello(file_.get()));
    at_ = size_;
    end_ = "the end of the file (" + bytesText(size_) + ")";
  }
  std::uint64_t size() const override { return size_; }
  void read(std::uint64_t pos, char* out, std::size_t n) override {
    if (pos != at_ && fseeko(file_.get(), off_t(pos), SEEK_SET) != 0)
      throw Error(path_ + ": cannot read byte " + num(pos) + " (" + std::strerror(errno) + ")");
    at_ = pos;
    if (std::fread(out, 1, n, file_.get()) != n)
      throw Error(path_ + ": cannot read " + bytesText(n) + " at byte " + num(pos) + " (the file changed?)");
    at_ = pos + n;
  }
  std::string byte(std::uint64_t pos) const override { return "byte " + num(pos); }
  const std::string& end() const override { return end_; }

 private:
  std::string path_, end_;
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> file_{nullptr, &std::fclose};
  std::uint64_t size_ = 0, at_ = 0;  // the file's size, the stream's position
};

class MemoryBytes final : public Bytes {
 public:
  MemoryBytes(const std::string& path, const char* data, std::uint64_t size)
      : path_(path), data_(data), size_(size), end_("the end of the decompressed chunk (" + bytesText(size) + ")") {}
  std::uint64_t size() const override { return size_; }
  void read(std::uint64_t pos, char* out, std::size_t n) override {
    if (pos > size_ || n > size_ - pos)  // the walk checks lengths first: not reached
      throw Error(path_ + ": reading " + bytesText(n) + " at " + byte(pos) + ", past " + end_);
    std::memcpy(out, data_ + pos, n);
  }
  std::string byte(std::uint64_t pos) const override { return "byte " + num(pos) + " of the decompressed chunk"; }
  const std::string& end() const override { return end_; }

 private:
  std::string path_;
  const char* data_;
  std::uint64_t size_;
  std::string end_;
};

class Walker {
 public:
  explicit Walker(std::string path) : path_(std::move(path)), file_(path_) {}

  void run() {
    const std::uint64_t size = file_.size();
    checkMagic();
    const Limit file_end{size, file_.end()};

    const Record h = readRecord(file_, kMagic.size(), "bag header record", file_end, {kOpBagHeader});
    const std::uint64_t index_pos = uintField(h, "index_pos", 8);
    const std::uint64_t conn_count = uintField(h, "conn_count", 4);
    const std::uint64_t chunk_count = uintField(h, "chunk_count", 4);
    if (const auto e = h.fields.find("encryptor"); e != h.fields.end() && !e->second.empty()) encrypted_ = true;
    if (index_pos == 0)
      fail(h, "index_pos is 0: the bag was not closed when recorded (no index); `rosbag reindex` rebuilds it");
    if (index_pos < h.end() || index_pos > size)
      fail(h, "index_pos " + num(index_pos) + " is outside the file's records (bytes " + num(h.end()) + " to " +
                  num(size) + ")");

    // Chunks, each followed by its index data records, up to index_pos.
    const Limit index_start{index_pos,
                            "index_pos (byte " + num(index_pos) + ", where the bag header says the index starts)"};
    std::map<std::uint64_t, Chunk> chunks;
    Chunk* chunk = nullptr;
    std::map<std::uint32_t, std::uint64_t> index_conns;  // conn -> the first index data record naming it
    for (std::uint64_t pos = h.end(); pos < index_pos;) {
      const Record r = readRecord(file_, pos, "chunk or index data record", index_start, {kOpChunk, kOpIndexData});
      if (r.op == kOpChunk) {
        if (chunk) std::vector<std::pair<std::uint32_t, int>>().swap(chunk->records);  // its index is read
        chunk = &chunks[r.pos];
        checkChunk(r, *chunk);
      } else {
        if (!chunk) fail(r, "comes before any chunk record");
        index_conns.emplace(std::uint32_t(uintField(r, "conn", 4)), r.pos);
        checkIndex(r, *chunk);
      }
      pos = r.end();
    }

    // The index: connection records, then chunk info records.
    std::uint64_t pos = index_pos;
    const std::set<std::uint32_t> conns = readConnections(pos, conn_count, file_end);
    for (std::uint64_t i = 0; i < chunk_count; ++i) {
      const Record r = readRecord(file_, pos, "chunk info record " + num(i + 1) + " of " + num(chunk_count), file_end,
                                  {kOpChunkInfo});
      if (const std::uint64_t ver = uintField(r, "ver", 4); ver != 1) fail(r, "ver " + num(ver) + ", only 1 is known");
      const std::uint64_t chunk_pos = uintField(r, "chunk_pos", 8);
      uintField(r, "start_time", 8);
      uintField(r, "end_time", 8);
      const std::uint64_t count = uintField(r, "count", 4);
      const auto c = chunks.find(chunk_pos);
      if (c == chunks.end()) fail(r, "chunk_pos " + num(chunk_pos) + " is not the byte of a chunk record");
      if (count * 8 != r.data_len)
        fail(r, "count " + num(count) + " needs " + bytesText(count * 8) + " of data (8 per connection), data_len is " +
                    num(r.data_len));
      if (count != std::uint64_t(c->second.index_records))
        fail(r, "count " + num(count) + ", but the chunk record at byte " + num(chunk_pos) + " is followed by " +
                    num(std::uint64_t(c->second.index_records)) + " index data records");
      pos = r.end();
    }
    if (!encrypted_)
      for (const auto& [conn, at] : index_conns)
        if (!conns.count(conn))
          throw Error(path_ + ": corrupt or truncated ROS bag: index data record at byte " + num(at) + ": conn " +
                      num(conn) + " has no connection record");
  }

  // The index's connection records from `pos` (moved past them): their conn ids.
  std::set<std::uint32_t> readConnections(std::uint64_t& pos, std::uint64_t conn_count, const Limit& file_end) {
    std::set<std::uint32_t> conns;
    for (std::uint64_t i = 0; i < conn_count; ++i) {
      // Encrypted bags (rosbag's AesCbcEncryptor) encrypt both headers of a
      // connection record: only their lengths can be checked.
      const Record r = readRecord(file_, pos, "connection record " + num(i + 1) + " of " + num(conn_count), file_end,
                                  {kOpConnection}, !encrypted_);
      if (!encrypted_) {
        conns.insert(std::uint32_t(uintField(r, "conn", 4)));
        if (stringField(r, "topic").empty()) fail(r, "topic field is empty");
        if (r.data_len > kMaxHeaderBytes)
          fail(r, "data_len " + num(r.data_len) + " is over 16 MiB, far more than any connection header");
        std::string data(r.data_len, '\0');
        file_.read(r.data_pos, data.data(), data.size());
        Record header;  // the connection header's fields (type, md5sum, ...), errors naming the record
        header.pos = r.pos, header.at = r.at, header.what = r.what;
        parseFields(file_, data, r.data_pos, header, "connection header");
      }
      pos = r.end();
    }
    return conns;
  }

 private:
  std::string path_;
  FileBytes file_;
  bool encrypted_ = false;
  // One chunk's bz2 / lz4 data and what it decompresses to, reused chunk
  // after chunk: the walk holds at most the largest chunk in memory.
  std::vector<char> packed_, unpacked_;

  [[noreturn]] void fail(const Record& r, const std::string& problem) const {
    throw Error(path_ + ": corrupt or truncated ROS bag: " + r.what + " at " + r.at + ": " + problem);
  }

  void checkMagic() {
    const std::uint64_t size = file_.size();
    if (size == 0) throw Error(path_ + ": not a readable ROS bag (the file is empty)");
    std::string head(std::size_t(std::min<std::uint64_t>(size, kMagic.size())), '\0');
    file_.read(0, head.data(), head.size());
    if (head == kMagic) return;
    if (head.rfind("#ROSBAG V", 0) == 0) {
      std::string version = head.substr(9);
      version = version.substr(0, version.find('\n'));
      for (char& c : version)
        if (c < 0x20 || c > 0x7e) c = '?';
      throw Error(path_ + ": not a readable ROS bag: format version " + version + " (only 2.0 is read)");
    }
    throw Error(path_ + ": not a readable ROS bag (it does not start with \"#ROSBAG V2.0\")");
  }

  // `len` bytes from `from`, then `tail` more, must end within `limit`.
  void checkLength(const Bytes& src, const Record& r, const char* name, std::uint32_t len, std::uint64_t from,
                   std::uint64_t tail, const Limit& limit) const {
    const std::uint64_t end = from + len + tail;
    if (end <= limit.end) return;
    if (std::int32_t(len) < 0) fail(r, std::string(name) + " " + std::to_string(std::int32_t(len)) + " is negative");
    if (end > src.size()) fail(r, std::string(name) + " " + num(len) + " runs past " + src.end());
    fail(r, std::string(name) + " " + num(len) + " runs past " + limit.name);
  }

  // <len u32><name>=<value>... filling `r.fields` (`at`: where `bytes` start in `src`).
  void parseFields(const Bytes& src, const std::string& bytes, std::uint64_t at, Record& r, const char* part) const {
    std::size_t q = 0;
    while (q < bytes.size()) {
      const std::string field_at = std::string(part) + " field at " + src.byte(at + q);
      if (bytes.size() - q < 4)
        fail(r, field_at + ": " + bytesText(bytes.size() - q) + " left in the " + part + ", too few for a length");
      const std::uint64_t len = littleEndian(bytes.data() + q, 4);
      if (len > bytes.size() - q - 4)
        fail(r, field_at + ": length " + num(len) + " runs past the " + part + "'s end (" +
                    src.byte(at + bytes.size()) + ")");
      const std::string_view f(bytes.data() + q + 4, std::size_t(len));
      const auto eq = f.find('=');
      if (eq == std::string_view::npos) fail(r, field_at + ": no '=' between name and value");
      r.fields[std::string(f.substr(0, eq))] = std::string(f.substr(eq + 1));
      q += 4 + std::size_t(len);
    }
  }

  // The record at `pos` of `src`: its lengths within `limit`, and (parse) its
  // header's fields and op, one of `ops` unless none are given.
  Record readRecord(Bytes& src, std::uint64_t pos, const std::string& what, const Limit& limit,
                    std::initializer_list<int> ops = {}, bool parse = true) {
    Record r;
    r.pos = pos;
    r.at = src.byte(pos);
    r.what = what;
    if (limit.end - pos < 8)
      fail(r, bytesText(limit.end - pos) + " left before " + limit.name + ", too few for a record (8 bytes at least)");
    const std::uint32_t header_len = src.u32(pos);
    checkLength(src, r, "header_len", header_len, pos + 4, 4, limit);
    if (parse) {
      if (header_len > kMaxHeaderBytes)
        fail(r, "header_len " + num(header_len) + " is over 16 MiB, far more than any record header");
      std::string header(header_len, '\0');
      src.read(pos + 4, header.data(), header.size());
      parseFields(src, header, pos + 4, r, "header");
      const auto op = r.fields.find("op");
      if (op == r.fields.end()) fail(r, "its header has no op field");
      if (op->second.size() != 1) fail(r, "op field is " + bytesText(op->second.size()) + ", expected 1");
      r.op = std::uint8_t(op->second[0]);
      if (ops.size()) expectOp(r, ops);
    }
    r.data_len = src.u32(pos + 4 + header_len);
    r.data_pos = pos + 8 + header_len;
    checkLength(src, r, "data_len", r.data_len, r.data_pos, 0, limit);
    return r;
  }

  void expectOp(Record& r, std::initializer_list<int> ops) const {
    std::string expected;
    for (const int op : ops) {
      if (r.op == op) {
        r.what = recordName(op) + r.what.substr(r.what.find(" record") + 7);  // keep " 2 of 3"
        return;
      }
      expected += (expected.empty() ? "" : " or ") + std::string(recordName(op));
    }
    char hex[8];
    std::snprintf(hex, sizeof hex, "0x%02x", r.op);
    fail(r, "op " + std::string(hex) + " (" + recordName(r.op) + "), expected a " + expected);
  }

  std::uint64_t uintField(const Record& r, const char* name, std::size_t bytes) const {
    const auto f = r.fields.find(name);
    if (f == r.fields.end()) fail(r, std::string("no ") + name + " field");
    if (f->second.size() != bytes)
      fail(r, std::string(name) + " field is " + bytesText(f->second.size()) + ", expected " + num(bytes));
    return littleEndian(f->second.data(), bytes);
  }

  const std::string& stringField(const Record& r, const char* name) const {
    const auto f = r.fields.find(name);
    if (f == r.fields.end()) fail(r, std::string("no ") + name + " field");
    return f->second;
  }

  void checkChunk(const Record& r, Chunk& chunk) {
    chunk.pos = r.pos;
    chunk.compression = stringField(r, "compression");
    const std::uint64_t size = uintField(r, "size", 4);
    if (chunk.compression != "none" && chunk.compression != "bz2" && chunk.compression != "lz4")
      fail(r, "compression '" + chunk.compression + "' is not none, bz2 or lz4");
    if (chunk.compression == "none") {
      chunk.buffer_bytes = r.data_len;  // rosbag reads the data as it is; size is not used
    } else {
      if (size > kMaxChunkBytes) fail(r, "size " + num(size) + " (uncompressed) is over 1 GiB");
      if (size > kRatioFloorBytes && size > kMaxChunkRatio * r.data_len)
        fail(r, "size " + num(size) + " (uncompressed) is over " + num(kMaxChunkRatio) + " times its " +
                    bytesText(r.data_len) + " of " + chunk.compression + " data");
      chunk.buffer_bytes = size;
    }
    if (encrypted_) return;  // the chunk data is encrypted: index offsets are only bounded (checkIndex)
    // The records inside (connection and message data records), which rosbag
    // reads at the index entries' offsets: read in place when uncompressed,
    // else in the chunk's data decompressed as rosbag will.
    const std::string inside = chunk.name() + ": record";
    if (chunk.compression == "none") {
      walkChunk(file_, r.data_pos,
                {r.end(), "the end of the chunk record at byte " + num(r.pos) + " (byte " + num(r.end()) + ")"}, inside,
                chunk);
    } else {
      decompress(r, chunk);
      MemoryBytes data(path_, unpacked_.data(), unpacked_.size());
      walkChunk(data, 0, {data.size(), data.end()}, inside, chunk);
    }
  }

  // The records in bytes [begin, limit.end) of `src`, a chunk's data: each
  // within it; their offsets from `begin` and ops go to chunk.records.
  void walkChunk(Bytes& src, std::uint64_t begin, const Limit& limit, const std::string& what, Chunk& chunk) {
    chunk.walked = true;
    chunk.records.clear();
    for (std::uint64_t pos = begin; pos < limit.end;) {
      const Record m = readRecord(src, pos, what, limit);
      chunk.records.emplace_back(std::uint32_t(pos - begin), m.op);
      pos = m.end();
    }
  }

  // The chunk's bz2 / lz4 data into unpacked_, which must come out at
  // exactly its size field (rosbag's buffer; bounded by checkChunk).
  void decompress(const Record& r, const Chunk& chunk) {
    packed_.resize(r.data_len);
    file_.read(r.data_pos, packed_.data(), packed_.size());
    unpacked_.resize(std::size_t(chunk.buffer_bytes));
    char none = 0;  // no data (a 0-byte buffer may have no address, which neither library takes)
    char* in = packed_.empty() ? &none : packed_.data();
    char* out = unpacked_.empty() ? &none : unpacked_.data();
    unsigned int out_bytes = unsigned(unpacked_.size());
    const std::string data = "its " + bytesText(r.data_len) + " of " + chunk.compression + " data";
    const std::string more = data + " decompress to more than its size " + num(chunk.buffer_bytes);
    std::string problem;
    if (chunk.compression == "bz2") {
      switch (BZ2_bzBuffToBuffDecompress(out, &out_bytes, in, r.data_len, 0, 0)) {
        case BZ_OK:
          break;
        case BZ_OUTBUFF_FULL:
          problem = more;
          break;
        case BZ_DATA_ERROR_MAGIC:
          problem = data + " do not start as bz2 data does (\"BZh\")";
          break;
        case BZ_DATA_ERROR:
          problem = data + " are corrupt (bz2 data error)";
          break;
        case BZ_UNEXPECTED_EOF:
          problem = data + " end before the bz2 stream does";
          break;
        case BZ_MEM_ERROR:
          problem = "out of memory decompressing " + data;
          break;
        default:
          problem = data + " do not decompress (bz2 error)";
          break;
      }
    } else {
      switch (const int rc = roslz4_buffToBuffDecompress(in, r.data_len, out, &out_bytes)) {
        case ROSLZ4_OK:
          break;
        case ROSLZ4_OUTPUT_SMALL:
          problem = more;
          break;
        case ROSLZ4_DATA_ERROR:
          problem = data + " are corrupt (roslz4 data error)";
          break;
        case ROSLZ4_MEMORY_ERROR:
          problem = "out of memory decompressing " + data;
          break;
        default:
          problem = data + " do not decompress (roslz4 error " + std::to_string(rc) + ")";
          break;
      }
    }
    if (!problem.empty()) fail(r, problem);
    if (out_bytes != unpacked_.size())
      fail(r, "size " + num(chunk.buffer_bytes) + " (uncompressed), but " + data + " decompress to " +
                  bytesText(out_bytes));
  }

  void checkIndex(const Record& r, Chunk& chunk) {
    ++chunk.index_records;
    if (const std::uint64_t ver = uintField(r, "ver", 4); ver != 1) fail(r, "ver " + num(ver) + ", only 1 is known");
    const std::uint64_t count = uintField(r, "count", 4);
    if (count * 12 != r.data_len)
      fail(r, "count " + num(count) + " needs " + bytesText(count * 12) + " of data (12 per message), data_len is " +
                  num(r.data_len));
    // The entries: time (u64), offset (u32) of the message data record in the
    // uncompressed chunk. rosbag reads there without bounds checks.
    const bool bounded = chunk.walked || chunk.compression != "none";
    if (!bounded || count == 0) return;
    constexpr std::uint64_t kBlock = 4096;
    std::vector<char> block(std::size_t(std::min(count, kBlock) * 12));
    for (std::uint64_t first = 0; first < count; first += kBlock) {
      const std::uint64_t n = std::min(kBlock, count - first);
      file_.read(r.data_pos + first * 12, block.data(), std::size_t(n * 12));
      for (std::uint64_t i = 0; i < n; ++i) {
        const std::uint32_t offset = std::uint32_t(littleEndian(block.data() + i * 12 + 8, 4));
        const auto bad = [&](const std::string& problem) {
          fail(r, "entry " + num(first + i + 1) + " of " + num(count) + " (byte " + num(r.data_pos + (first + i) * 12) +
                      "): offset " + num(offset) + " " + problem);
        };
        if (chunk.walked) {
          const auto m = std::lower_bound(chunk.records.begin(), chunk.records.end(), offset,
                                          [](const auto& rec, std::uint32_t o) { return rec.first < o; });
          if (m != chunk.records.end() && m->first == offset && m->second == kOpMsgData) continue;
          const std::string problem = "is not a message data record in the " + chunk.name() + ": ";
          if (m != chunk.records.end() && m->first == offset)
            bad(problem + "a " + std::string(recordName(m->second)) + " starts there");
          if (offset >= chunk.buffer_bytes || m == chunk.records.begin())
            bad(problem + "it is past the chunk's " + bytesText(chunk.buffer_bytes) +
                (chunk.compression == "none" ? "" : " (uncompressed)"));
          bad(problem + "no record starts there (it is inside the record at offset " + num(std::prev(m)->first) + ")");
        } else if (std::uint64_t(offset) + 8 >= chunk.buffer_bytes) {
          bad("is past its chunk's uncompressed size " + num(chunk.buffer_bytes));
        }
      }
    }
  }
};

}  // namespace

void checkBagStructure(const std::string& path) { Walker(path).run(); }

}  // namespace vsgrasp
