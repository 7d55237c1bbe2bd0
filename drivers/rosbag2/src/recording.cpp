#include "recording.h"

#include <zstd.h>

#include <algorithm>
#include <filesystem>
#include <set>

#include "vsgrasp/clouds/error.h"

namespace fs = std::filesystem;

namespace vsgrasp::rosbag2 {

namespace {

// A .mcap or .db3 file by its extension; "" otherwise.
std::string storageOf(const fs::path& p) {
  const std::string ext = p.extension().string();
  if (ext == ".mcap") return "mcap";
  if (ext == ".db3") return "sqlite3";
  return "";
}

}  // namespace

Recording::Recording(const std::string& path) : path_(path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw Error(path + ": no such file or folder");
  if (fs::is_directory(path, ec))
    openFolder(path);
  else
    openFile(path);
}

Recording::~Recording() = default;

void Recording::openFolder(const std::string& dir) {
  const fs::path meta = fs::path(dir) / "metadata.yaml";
  std::vector<std::string> files;
  std::string storage;
  std::error_code ec;
  if (fs::exists(meta, ec)) {
    const BagMetadata m = readBagMetadata(meta.string());
    storage = m.storage_identifier;
    if (storage != "mcap" && storage != "sqlite3")
      throw Error(meta.string() + ": storage_identifier '" + storage + "' is not one vsgrasp reads (mcap, sqlite3)");
    if (!m.compression_format.empty() && m.compression_format != "zstd")
      throw Error(meta.string() + ": compression_format '" + m.compression_format + "' is not supported (zstd)");
    if (m.compression_mode == "FILE" && !m.compression_format.empty())
      throw Error(meta.string() +
                  ": the storage files are compressed whole (compression_mode FILE): decompress "
                  "them first (`ros2 bag decompress`, or zstd -d and edit metadata.yaml)");
    zstd_messages_ = m.compression_mode == "MESSAGE" && m.compression_format == "zstd";
    for (const std::string& f : m.relative_file_paths) files.push_back((fs::path(dir) / f).string());
    if (files.empty()) throw Error(meta.string() + ": relative_file_paths lists no storage file");
  } else {  // no metadata.yaml: the folder's storage files, as `ros2 bag reindex` would take them
    for (const auto& e : fs::directory_iterator(dir, ec))
      if (e.is_regular_file() && !storageOf(e.path()).empty()) files.push_back(e.path().string());
    std::sort(files.begin(), files.end());
    if (files.empty()) throw Error(dir + ": not a rosbag2 folder (no metadata.yaml, no .mcap or .db3 file)");
  }
  for (const std::string& f : files) {
    if (!storage.empty() && storageOf(f) != storage)
      throw Error(f + ": listed in " + meta.string() + " (storage " + storage + ") but not a ." +
                  (storage == "mcap" ? "mcap" : "db3") + " file");
    openFile(f);
  }
  kind_ = "rosbag2 folder " + dir + " (" + storageOf(files.front()) + ", " + std::to_string(files.size()) +
          (files.size() == 1 ? " file" : " files") + (zstd_messages_ ? ", zstd messages" : "") + ")";
}

void Recording::openFile(const std::string& path) {
  File f;
  f.path = path;
  const std::string storage = storageOf(path);
  if (storage == "mcap") {
    f.mcap = std::make_unique<mcap::McapReader>(path);
    if (!f.mcap->header().profile.empty() && f.mcap->header().profile != "ros2")
      throw Error(path + ": MCAP profile '" + f.mcap->header().profile + "', not a ROS 2 recording (profile ros2)");
    for (const auto& [id, c] : f.mcap->channels()) {
      RecordedTopic t;
      t.name = c.topic;
      t.serialization_format = c.message_encoding;
      if (const auto s = f.mcap->schemas().find(c.schema_id); s != f.mcap->schemas().end()) {
        t.type = s->second.name;
        t.definition_encoding = s->second.encoding;
        t.definition.assign(s->second.data.begin(), s->second.data.end());
      }
      f.topic_of[id] = c.topic;
      addTopic(t, path);
    }
    for (const mcap::MessageRef& r : f.mcap->messages()) ++topics_[f.topic_of[r.channel_id]].message_count;
  } else if (storage == "sqlite3") {
    f.sqlite = std::make_unique<SqliteBag>(path);
    for (const auto& [id, ti] : f.sqlite->topics()) {
      f.topic_of[id] = ti.name;
      addTopic({ti.name, ti.type, ti.serialization_format, ti.definition, ti.definition_encoding, path, 0}, path);
    }
    for (const SqliteMessageRef& r : f.sqlite->messages()) ++topics_[f.topic_of[r.topic_id]].message_count;
  } else {
    throw Error(path + ": not a ROS 2 recording (expected a .mcap or .db3 file, or a rosbag2 folder)");
  }
  if (kind_.empty()) kind_ = (storage == "mcap" ? "MCAP file " : "rosbag2 SQLite file ") + path;
  files_.push_back(std::move(f));
}

void Recording::addTopic(const RecordedTopic& t, const std::string& file) {
  auto [it, added] = topics_.emplace(t.name, t);
  if (added) {
    it->second.where = file;
    it->second.message_count = 0;
    return;
  }
  if (it->second.type != t.type)
    throw Error(file + ": topic " + t.name + " holds " + t.type + ", but " + it->second.where + " has it as " +
                it->second.type);
  if (it->second.definition.empty() && !t.definition.empty()) {
    it->second.definition = t.definition;
    it->second.definition_encoding = t.definition_encoding;
    it->second.where = file;
  }
}

std::vector<StoredMessage> Recording::messages(const std::string& topic) const {
  std::vector<StoredMessage> out;
  for (std::size_t i = 0; i < files_.size(); ++i) {
    const File& f = files_[i];
    std::set<std::int64_t> ids;
    for (const auto& [id, name] : f.topic_of)
      if (name == topic) ids.insert(id);
    if (ids.empty()) continue;
    if (f.mcap) {
      for (const mcap::MessageRef& r : f.mcap->messages())
        if (ids.count(r.channel_id)) out.push_back({i, std::int64_t(r.log_time), r, 0});
    } else {
      for (const SqliteMessageRef& r : f.sqlite->messages())
        if (ids.count(r.topic_id)) out.push_back({i, r.timestamp, {}, r.id});
    }
  }
  std::stable_sort(out.begin(), out.end(),
                   [](const StoredMessage& a, const StoredMessage& b) { return a.time_ns < b.time_ns; });
  return out;
}

MessageBytes Recording::read(const StoredMessage& m) {
  File& f = files_.at(m.file);
  MessageBytes b;
  if (f.mcap) {
    const mcap::MessageView v = f.mcap->read(m.mcap);
    b = {v.data, v.size};
  } else {
    const std::vector<std::uint8_t>& bytes = f.sqlite->read(m.row);
    b = {bytes.data(), bytes.size()};
  }
  if (!zstd_messages_) return b;
  const unsigned long long size = ZSTD_getFrameContentSize(b.data, b.size);
  if (size == ZSTD_CONTENTSIZE_ERROR || size == ZSTD_CONTENTSIZE_UNKNOWN || size > kMaxMessageBytes)
    throw Error(fileOf(m) + ": a zstd-compressed message without a valid frame size (compression_mode MESSAGE)");
  buffer_.resize(std::size_t(size));
  const std::size_t got = ZSTD_decompress(buffer_.data(), buffer_.size(), b.data, b.size);
  if (ZSTD_isError(got) || got != size)
    throw Error(fileOf(m) + ": a zstd-compressed message does not decompress: " +
                (ZSTD_isError(got) ? ZSTD_getErrorName(got) : "short"));
  return {buffer_.data(), buffer_.size()};
}

MessageBytes Recording::readPrefix(const StoredMessage& m, std::size_t n) {
  File& f = files_.at(m.file);
  if (!f.sqlite || zstd_messages_) return read(m);
  const std::vector<std::uint8_t>& bytes = f.sqlite->readPrefix(m.row, n);
  return {bytes.data(), bytes.size()};
}

std::string Recording::fileOf(const StoredMessage& m) const { return files_.at(m.file).path; }

}  // namespace vsgrasp::rosbag2
