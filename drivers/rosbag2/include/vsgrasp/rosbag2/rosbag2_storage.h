#pragma once
// rosbag2's storage outside the messages: the SQLite storage (`.db3`) and a
// bag folder's metadata.yaml. Our own reading of rosbag2's schema through
// Debian's libsqlite3; no ROS.
//
// The SQLite layout (rosbag2_storage_default_plugins, schema versions 1-4):
//   topics(id, name, type, serialization_format, offered_qos_profiles[, type_description_hash])
//   messages(id, topic_id, timestamp, data)         timestamp: ns since the epoch
//   schema(schema_version, ros_distro)              from version 3
//   metadata(id, metadata_version, metadata)        from version 3: metadata.yaml's text
//   message_definitions(id, topic_type, encoding, encoded_message_definition, type_description_hash)
//                                                   from version 4
// Errors are vsgrasp::Error naming the file and what is wrong (not a SQLite
// file, a table or column missing, a message whose topic_id is unknown).
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace vsgrasp::rosbag2 {

// The largest message a recording may hold or inflate to (bytes): a frame of a
// large depth camera is tens of MB and SQLite's own blob limit is 1e9 bytes, so a
// larger declared size is corruption, refused before anything is allocated.
inline constexpr std::uint64_t kMaxMessageBytes = std::uint64_t(1) << 30;

struct TopicInfo {
  std::string name, type, serialization_format;  // serialization_format: "cdr"
  std::string offered_qos_profiles;              // YAML text, as stored
  // The type's stored definition (empty when the file holds none) and its
  // encoding ("ros2msg", "ros2idl").
  std::string definition, definition_encoding;
};

struct SqliteMessageRef {
  std::int64_t id = 0;
  std::int64_t topic_id = 0;
  std::int64_t timestamp = 0;  // ns
};

class SqliteBag {
 public:
  // Opens `path` read-only. Throws vsgrasp::Error.
  explicit SqliteBag(const std::string& path);
  // The same over the bytes of a .db3 in memory (fuzzing); `name` names it.
  SqliteBag(const std::vector<std::uint8_t>& bytes, const std::string& name);
  ~SqliteBag();
  SqliteBag(SqliteBag&&) noexcept;

  const std::string& name() const;
  int schemaVersion() const;                                // 1 or 2 when the file has no schema table
  const std::string& rosDistro() const;                     // empty when not stored
  const std::map<std::int64_t, TopicInfo>& topics() const;  // by topic id
  // Every message's reference, by timestamp then id.
  std::vector<SqliteMessageRef> messages() const;
  // A message's bytes, into a buffer reused by the next call: valid until then.
  const std::vector<std::uint8_t>& read(std::int64_t id);
  // Its first `n` bytes at most (a header's stamp, without reading the pixels).
  const std::vector<std::uint8_t>& readPrefix(std::int64_t id, std::size_t n);

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

// Writes a .db3 in rosbag2's schema version 4 (Jazzy's): topics, messages,
// schema, metadata (filled by close() with metadata.yaml's text, when given),
// message_definitions. Under a temporary name, renamed by close().
class SqliteBagWriter {
 public:
  SqliteBagWriter(const std::string& path, const std::string& ros_distro = "jazzy");
  ~SqliteBagWriter();
  // Returns the topic id. `definition` in `definition_encoding` ("ros2msg").
  std::int64_t addTopic(const TopicInfo& topic);
  void write(std::int64_t topic_id, std::int64_t timestamp_ns, const std::uint8_t* data, std::size_t size);
  void close(const std::string& metadata_yaml = "");

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

// metadata.yaml (`rosbag2_bagfile_information`, versions 1-9).
struct BagTopic {
  std::string name, type, serialization_format, offered_qos_profiles;
  std::uint64_t message_count = 0;
};
struct BagMetadata {
  int version = 9;
  std::string storage_identifier;  // "sqlite3" or "mcap"
  std::vector<std::string> relative_file_paths;
  std::int64_t starting_time_ns = 0, duration_ns = 0;
  std::uint64_t message_count = 0;
  std::vector<BagTopic> topics;
  std::string compression_format, compression_mode;  // "" / "zstd"; "" / "FILE" / "MESSAGE"
  std::string ros_distro;
};
// Throws vsgrasp::Error naming the file and the field.
BagMetadata readBagMetadata(const std::string& path);
std::string bagMetadataYaml(const BagMetadata& m);

}  // namespace vsgrasp::rosbag2
