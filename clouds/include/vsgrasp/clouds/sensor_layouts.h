#pragma once
// RgbdFrame <-> the byte layouts of sensor_msgs PointCloud2 and Image, which
// ROS 1 and ROS 2 share: one conversion for the ROS 1 bag reader and bridge
// (drivers/rosbag, drivers/ros) and the ROS 2 recordings (drivers/rosbag2), so
// that the same frame gives the same pixels whichever container held it.
// Views only: no ROS type, no copy of the message's data. Errors name `what`
// (file, topic, stamp).
#include <array>
#include <cstddef>
#include <cstdint>
#include <opencv2/core.hpp>
#include <string>
#include <utility>
#include <vector>

#include "vsgrasp/clouds/rgbd_frame.h"

namespace vsgrasp {

// sensor_msgs/PointField's datatypes (the same numbers in ROS 1 and ROS 2).
enum class PointFieldType : std::uint8_t { Int8 = 1, Uint8, Int16, Uint16, Int32, Uint32, Float32, Float64 };

struct PointFieldLayout {
  std::string name;
  std::uint32_t offset = 0;
  std::uint8_t datatype = 0;
  std::uint32_t count = 0;
};

struct PointCloudLayout {
  std::uint32_t height = 0, width = 0;
  std::vector<PointFieldLayout> fields;
  bool is_bigendian = false;
  std::uint32_t point_step = 0, row_step = 0;
  const std::uint8_t* data = nullptr;
  std::size_t data_size = 0;
};

struct ImageLayout {
  std::uint32_t height = 0, width = 0;
  std::string encoding;
  bool is_bigendian = false;
  std::uint32_t step = 0;
  const std::uint8_t* data = nullptr;
  std::size_t data_size = 0;
};

// Organised cloud (float32 x, y, z; rgb or rgba, float32 or uint32) ->
// frame.depth (z, NaN where a coordinate is missing) and frame.color (BGR);
// `xyz` (CV_32FC3) too when given, for fitting intrinsics. Throws for an
// unorganised cloud, missing fields and sizes that disagree.
void cloudLayoutToImages(const PointCloudLayout& m, const std::string& what, RgbdFrame& f, cv::Mat* xyz);
// rgb8 or bgr8 -> BGR (a copy).
cv::Mat colourFromLayout(const ImageLayout& m, const std::string& what);
// 16UC1 / mono16 (mm) or 32FC1 (m) -> metres, NaN where missing (0 or non-finite).
cv::Mat depthFromLayout(const ImageLayout& m, const std::string& what);

// Frame -> an organised cloud's points: x, y, z, rgb float32, 16 bytes a
// point, NaN where depth is missing; `data` resized (its capacity reused).
// The fields are kCloudFields.
void frameToCloudData(const RgbdFrame& frame, std::vector<std::uint8_t>& data);
extern const std::vector<PointFieldLayout> kCloudFields;  // x 0, y 4, z 8, rgb 12; float32
inline constexpr std::uint32_t kCloudPointStep = 16;

// Topic names as the recorded-topic readers and writers use them.
// "/a/b/image_raw" -> "/a/b/camera_info": image_transport's convention.
std::string cameraInfoTopicBeside(const std::string& topic);
// "a/b" -> "/a/b": names on the command line may leave out the leading slash.
std::string absoluteTopic(const std::string& topic);

// What a `--topic` value picks in a recording: CLOUD (a PointCloud2 topic) or
// COLOR,DEPTH[,CAMERA_INFO] (Image topics), absolute; an empty value picks the
// recording's only PointCloud2 topic (`cloud_topics`). Errors name `path`, say
// what to choose and list the recording's topics: "(the <noun> has <topic_list>)".
struct TopicChoice {
  std::string cloud;  // set: a cloud recording; else colour and depth are
  std::string colour, depth, camera_info;
};
TopicChoice chooseTopics(const std::string& path, const std::string& topic_spec,
                         const std::vector<std::string>& cloud_topics, const std::string& noun,
                         const std::string& topic_list);

// A CameraInfo's matrices for a pinhole camera: K, R = I, P = [K | 0] (row-major).
struct CameraInfoMatrices {
  std::array<double, 9> K, R;
  std::array<double, 12> P;
};
CameraInfoMatrices cameraInfoMatrices(const PinholeIntrinsics& k);

// A CameraInfo's K (row-major 3 x 3) and size as intrinsics; throws for an
// uncalibrated camera (K without focal lengths).
PinholeIntrinsics intrinsicsFromCameraInfo(std::uint32_t width, std::uint32_t height, const double* K,
                                           const std::string& distortion_model, const std::vector<double>& D,
                                           const std::string& what);

// Throws "WHAT: mismatched sizes: IMAGE_KIND W x H, SOURCE w x h" unless the
// intrinsics are for an image of `image`'s size (SOURCE: where they came from).
void checkIntrinsicsSize(const PinholeIntrinsics& k, const cv::Mat& image, const std::string& what,
                         const std::string& image_kind, const std::string& source);

// A recorded colour/depth pair as a frame: both of one size (the depth must be
// registered to the colour), the pair's CameraInfo intrinsics (their size taken
// from the depth where the CameraInfo leaves it out) checked against it, the
// depth's stamp and frame id (kept at RgbdFrame's default when empty). `what`
// names the depth message in errors.
RgbdFrame pairedFrame(cv::Mat colour, cv::Mat depth, PinholeIntrinsics k, double stamp_s, const std::string& frame_id,
                      const std::string& what, const std::string& colour_topic, const std::string& info_topic);

// Pairing registered colour and depth streams by header stamp (ns), the rule
// of every recorded-topic reader: each depth image takes the colour image
// nearest in stamp if it is within half a frame period (the median step
// between depth stamps; 1/30 s for a single image). Depth images without one
// are counted. `pairs` are indices into the two lists, in depth stamp order.
struct StampPairing {
  std::vector<std::pair<std::size_t, std::size_t>> pairs;  // colour, depth
  double tolerance_s = 0;
  long unmatched_depth = 0;
};
StampPairing pairByStamp(const std::vector<std::int64_t>& colour_ns, const std::vector<std::int64_t>& depth_ns);
// The index of the stamp nearest `t` in ascending `sorted_ns` (not empty),
// whatever the distance: a recording's intrinsics do not change.
std::size_t nearestStamp(const std::vector<std::int64_t>& sorted_ns, std::int64_t t);

}  // namespace vsgrasp
