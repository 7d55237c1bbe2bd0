#pragma once
// The ROS 2 messages vsgrasp reads and writes, and our own CDR (XCDR1,
// little-endian, the encapsulation rosbag2 stores: 00 01 00 00) for them. No
// ROS: plain structs. Big-endian CDR (00 00) is read too.
//
// Decoding never copies the large arrays: `data` points into the buffer given,
// which must outlive the struct. Every length is checked against the bytes
// left before it is used: a message that ends early or claims more than it
// holds throws vsgrasp::Error "WHAT: TYPE message of N bytes: ..." naming the
// field.
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace vsgrasp::ros2 {

// Type names as rosbag2 and MCAP's ros2 profile spell them.
inline constexpr const char* kPointCloud2 = "sensor_msgs/msg/PointCloud2";
inline constexpr const char* kImage = "sensor_msgs/msg/Image";
inline constexpr const char* kCameraInfo = "sensor_msgs/msg/CameraInfo";
inline constexpr const char* kCompressedImage = "sensor_msgs/msg/CompressedImage";

struct Time {
  std::int32_t sec = 0;
  std::uint32_t nanosec = 0;
  double seconds() const { return double(sec) + 1e-9 * double(nanosec); }
  std::int64_t nanoseconds() const { return std::int64_t(sec) * 1000000000 + std::int64_t(nanosec); }
};
struct Header {
  Time stamp;
  std::string frame_id;
};
struct PointField {
  enum : std::uint8_t { INT8 = 1, UINT8, INT16, UINT16, INT32, UINT32, FLOAT32, FLOAT64 };
  std::string name;
  std::uint32_t offset = 0;
  std::uint8_t datatype = 0;
  std::uint32_t count = 0;
};
struct PointCloud2 {
  Header header;
  std::uint32_t height = 0, width = 0;
  std::vector<PointField> fields;
  bool is_bigendian = false;
  std::uint32_t point_step = 0, row_step = 0;
  const std::uint8_t* data = nullptr;
  std::size_t data_size = 0;
  bool is_dense = false;
};
struct Image {
  Header header;
  std::uint32_t height = 0, width = 0;
  std::string encoding;
  std::uint8_t is_bigendian = 0;
  std::uint32_t step = 0;
  const std::uint8_t* data = nullptr;
  std::size_t data_size = 0;
};
struct RegionOfInterest {
  std::uint32_t x_offset = 0, y_offset = 0, height = 0, width = 0;
  bool do_rectify = false;
};
struct CameraInfo {
  Header header;
  std::uint32_t height = 0, width = 0;
  std::string distortion_model;
  std::vector<double> d;
  std::array<double, 9> k{}, r{};
  std::array<double, 12> p{};
  std::uint32_t binning_x = 0, binning_y = 0;
  RegionOfInterest roi;
};
struct CompressedImage {
  Header header;
  std::string format;
  const std::uint8_t* data = nullptr;
  std::size_t data_size = 0;
};

// Decoders of one serialised message (encapsulation header included).
// `what` names the message in errors (file, topic, time).
Header decodeHeader(const std::uint8_t* p, std::size_t n, const std::string& what);  // any type that starts with one
PointCloud2 decodePointCloud2(const std::uint8_t* p, std::size_t n, const std::string& what);
Image decodeImage(const std::uint8_t* p, std::size_t n, const std::string& what);
CameraInfo decodeCameraInfo(const std::uint8_t* p, std::size_t n, const std::string& what);
CompressedImage decodeCompressedImage(const std::uint8_t* p, std::size_t n, const std::string& what);

// Encoders: `out` is replaced by the serialised message (little-endian CDR,
// encapsulation header included); its capacity is reused.
void encode(const PointCloud2& m, std::vector<std::uint8_t>& out);
void encode(const Image& m, std::vector<std::uint8_t>& out);
void encode(const CameraInfo& m, std::vector<std::uint8_t>& out);
void encode(const CompressedImage& m, std::vector<std::uint8_t>& out);

// The message definition of `type` (one of the four above) in the `ros2msg`
// encoding rosbag2 stores (MCAP schemas, message_definitions): the type's
// .msg text, then each dependency after a line of 80 '=' and "MSG: pkg/Name".
std::string messageDefinition(const std::string& type);

// True for the four types above (and std_msgs/msg/Header-free nothing else).
bool isDecodedType(const std::string& type);

// Checks a definition stored in a file against the layout the decoder of
// `type` reads: the same fields, types and order in the type and each nested
// type (comments, blank lines, constants and default values ignored; "pkg/Name"
// and "pkg/msg/Name" alike). Throws vsgrasp::Error "WHAT: TYPE: ..." naming
// the type and the first field that differs, and for encodings other than
// "ros2msg". An empty definition (older rosbag2 SQLite files store none) is
// not checked: returns false; true when checked.
bool checkDefinition(const std::string& type, const std::string& encoding, const std::string& definition,
                     const std::string& what);

}  // namespace vsgrasp::ros2
