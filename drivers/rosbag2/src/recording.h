#pragma once
// A ROS 2 recording's storage files seen as one: their topics merged by name,
// every message's place, and its bytes on demand. The frame source's view of
// rosbag2 (folder, metadata.yaml, SQLite or MCAP files, per-message zstd).
#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "vsgrasp/rosbag2/mcap.h"
#include "vsgrasp/rosbag2/rosbag2_storage.h"

namespace vsgrasp::rosbag2 {

struct RecordedTopic {
  std::string name, type, serialization_format;
  std::string definition, definition_encoding;  // empty: none stored
  std::string where;                            // the file whose definition it is
  long message_count = 0;
};

struct StoredMessage {
  std::size_t file = 0;
  std::int64_t time_ns = 0;  // the storage's receive time
  mcap::MessageRef mcap;     // MCAP files
  std::int64_t row = 0;      // SQLite files: messages.id
};

struct MessageBytes {
  const std::uint8_t* data = nullptr;
  std::size_t size = 0;
};

class Recording {
 public:
  // A rosbag2 folder, a .mcap or a .db3 file. Throws vsgrasp::Error.
  explicit Recording(const std::string& path);
  ~Recording();
  const std::string& path() const { return path_; }
  // "rosbag2 folder X (mcap, 2 files)", "MCAP file X", "rosbag2 SQLite file X".
  const std::string& kind() const { return kind_; }
  const std::map<std::string, RecordedTopic>& topics() const { return topics_; }
  // The messages of `topic`, by time.
  std::vector<StoredMessage> messages(const std::string& topic) const;
  // A message's bytes (decompressed when the recording compresses messages),
  // valid until the next call.
  MessageBytes read(const StoredMessage& m);
  // At least the first `n` bytes of a message when it has them (SQLite: only
  // those are read), valid until the next call.
  MessageBytes readPrefix(const StoredMessage& m, std::size_t n);
  // "FILE" for errors about a message of `m`'s file.
  std::string fileOf(const StoredMessage& m) const;

 private:
  struct File {
    std::string path;
    std::unique_ptr<mcap::McapReader> mcap;
    std::unique_ptr<SqliteBag> sqlite;
    std::map<std::int64_t, std::string> topic_of;  // channel or topic id -> name
  };
  std::string path_, kind_;
  bool zstd_messages_ = false;  // rosbag2 compression_mode MESSAGE
  std::vector<File> files_;
  std::map<std::string, RecordedTopic> topics_;
  std::vector<std::uint8_t> buffer_;

  void openFolder(const std::string& dir);
  void openFile(const std::string& file);
  void addTopic(const RecordedTopic& t, const std::string& file);
};

}  // namespace vsgrasp::rosbag2
