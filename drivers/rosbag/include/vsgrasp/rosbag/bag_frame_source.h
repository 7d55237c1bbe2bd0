#pragma once
// ROS 1 bags (format 2.0, rosbag_storage) as frame sources, and organised
// PointCloud2 bags written from frames. No ROS type in this header: the ROS
// headers stay in bag_frame_source.cpp.
//
// A bag's frames come from either
//  - one organised sensor_msgs/PointCloud2 topic (fields x, y, z and rgb or
//    rgba, float32, height > 1), e.g. /camera/depth_registered/points; the
//    intrinsics come from a sensor_msgs/CameraInfo topic beside it
//    (<namespace>/camera_info) when the bag has one, else are fitted to the
//    first cloud's XYZ grid; or
//  - a colour and a depth sensor_msgs/Image topic (colour rgb8 or bgr8; depth
//    16UC1 in millimetres or 32FC1 in metres, 0 = missing) registered to each
//    other, and a CameraInfo topic, e.g.
//    /camera/color/image_raw,/camera/aligned_depth_to_color/image_raw.
//    The CameraInfo is the depth topic's (<depth namespace>/camera_info), else
//    the colour topic's, unless a third topic names it.
#include <memory>
#include <string>

#include "vsgrasp/clouds/frame_source.h"

namespace vsgrasp {

class BagFrameSource : public FrameSource {
 public:
  // `topic`: CLOUD_TOPIC, or COLOR_TOPIC,DEPTH_TOPIC[,CAMERA_INFO_TOPIC];
  // empty: the bag's only PointCloud2 topic. Throws vsgrasp::Error naming the
  // file and the topic: no such file, not a bag or a truncated one, a corrupt
  // one (a length or offset outside the file: the error names the byte and
  // the field, checked before rosbag reads it), no such topic (the error lists
  // the bag's topics), a topic of another type.
  BagFrameSource(const std::string& path, const std::string& topic = "");
  ~BagFrameSource() override;
  // Throws vsgrasp::Error naming the file, topic and stamp for an unorganised
  // cloud, sizes that disagree, unknown encodings or fields.
  std::optional<RgbdFrame> next() override;
  long size() const override;
  std::string describe() const override;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

// Makes openFrameSource() open *.bag files with BagFrameSource (the topic is
// FrameSourceOptions::topic). Call once at start-up.
void registerBagFrameSource();

// Writes frames as an organised PointCloud2 topic (x, y, z, rgb float32,
// 16 bytes a point, NaN where depth is missing, stamps from the frames) and
// each frame's intrinsics as a CameraInfo topic beside it
// (<namespace>/camera_info). The bag is written under a temporary name
// beside `path` and renamed by close(): nothing half-written is ever at
// `path`; without close() the temporary is removed.
class BagCloudWriter {
 public:
  BagCloudWriter(const std::string& path, const std::string& topic = "/camera/depth_registered/points",
                 const std::string& frame_id = "camera_rgb_optical_frame");
  ~BagCloudWriter();
  void add(const RgbdFrame& frame);
  void close();

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace vsgrasp
