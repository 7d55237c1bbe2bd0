#pragma once
// ROS 2 recordings as frame sources, and frames written as ROS 2 recordings.
//
// A recording is a rosbag2 folder (metadata.yaml and the .db3 or .mcap files
// it lists; without metadata.yaml, the folder's .mcap or .db3 files in name
// order, as `ros2 bag reindex` would take them), a bare .mcap (profile ros2)
// or a bare .db3. Its frames come from, with the ROS 1 bag reader's rules
// (vsgrasp/rosbag/bag_frame_source.h):
//  - one organised sensor_msgs/msg/PointCloud2 topic; intrinsics from the
//    CameraInfo beside it (<namespace>/camera_info), else fitted to the first
//    cloud's XYZ grid; or
//  - a colour and a depth topic registered to each other, paired by header
//    stamp: sensor_msgs/msg/Image (colour rgb8 or bgr8; depth 16UC1 in mm or
//    32FC1 in m) or sensor_msgs/msg/CompressedImage (colour jpeg or png; depth
//    image_transport's compressedDepth png), and a CameraInfo topic (the
//    depth's sibling, else the colour's, unless a third topic names it).
// Messages must be CDR; each topic's stored message definition (MCAP schema,
// rosbag2 message_definitions) is checked against the layout our decoder
// reads before a message is decoded (ros2_messages.h), so a message type of
// another layout is refused naming the type. Files without definitions
// (rosbag2 SQLite before Iron) are read by type name, and describe() says so.
#include <memory>
#include <string>
#include <vector>

#include "vsgrasp/clouds/frame_source.h"

namespace vsgrasp {

struct Rosbag2TopicSummary {
  std::string name, type, serialization_format;
  long message_count = 0;
  bool decoded = false;  // a type a frame can be read from
};

class Rosbag2FrameSource : public FrameSource {
 public:
  // `topic` as for BagFrameSource: CLOUD, or COLOR,DEPTH[,CAMERA_INFO];
  // empty: the recording's only PointCloud2 topic. Throws vsgrasp::Error
  // naming the file (and topic): not a recording, a truncated or corrupt one,
  // no such topic (the error lists the recording's topics), a topic of
  // another type, serialisation or message layout.
  explicit Rosbag2FrameSource(const std::string& path, const std::string& topic = "");
  ~Rosbag2FrameSource() override;
  std::optional<RgbdFrame> next() override;
  long size() const override;
  std::string describe() const override;
  // Every topic of the recording, by name.
  std::vector<Rosbag2TopicSummary> topics() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

// Every topic of the recording at `path`, by name (`vsgrasp info`); throws
// vsgrasp::Error as the source does.
std::vector<Rosbag2TopicSummary> rosbag2Topics(const std::string& path);

// True for what Rosbag2FrameSource opens: a .mcap or .db3 file, or a folder
// with a metadata.yaml naming a rosbag2 storage or holding .mcap / .db3 files.
bool isRosbag2Path(const std::string& path);

// Makes openFrameSource() open ROS 2 recordings (isRosbag2Path) with
// Rosbag2FrameSource. Call once at start-up.
void registerRosbag2FrameSource();

// Writes frames as a ROS 2 recording: an organised PointCloud2 topic (x, y, z,
// rgb float32, 16 bytes a point, NaN where depth is missing, stamps from the
// frames) and each frame's intrinsics as a CameraInfo topic beside it, CDR,
// with their ros2msg definitions.
//  - Storage::Mcap: `path` is a .mcap file (profile ros2, `compression` "",
//    "lz4" or "zstd"), which `ros2 bag play` (Iron and later) and Foxglove open.
//  - Storage::Sqlite3: `path` is a rosbag2 folder: metadata.yaml and
//    NAME_0.db3 (schema 4), which `ros2 bag play` opens from Humble on.
// Written under temporary names and renamed by close(): nothing half-written
// is ever at `path`; without close() the temporaries are removed.
class Rosbag2CloudWriter {
 public:
  enum class Storage { Mcap, Sqlite3 };
  Rosbag2CloudWriter(const std::string& path, Storage storage, const std::string& topic = "/camera/depth/points",
                     const std::string& frame_id = "camera_rgb_optical_frame", const std::string& compression = "");
  ~Rosbag2CloudWriter();
  void add(const RgbdFrame& frame);
  void close();

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace vsgrasp
