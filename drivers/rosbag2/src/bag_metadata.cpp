// A rosbag2 folder's metadata.yaml (rosbag2_storage's yaml.hpp, versions 1-9),
// read and written with yaml-cpp. Unknown keys are ignored, as rosbag2 does.
#include <yaml-cpp/yaml.h>

#include <filesystem>

#include "vsgrasp/clouds/error.h"
#include "vsgrasp/rosbag2/rosbag2_storage.h"

namespace vsgrasp::rosbag2 {
namespace {

// Reads the fields of one YAML map; errors name the file and the field's path.
class FieldReader {
 public:
  FieldReader(const YAML::Node& node, std::string file, std::string path)
      : node_(node), file_(std::move(file)), path_(std::move(path)) {
    if (!node_.IsMap()) fail("", "is not a map");
  }

  [[noreturn]] void fail(const std::string& key, const std::string& why) const {
    const std::string field = key.empty() ? path_ : path_ + "." + key;
    throw Error(file_ + ": " + field + " " + why);
  }

  YAML::Node optional(const std::string& key) const { return node_[key]; }
  YAML::Node required(const std::string& key) const {
    YAML::Node n = node_[key];
    if (!n || n.IsNull()) fail(key, "is missing");
    return n;
  }
  FieldReader map(const std::string& key) const { return FieldReader(required(key), file_, path_ + "." + key); }

  template <typename T>
  T get(const std::string& key, const char* kind, T fallback) const {
    const YAML::Node n = node_[key];
    if (!n || n.IsNull()) return fallback;
    return as<T>(n, key, kind);
  }
  template <typename T>
  T need(const std::string& key, const char* kind) const {
    return as<T>(required(key), key, kind);
  }

  std::vector<std::string> strings(const std::string& key) const {
    const YAML::Node n = required(key);
    if (!n.IsSequence()) fail(key, "is not a list");
    std::vector<std::string> out;
    for (const YAML::Node& item : n) out.push_back(as<std::string>(item, key, "a string"));
    return out;
  }
  const std::string& file() const { return file_; }
  const std::string& path() const { return path_; }

 private:
  template <typename T>
  T as(const YAML::Node& n, const std::string& key, const char* kind) const {
    if (!n.IsScalar()) fail(key, std::string("is not ") + kind);
    try {
      return n.as<T>();
    } catch (const YAML::Exception&) {
      fail(key, std::string("is not ") + kind + ": " + n.Scalar());
    }
  }

