#pragma once
// MCAP (https://mcap.dev/spec, format version 0): our own reader and writer of
// the container, written from the specification. No ROS, no message encoding:
// records, chunks (none, lz4, zstd), indexes, summary, attachments, metadata.
//
// Every length and offset a file declares is checked against the file before it
// is used: a truncated or corrupt file throws vsgrasp::Error naming the file,
// the record (opcode name and byte offset) and the field, never reads outside
// the file and never allocates more than the file could hold (a chunk's
// declared uncompressed size is capped, see McapReadOptions).
#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <variant>
#include <vector>

namespace vsgrasp::mcap {

enum class Opcode : std::uint8_t {
  Header = 0x01,
  Footer = 0x02,
  Schema = 0x03,
  Channel = 0x04,
  Message = 0x05,
  Chunk = 0x06,
  MessageIndex = 0x07,
  ChunkIndex = 0x08,
  Attachment = 0x09,
  AttachmentIndex = 0x0A,
  Statistics = 0x0B,
  Metadata = 0x0C,
  MetadataIndex = 0x0D,
  SummaryOffset = 0x0E,
  DataEnd = 0x0F,
};
// "Header", "Chunk", ...; "opcode 0xNN" for others.
std::string opcodeName(std::uint8_t op);

using Bytes = std::vector<std::uint8_t>;
using StringMap = std::map<std::string, std::string>;  // the spec's Map<string, string>

struct Header {
  std::string profile, library;
};
struct Footer {
  std::uint64_t summary_start = 0, summary_offset_start = 0;
  std::uint32_t summary_crc = 0;
};
struct Schema {
  std::uint16_t id = 0;
  std::string name, encoding;
  Bytes data;
};
struct Channel {
  std::uint16_t id = 0, schema_id = 0;
  std::string topic, message_encoding;
  StringMap metadata;
};
struct Message {
  std::uint16_t channel_id = 0;
  std::uint32_t sequence = 0;
  std::uint64_t log_time = 0, publish_time = 0;  // nanoseconds
  Bytes data;
};
struct Chunk {
  std::uint64_t message_start_time = 0, message_end_time = 0, uncompressed_size = 0;
  std::uint32_t uncompressed_crc = 0;
  std::string compression;
  Bytes records;  // as stored (compressed)
};
struct MessageIndex {
  std::uint16_t channel_id = 0;
  std::vector<std::pair<std::uint64_t, std::uint64_t>> records;  // log_time, offset in the uncompressed chunk
};
struct ChunkIndex {
  std::uint64_t message_start_time = 0, message_end_time = 0, chunk_start_offset = 0, chunk_length = 0;
  std::map<std::uint16_t, std::uint64_t> message_index_offsets;
  std::uint64_t message_index_length = 0;
  std::string compression;
  std::uint64_t compressed_size = 0, uncompressed_size = 0;
};
struct Attachment {
  std::uint64_t log_time = 0, create_time = 0;
  std::string name, media_type;
  Bytes data;
  std::uint32_t crc = 0;
};
struct AttachmentIndex {
  std::uint64_t offset = 0, length = 0, log_time = 0, create_time = 0, data_size = 0;
  std::string name, media_type;
};
struct Statistics {
  std::uint64_t message_count = 0;
  std::uint16_t schema_count = 0;
  std::uint32_t channel_count = 0, attachment_count = 0, metadata_count = 0, chunk_count = 0;
  std::uint64_t message_start_time = 0, message_end_time = 0;
  std::map<std::uint16_t, std::uint64_t> channel_message_counts;
};
struct Metadata {
  std::string name;
  StringMap metadata;
};
struct MetadataIndex {
  std::uint64_t offset = 0, length = 0;
  std::string name;
};
struct SummaryOffset {
  std::uint8_t group_opcode = 0;
  std::uint64_t group_start = 0, group_length = 0;
};
struct DataEnd {
  std::uint32_t data_section_crc = 0;
};

using Record = std::variant<Header, Footer, Schema, Channel, Message, Chunk, MessageIndex, ChunkIndex, Attachment,
                            AttachmentIndex, Statistics, Metadata, MetadataIndex, SummaryOffset, DataEnd>;

struct McapReadOptions {
  bool check_crcs = true;  // chunk, data section, summary and attachment CRCs (a CRC of 0 means "not written")
  // Largest uncompressed chunk accepted, bytes: a larger declared size is an
  // error, not an allocation. Also never more than the file could hold at the
  // compression's best ratio.
  std::uint64_t max_chunk_bytes = std::uint64_t(1) << 31;
};

// Where a message is: enough to read it again without scanning.
struct MessageRef {
  std::uint16_t channel_id = 0;
  std::uint64_t log_time = 0;
  // Byte offset of the Chunk record holding it, or kNoChunk for a message in
  // the data section itself; then the offset of the Message record in the
  // uncompressed chunk (or in the file).
  static constexpr std::uint64_t kNoChunk = ~std::uint64_t(0);
  std::uint64_t chunk_offset = kNoChunk;
  std::uint64_t record_offset = 0;
};

// A message's fields, its data pointing into the reader's buffers: valid until
// the reader's next call.
struct MessageView {
  std::uint16_t channel_id = 0;
  std::uint32_t sequence = 0;
  std::uint64_t log_time = 0, publish_time = 0;
  const std::uint8_t* data = nullptr;
  std::size_t size = 0;
};

class McapReader {
 public:
  // Opens `path` (memory-mapped) and checks the magic at both ends, the header
  // and the footer; reads the summary section when the footer points to one,
  // else scans the data section once (decompressing chunks) to learn the
  // schemas, channels and message positions. Throws vsgrasp::Error.
  explicit McapReader(const std::string& path, McapReadOptions options = {});
  // The same over bytes in memory (fuzzing, tests); `name` names them in errors.
  McapReader(Bytes bytes, std::string name, McapReadOptions options = {});
  ~McapReader();
  McapReader(McapReader&&) noexcept;
  McapReader& operator=(McapReader&&) noexcept;

