// Frames written as a ROS 2 recording (Rosbag2CloudWriter): one PointCloud2
// and one CameraInfo message per frame, CDR, in an MCAP file or a rosbag2
// SQLite folder.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>

#include "vsgrasp/clouds/error.h"
#include "vsgrasp/clouds/sensor_layouts.h"
#include "vsgrasp/rosbag2/mcap.h"
#include "vsgrasp/rosbag2/ros2_messages.h"
#include "vsgrasp/rosbag2/rosbag2_frame_source.h"
#include "vsgrasp/rosbag2/rosbag2_storage.h"

namespace fs = std::filesystem;

namespace vsgrasp {

namespace {

// What `ros2 bag record` stores for a sensor stream's publisher (sensor-data
// QoS: best effort, volatile, depth 5), so `ros2 bag play` offers the same.
constexpr const char* kSensorQos =
    "- history: 3\n  depth: 0\n  reliability: 2\n  durability: 2\n  deadline:\n    sec: 9223372036\n    nsec: "
    "854775807\n  lifespan:\n    sec: 9223372036\n    nsec: 854775807\n  liveliness: 1\n  liveliness_lease_duration:\n"
    "    sec: 9223372036\n    nsec: 854775807\n  avoid_ros_namespace_conventions: false";

ros2::Time timeOf(double stamp_s) {
  const std::int64_t ns = std::llround(stamp_s * 1e9);
  return {std::int32_t(ns / 1000000000), std::uint32_t(ns % 1000000000)};
}

ros2::CameraInfo cameraInfoOf(const PinholeIntrinsics& k, const ros2::Header& h) {
  ros2::CameraInfo info;
  info.header = h;
  info.width = std::uint32_t(k.width);
  info.height = std::uint32_t(k.height);
  info.distortion_model = k.distortion_model;
  info.d = k.distortion;
  const CameraInfoMatrices m = cameraInfoMatrices(k);
  info.k = m.K, info.r = m.R, info.p = m.P;
  return info;
}

}  // namespace

struct Rosbag2CloudWriter::Impl {
  std::string path, topic, info_topic, frame_id;
  Storage storage = Storage::Mcap;
  std::optional<mcap::McapWriter> mcap;
  std::uint16_t cloud_channel = 0, info_channel = 0;
  // Sqlite3: the folder is built at a temporary sibling and renamed by close().
  std::string tmp_dir;
  std::optional<rosbag2::SqliteBagWriter> db;
  std::int64_t cloud_id = 0, info_id = 0;
  rosbag2::BagMetadata meta;
  std::vector<std::uint8_t> points, bytes;
  bool closed = false;

  void openMcap(const std::string& compression) {
    mcap::McapWriteOptions o;
    o.profile = "ros2";
    o.compression = compression;
    mcap.emplace(path, o);
    const mcap::StringMap qos = {{"offered_qos_profiles", kSensorQos}};
    const std::uint16_t cloud_schema =
        mcap->addSchema(ros2::kPointCloud2, "ros2msg", ros2::messageDefinition(ros2::kPointCloud2));
    const std::uint16_t info_schema =
        mcap->addSchema(ros2::kCameraInfo, "ros2msg", ros2::messageDefinition(ros2::kCameraInfo));
    cloud_channel = mcap->addChannel(cloud_schema, topic, "cdr", qos);
    info_channel = mcap->addChannel(info_schema, info_topic, "cdr", qos);
  }

  void openSqlite(const std::string& compression) {
    if (!compression.empty())
      throw Error(path + ": compression '" + compression + "' is for MCAP chunks; the SQLite storage has none");
    std::error_code ec;
    if (fs::exists(path, ec)) throw Error(path + ": exists already (a rosbag2 folder is written new)");
    tmp_dir = (fs::path(path).parent_path() / ("." + fs::path(path).filename().string() + ".tmp")).string();
    fs::remove_all(tmp_dir, ec);
    if (!fs::create_directories(tmp_dir, ec))
      throw Error(path + ": cannot create the folder beside it (" + ec.message() + ")");
    const std::string name = fs::path(path).filename().string() + "_0.db3";
    db.emplace((fs::path(tmp_dir) / name).string());
    cloud_id = db->addTopic(
        {topic, ros2::kPointCloud2, "cdr", kSensorQos, ros2::messageDefinition(ros2::kPointCloud2), "ros2msg"});
    info_id = db->addTopic(
        {info_topic, ros2::kCameraInfo, "cdr", kSensorQos, ros2::messageDefinition(ros2::kCameraInfo), "ros2msg"});
    meta.storage_identifier = "sqlite3";
    meta.relative_file_paths = {name};
    meta.topics = {{topic, ros2::kPointCloud2, "cdr", kSensorQos, 0},
                   {info_topic, ros2::kCameraInfo, "cdr", kSensorQos, 0}};
  }