  YAML::Node node_;
  std::string file_, path_;
};

// A string in versions up to 8; a sequence of QoS maps from version 9. Kept as YAML text either way.
std::string qosText(const YAML::Node& n) {
  if (!n || n.IsNull()) return "";
  if (n.IsScalar()) return n.Scalar();
  YAML::Emitter out;
  out << n;
  return out.c_str();
}

BagTopic readTopic(const YAML::Node& item, const std::string& file, std::size_t i) {
  const FieldReader entry(item, file,
                          "rosbag2_bagfile_information.topics_with_message_count[" + std::to_string(i) + "]");
  const FieldReader meta = entry.map("topic_metadata");
  BagTopic t;
  t.name = meta.need<std::string>("name", "a string");
  t.type = meta.need<std::string>("type", "a string");
  t.serialization_format = meta.get<std::string>("serialization_format", "a string", "");
  t.offered_qos_profiles = qosText(meta.optional("offered_qos_profiles"));
  t.message_count = entry.get<std::uint64_t>("message_count", "an unsigned integer", 0);
  return t;
}

BagMetadata readInformation(const YAML::Node& root, const std::string& file) {
  if (!root.IsMap() || !root["rosbag2_bagfile_information"])
    throw Error(file + ": no rosbag2_bagfile_information (not a rosbag2 metadata.yaml)");
  const FieldReader info(root["rosbag2_bagfile_information"], file, "rosbag2_bagfile_information");
  BagMetadata m;
  m.version = info.get<int>("version", "an integer", 1);
  m.storage_identifier = info.need<std::string>("storage_identifier", "a string");
  m.relative_file_paths = info.strings("relative_file_paths");
  if (info.optional("duration")) m.duration_ns = info.map("duration").get<std::int64_t>("nanoseconds", "an integer", 0);
  if (info.optional("starting_time"))
    m.starting_time_ns = info.map("starting_time").get<std::int64_t>("nanoseconds_since_epoch", "an integer", 0);
  m.message_count = info.get<std::uint64_t>("message_count", "an unsigned integer", 0);
  const YAML::Node topics = info.required("topics_with_message_count");
  if (!topics.IsSequence()) info.fail("topics_with_message_count", "is not a list");
  for (std::size_t i = 0; i < topics.size(); ++i) m.topics.push_back(readTopic(topics[i], file, i));
  m.compression_format = info.get<std::string>("compression_format", "a string", "");
  m.compression_mode = info.get<std::string>("compression_mode", "a string", "");
  m.ros_distro = info.get<std::string>("ros_distro", "a string", "");
  return m;
}

// Version 9 stores the QoS profiles as a YAML sequence; a string from an
// older file is parsed back into one (rosbag2 reads their integer enums too).
YAML::Node qosNode(const std::string& text) {
  if (text.empty()) return YAML::Node(YAML::NodeType::Sequence);
  try {
    YAML::Node n = YAML::Load(text);
    if (n.IsSequence()) return n;
  } catch (const YAML::Exception&) {
  }
  return YAML::Node(YAML::NodeType::Sequence);
}

void emitTime(YAML::Emitter& out, const char* key, const char* unit, std::int64_t ns) {
  out << YAML::Key << key << YAML::Value << YAML::BeginMap << YAML::Key << unit << YAML::Value << ns << YAML::EndMap;
}

void emitTopics(YAML::Emitter& out, const std::vector<BagTopic>& topics) {
  out << YAML::Key << "topics_with_message_count" << YAML::Value << YAML::BeginSeq;
  for (const BagTopic& t : topics) {
    out << YAML::BeginMap << YAML::Key << "topic_metadata" << YAML::Value << YAML::BeginMap;
    out << YAML::Key << "name" << YAML::Value << t.name;
    out << YAML::Key << "type" << YAML::Value << t.type;
    out << YAML::Key << "serialization_format" << YAML::Value
        << (t.serialization_format.empty() ? "cdr" : t.serialization_format);
    const YAML::Node qos = qosNode(t.offered_qos_profiles);
    out << YAML::Key << "offered_qos_profiles" << YAML::Value;
    if (qos.size() == 0) out << YAML::Flow;  // "[]" on the key's line
    out << qos;
    out << YAML::Key << "type_description_hash" << YAML::Value << "";
    out << YAML::EndMap << YAML::Key << "message_count" << YAML::Value << t.message_count << YAML::EndMap;
  }
  out << YAML::EndSeq;
}

// rosbag2 requires `files` from version 5. Only the whole bag's span and count
// are known here: they go to a single file; several files get the span and 0.
void emitFiles(YAML::Emitter& out, const BagMetadata& m) {
  out << YAML::Key << "files" << YAML::Value << YAML::BeginSeq;
  for (const std::string& f : m.relative_file_paths) {
    out << YAML::BeginMap << YAML::Key << "path" << YAML::Value << f;
    emitTime(out, "starting_time", "nanoseconds_since_epoch", m.starting_time_ns);
    emitTime(out, "duration", "nanoseconds", m.duration_ns);
    out << YAML::Key << "message_count" << YAML::Value
        << (m.relative_file_paths.size() == 1 ? m.message_count : std::uint64_t(0)) << YAML::EndMap;
  }
  out << YAML::EndSeq;
}

}  // namespace

BagMetadata readBagMetadata(const std::string& path) {
  std::error_code ec;
  const std::string file =
      std::filesystem::is_directory(path, ec) ? (std::filesystem::path(path) / "metadata.yaml").string() : path;
  YAML::Node root;
  try {
    root = YAML::LoadFile(file);
  } catch (const YAML::BadFile&) {
    throw Error(file + ": cannot read");
  } catch (const YAML::Exception& e) {
    throw Error(file + ": not YAML: " + e.what());
  }
  try {
    return readInformation(root, file);
  } catch (const YAML::Exception& e) {  // a node yaml-cpp refused to walk
    throw Error(file + ": " + e.what());
  }
}

std::string bagMetadataYaml(const BagMetadata& m) {
  YAML::Emitter out;
  out << YAML::BeginMap << YAML::Key << "rosbag2_bagfile_information" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "version" << YAML::Value << 9;
  out << YAML::Key << "storage_identifier" << YAML::Value << m.storage_identifier;
  emitTime(out, "duration", "nanoseconds", m.duration_ns);
  emitTime(out, "starting_time", "nanoseconds_since_epoch", m.starting_time_ns);
  out << YAML::Key << "message_count" << YAML::Value << m.message_count;
  emitTopics(out, m.topics);
  out << YAML::Key << "compression_format" << YAML::Value << m.compression_format;
  out << YAML::Key << "compression_mode" << YAML::Value << m.compression_mode;
  out << YAML::Key << "relative_file_paths" << YAML::Value << m.relative_file_paths;
  emitFiles(out, m);
  out << YAML::Key << "custom_data" << YAML::Value << YAML::Null;
  out << YAML::Key << "ros_distro" << YAML::Value << m.ros_distro;
  out << YAML::EndMap << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

}  // namespace vsgrasp::rosbag2