  const std::string& name() const;
  const Header& header() const;
  const std::map<std::uint16_t, Schema>& schemas() const;
  const std::map<std::uint16_t, Channel>& channels() const;
  // From the summary, when the file has one.
  const std::optional<Statistics>& statistics() const;
  std::vector<Attachment> attachments() const;
  std::vector<Metadata> metadata() const;

  // Every message, sorted by log time (ties: file order). From the chunk and
  // message indexes when the summary has them, else from the scan.
  const std::vector<MessageRef>& messages() const;
  // Reads one message (decompressing its chunk; the last chunk is kept).
  MessageView read(const MessageRef& ref);

  // Every record in file order as a streaming reader sees it: chunks expanded
  // into their records, Chunk and MessageIndex records themselves not
  // reported (the view of the MCAP conformance suite). Checks CRCs as it goes.
  void forEachRecord(const std::function<void(const Record&)>& visit) const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

struct McapWriteOptions {
  std::string profile = "ros2";
  std::string library = "vsgrasp";
  std::string compression = "zstd";      // "", "lz4" or "zstd"; anything else throws
  std::uint64_t chunk_bytes = 4u << 20;  // a chunk is closed once its records reach this size
  int zstd_level = 1;
};

// Writes a chunked, indexed MCAP with a summary (schemas, channels, statistics,
// chunk, attachment and metadata indexes, summary offsets) and every CRC.
// Written under a temporary name beside `path`, renamed by close(): nothing
// half-written is ever at `path`; without close() the temporary is removed.
class McapWriter {
 public:
  McapWriter(const std::string& path, McapWriteOptions options = {});
  ~McapWriter();
  // Ids are given out from 1. A schema id of 0 means "no schema".
  std::uint16_t addSchema(const std::string& name, const std::string& encoding, const std::string& data);
  std::uint16_t addChannel(std::uint16_t schema_id, const std::string& topic, const std::string& message_encoding,
                           const StringMap& metadata = {});
  void write(std::uint16_t channel_id, std::uint64_t log_time, std::uint64_t publish_time, const std::uint8_t* data,
             std::size_t size);
  void addAttachment(const Attachment& a);
  void addMetadata(const Metadata& m);
  void close();

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace vsgrasp::mcap