  void write(bool cloud, std::int64_t ns) {
    if (mcap) {
      mcap->write(cloud ? cloud_channel : info_channel, std::uint64_t(ns), std::uint64_t(ns), bytes.data(),
                  bytes.size());
      return;
    }
    db->write(cloud ? cloud_id : info_id, ns, bytes.data(), bytes.size());
    ++meta.topics[cloud ? 0 : 1].message_count;
    ++meta.message_count;
    if (meta.message_count == 1) meta.starting_time_ns = ns;
    meta.duration_ns = std::max(meta.duration_ns, ns - meta.starting_time_ns);
  }
};

Rosbag2CloudWriter::Rosbag2CloudWriter(const std::string& path, Storage storage, const std::string& topic,
                                       const std::string& frame_id, const std::string& compression)
    : impl_(std::make_unique<Impl>()) {
  Impl& w = *impl_;
  // "out/" names the folder out: its name gives the .db3's.
  w.path = fs::path(path).filename().empty() ? fs::path(path).parent_path().string() : path;
  w.topic = absoluteTopic(topic);
  // A ROS 2 topic name: segments of letters, digits and '_' between single slashes.
  const bool valid = w.topic.size() > 1 && w.topic.back() != '/' && w.topic.find("//") == std::string::npos &&
                     w.topic.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_/") ==
                         std::string::npos;
  if (!valid) throw Error(path + ": topic '" + topic + "' is not a usable ROS 2 topic name");
  w.info_topic = cameraInfoTopicBeside(w.topic);
  w.frame_id = frame_id;
  w.storage = storage;
  if (storage == Storage::Mcap)
    w.openMcap(compression);
  else
    w.openSqlite(compression);
}

Rosbag2CloudWriter::~Rosbag2CloudWriter() {
  if (impl_->closed || impl_->tmp_dir.empty()) return;
  impl_->db.reset();  // removes its temporary file
  std::error_code ec;
  fs::remove_all(impl_->tmp_dir, ec);
}

void Rosbag2CloudWriter::add(const RgbdFrame& frame) {
  Impl& w = *impl_;
  validateFrame(frame, w.path + ": frame to write");
  ros2::Header h{timeOf(frame.stamp_s), w.frame_id};
  const std::int64_t ns = h.stamp.nanoseconds();
  frameToCloudData(frame, w.points);
  ros2::PointCloud2 m;
  m.header = h;
  m.height = std::uint32_t(frame.height());
  m.width = std::uint32_t(frame.width());
  for (const PointFieldLayout& f : kCloudFields) m.fields.push_back({f.name, f.offset, f.datatype, f.count});
  m.point_step = kCloudPointStep;
  m.row_step = kCloudPointStep * m.width;
  m.data = w.points.data();
  m.data_size = w.points.size();
  ros2::encode(m, w.bytes);
  w.write(true, ns);
  ros2::encode(cameraInfoOf(frame.intrinsics, h), w.bytes);
  w.write(false, ns);
}

void Rosbag2CloudWriter::close() {
  Impl& w = *impl_;
  if (w.mcap) {
    w.mcap->close();
    w.closed = true;
    return;
  }
  w.meta.ros_distro = "jazzy";
  w.db->close(rosbag2::bagMetadataYaml(w.meta));
  w.db.reset();
  const std::string yaml = rosbag2::bagMetadataYaml(w.meta);
  const fs::path meta_path = fs::path(w.tmp_dir) / "metadata.yaml";
  if (FILE* f = std::fopen(meta_path.c_str(), "wb")) {
    const bool ok = std::fwrite(yaml.data(), 1, yaml.size(), f) == yaml.size();
    if (std::fclose(f) != 0 || !ok) throw Error(meta_path.string() + ": cannot write");
  } else {
    throw Error(meta_path.string() + ": cannot create");
  }
  std::error_code ec;
  fs::rename(w.tmp_dir, w.path, ec);
  if (ec) throw Error(w.path + ": cannot rename the written folder into place (" + ec.message() + ")");
  w.closed = true;
}

}  // namespace vsgrasp
