// rosbag2's storage outside MCAP: our CDR for the four sensor_msgs types, the
// check of stored message definitions, the SQLite storage (reader and writer)
// and metadata.yaml. Real files: rosbag2's own test recordings under
// VSGRASP_SHARED_DATA/rosbag2 (skipped when absent).
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <set>

#include "../../test_util.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/rosbag2/ros2_messages.h"
#include "vsgrasp/rosbag2/rosbag2_storage.h"

namespace fs = std::filesystem;
using vsgrasp::Error;
using vsgrasp::test::TempDir;
namespace ros2 = vsgrasp::ros2;
namespace bag2 = vsgrasp::rosbag2;

namespace rosbag2_storage_test {

std::vector<std::uint8_t> pattern(std::size_t n, unsigned seed = 1) {
  std::vector<std::uint8_t> v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = std::uint8_t((i * 131 + seed * 7) ^ (i >> 8));
  return v;
}

ros2::Header header(const std::string& frame) {
  ros2::Header h;
  h.stamp.sec = 1700000123;
  h.stamp.nanosec = 456789;
  h.frame_id = frame;
  return h;
}

ros2::PointCloud2 cloud(const std::vector<std::uint8_t>& data, const std::string& frame = "cam") {
  ros2::PointCloud2 m;
  m.header = header(frame);
  m.height = 3;
  m.width = 7;
  // Names of 1, 2 and 5 characters: each following uint32 needs a different padding.
  m.fields = {{"x", 0, ros2::PointField::FLOAT32, 1},
              {"yz", 4, ros2::PointField::FLOAT32, 2},
              {"rgba_", 12, ros2::PointField::UINT32, 1}};
  m.is_bigendian = false;
  m.point_step = 16;
  m.row_step = 112;
  m.data = data.data();
  m.data_size = data.size();
  m.is_dense = true;
  return m;
}

ros2::Image image(const std::vector<std::uint8_t>& data) {
  ros2::Image m;
  m.header = header("color_optical");
  m.height = 2;
  m.width = 3;
  m.encoding = "rgb8";
  m.is_bigendian = 1;
  m.step = 9;
  m.data = data.data();
  m.data_size = data.size();
  return m;
}

ros2::CameraInfo cameraInfo(std::size_t n_distortion) {
  ros2::CameraInfo m;
  m.header = header("c");
  m.height = 480;
  m.width = 640;
  m.distortion_model = "plumb_bob";
  for (std::size_t i = 0; i < n_distortion; ++i) m.d.push_back(0.1 * double(i + 1));
  for (int i = 0; i < 9; ++i) m.k[i] = m.r[i] = 1.5 * i;
  for (int i = 0; i < 12; ++i) m.p[i] = -2.25 * i;
  m.binning_x = 2;
  m.binning_y = 3;
  m.roi = {1, 2, 3, 4, true};
  return m;
}

ros2::CompressedImage compressed(const std::vector<std::uint8_t>& data) {
  ros2::CompressedImage m;
  m.header = header("jpeg_frame");
  m.format = "rgb8; jpeg compressed bgr8";
  m.data = data.data();
  m.data_size = data.size();
  return m;
}

void expectHeader(const ros2::Header& a, const ros2::Header& b) {
  EXPECT_EQ(a.stamp.sec, b.stamp.sec);
  EXPECT_EQ(a.stamp.nanosec, b.stamp.nanosec);
  EXPECT_EQ(a.frame_id, b.frame_id);
}

// The decoded data must point into the message bytes, not at a copy.
void expectDataInside(const std::uint8_t* data, std::size_t size, const std::vector<std::uint8_t>& bytes,
                      const std::vector<std::uint8_t>& expected) {
  ASSERT_EQ(size, expected.size());
  if (size == 0) return;
  EXPECT_GE(data, bytes.data());
  EXPECT_LE(data + size, bytes.data() + bytes.size());
  EXPECT_EQ(std::memcmp(data, expected.data(), size), 0);
}

// Every strict prefix of a message must be refused with vsgrasp::Error.
template <typename Decode>
void expectEveryTruncationRefused(const std::vector<std::uint8_t>& bytes, Decode decode) {
  for (std::size_t n = 0; n < bytes.size(); ++n) {
    const std::vector<std::uint8_t> cut(bytes.begin(), bytes.begin() + std::ptrdiff_t(n));
    EXPECT_THROW(decode(cut.data(), n, "cut"), Error) << "a message cut to " << n << " of " << bytes.size();
  }
}

void putU32(std::vector<std::uint8_t>& b, std::size_t at, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) b[at + i] = std::uint8_t(v >> (8 * i));
}

std::vector<std::uint8_t> readFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<std::uint8_t>(std::istreambuf_iterator<char>(in), {});
}

void writeFile(const std::string& path, const std::vector<std::uint8_t>& bytes) {
  std::ofstream(path, std::ios::binary)
      .write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
}

void sqlExec(const std::string& path, const std::string& sql) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  char* err = nullptr;
  EXPECT_EQ(sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &err), SQLITE_OK) << (err ? err : "");
  sqlite3_free(err);
  sqlite3_close(db);
}

// The rows of a query, each row's columns joined by '|'.
std::vector<std::string> sqlRows(const std::string& path, const std::string& sql) {
  sqlite3* db = nullptr;
  std::vector<std::string> rows;
  if (sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr) == SQLITE_OK) {
    sqlite3_stmt* s = nullptr;
    if (sqlite3_prepare_v2(db, sql.c_str(), -1, &s, nullptr) == SQLITE_OK) {
      while (sqlite3_step(s) == SQLITE_ROW) {
        std::string row;
        for (int i = 0; i < sqlite3_column_count(s); ++i) {
          const unsigned char* t = sqlite3_column_text(s, i);
          row += (i ? "|" : "") + std::string(t ? reinterpret_cast<const char*>(t) : "NULL");
        }
        rows.push_back(row);
      }
    }
    sqlite3_finalize(s);
  }
  sqlite3_close(db);
  return rows;
}

// Opens, lists and reads every message: what a reader of a whole bag does.
std::size_t readEverything(bag2::SqliteBag& bag) {
  std::size_t n = 0;
  for (const bag2::SqliteMessageRef& m : bag.messages()) {
    (void)bag.read(m.id);
    ++n;
  }
  return n;
}

}  // namespace rosbag2_storage_test

using namespace rosbag2_storage_test;

// ---------------------------------------------------------------- CDR

TEST(Cdr, PointCloud2RoundTrip) {
  const std::vector<std::uint8_t> data = pattern(13);  // odd: is_dense follows unaligned
  for (const char* frame : {"", "a", "ab", "abc", "abcd"}) {
    const ros2::PointCloud2 in = cloud(data, frame);
    std::vector<std::uint8_t> bytes;
    ros2::encode(in, bytes);
    const ros2::PointCloud2 out = ros2::decodePointCloud2(bytes.data(), bytes.size(), "test");
    expectHeader(out.header, in.header);
    EXPECT_EQ(out.height, 3u);
    EXPECT_EQ(out.width, 7u);
    ASSERT_EQ(out.fields.size(), 3u);
    for (std::size_t i = 0; i < 3; ++i) {
      EXPECT_EQ(out.fields[i].name, in.fields[i].name);
      EXPECT_EQ(out.fields[i].offset, in.fields[i].offset);
      EXPECT_EQ(out.fields[i].datatype, in.fields[i].datatype);
      EXPECT_EQ(out.fields[i].count, in.fields[i].count);
    }
    EXPECT_FALSE(out.is_bigendian);
    EXPECT_EQ(out.point_step, 16u);
    EXPECT_EQ(out.row_step, 112u);
    expectDataInside(out.data, out.data_size, bytes, data);
    EXPECT_TRUE(out.is_dense);
  }
}

TEST(Cdr, EmptyArraysRoundTrip) {
  ros2::PointCloud2 pc;  // no fields, no data
  std::vector<std::uint8_t> bytes;
  ros2::encode(pc, bytes);
  const ros2::PointCloud2 pc_out = ros2::decodePointCloud2(bytes.data(), bytes.size(), "test");
  EXPECT_TRUE(pc_out.fields.empty());
  EXPECT_EQ(pc_out.data_size, 0u);

  const std::vector<std::uint8_t> none;
  ros2::encode(image(none), bytes);
  EXPECT_EQ(ros2::decodeImage(bytes.data(), bytes.size(), "test").data_size, 0u);
  ros2::encode(cameraInfo(0), bytes);
  const ros2::CameraInfo ci = ros2::decodeCameraInfo(bytes.data(), bytes.size(), "test");
  EXPECT_TRUE(ci.d.empty());
  EXPECT_EQ(ci.k[8], 12.0);
  EXPECT_EQ(ci.p[11], -24.75);
  ros2::encode(compressed(none), bytes);
  EXPECT_EQ(ros2::decodeCompressedImage(bytes.data(), bytes.size(), "test").data_size, 0u);
}

TEST(Cdr, ImageRoundTrip) {
  const std::vector<std::uint8_t> data = pattern(18);
  std::vector<std::uint8_t> bytes;
  ros2::encode(image(data), bytes);
  const ros2::Image out = ros2::decodeImage(bytes.data(), bytes.size(), "test");
  expectHeader(out.header, header("color_optical"));
  EXPECT_EQ(out.height, 2u);
  EXPECT_EQ(out.width, 3u);
  EXPECT_EQ(out.encoding, "rgb8");
  EXPECT_EQ(out.is_bigendian, 1);
  EXPECT_EQ(out.step, 9u);
  expectDataInside(out.data, out.data_size, bytes, data);
  EXPECT_EQ(ros2::decodeHeader(bytes.data(), bytes.size(), "test").frame_id, "color_optical");
}

TEST(Cdr, CameraInfoRoundTrip) {
  // 5 and 8 coefficients (plumb_bob, rational_polynomial); "c" leaves k unaligned unless padded.
  for (std::size_t n : {1u, 5u, 8u}) {
    const ros2::CameraInfo in = cameraInfo(n);
    std::vector<std::uint8_t> bytes;
    ros2::encode(in, bytes);
    const ros2::CameraInfo out = ros2::decodeCameraInfo(bytes.data(), bytes.size(), "test");
    expectHeader(out.header, in.header);
    EXPECT_EQ(out.height, 480u);
    EXPECT_EQ(out.width, 640u);
    EXPECT_EQ(out.distortion_model, "plumb_bob");
    EXPECT_EQ(out.d, in.d);
    EXPECT_EQ(out.k, in.k);
    EXPECT_EQ(out.r, in.r);
    EXPECT_EQ(out.p, in.p);
    EXPECT_EQ(out.binning_x, 2u);
    EXPECT_EQ(out.binning_y, 3u);
    EXPECT_EQ(out.roi.x_offset, 1u);
    EXPECT_EQ(out.roi.y_offset, 2u);
    EXPECT_EQ(out.roi.height, 3u);
    EXPECT_EQ(out.roi.width, 4u);
    EXPECT_TRUE(out.roi.do_rectify);
  }
}

TEST(Cdr, CompressedImageRoundTrip) {
  const std::vector<std::uint8_t> data = pattern(1001);
  std::vector<std::uint8_t> bytes;
  ros2::encode(compressed(data), bytes);
  const ros2::CompressedImage out = ros2::decodeCompressedImage(bytes.data(), bytes.size(), "test");
  expectHeader(out.header, header("jpeg_frame"));
  EXPECT_EQ(out.format, "rgb8; jpeg compressed bgr8");
  expectDataInside(out.data, out.data_size, bytes, data);
}

// The exact bytes, alignment padding included, of a small message.
TEST(Cdr, CompressedImageBytes) {
  ros2::CompressedImage m;
  m.header.stamp = {1, 2};
  m.header.frame_id = "ab";
  m.format = "jpeg";
  const std::uint8_t data[] = {7, 8, 9};
  m.data = data;
  m.data_size = 3;
  std::vector<std::uint8_t> bytes;
  ros2::encode(m, bytes);
  const std::vector<std::uint8_t> expected = {0, 1, 0, 0,                                  // CDR little-endian
                                              1, 0, 0, 0, 2,   0,   0,   0,                // stamp
                                              3, 0, 0, 0, 'a', 'b', 0,   0,                // frame_id + 1 byte padding
                                              5, 0, 0, 0, 'j', 'p', 'e', 'g', 0, 0, 0, 0,  // format + 3 bytes padding
                                              3, 0, 0, 0, 7,   8,   9};                    // data
  EXPECT_EQ(bytes, expected);
}

TEST(Cdr, BigEndianImage) {
  // Hand-built CDR big-endian (encapsulation 00 00): frame "f", encoding "mono8", 2 x 1 pixels.
  const std::vector<std::uint8_t> bytes = {0, 0, 0, 0,                              // CDR big-endian
                                           0, 0, 0, 5, 0,   0,   0,   6,            // stamp 5 s 6 ns
                                           0, 0, 0, 2, 'f', 0,   0,   0,            // frame_id "f" + padding
                                           0, 0, 0, 1, 0,   0,   0,   2,            // height 1, width 2
                                           0, 0, 0, 6, 'm', 'o', 'n', 'o', '8', 0,  // encoding
                                           1,                                       // is_bigendian
                                           0,                                       // padding
                                           0, 0, 0, 2,                              // step
                                           0, 0, 0, 2, 200, 201};                   // data
  const ros2::Image m = ros2::decodeImage(bytes.data(), bytes.size(), "be");
  EXPECT_EQ(m.header.stamp.sec, 5);
  EXPECT_EQ(m.header.stamp.nanosec, 6u);
  EXPECT_EQ(m.header.frame_id, "f");
  EXPECT_EQ(m.height, 1u);
  EXPECT_EQ(m.width, 2u);
  EXPECT_EQ(m.encoding, "mono8");
  EXPECT_EQ(m.is_bigendian, 1);
  EXPECT_EQ(m.step, 2u);
  ASSERT_EQ(m.data_size, 2u);
  EXPECT_EQ(m.data[1], 201);
}

TEST(Cdr, EveryTruncationRefused) {
  const std::vector<std::uint8_t> data = pattern(5);
  std::vector<std::uint8_t> bytes;
  ros2::encode(cloud(data), bytes);
  expectEveryTruncationRefused(bytes, ros2::decodePointCloud2);
  ros2::encode(image(data), bytes);
  expectEveryTruncationRefused(bytes, ros2::decodeImage);
  ros2::encode(cameraInfo(5), bytes);
  expectEveryTruncationRefused(bytes, ros2::decodeCameraInfo);
  ros2::encode(compressed(data), bytes);
  expectEveryTruncationRefused(bytes, ros2::decodeCompressedImage);
}

TEST(Cdr, ErrorNamesWhatTypeAndField) {
  const std::vector<std::uint8_t> data = pattern(6);
  std::vector<std::uint8_t> bytes;
  ros2::encode(image(data), bytes);
  // Cut inside "rgb8": after the header (4 + 8 + 4 + 14 + 2 pad), height, width and the length.
  const std::size_t cut = 4 + 8 + 4 + 14 + 2 + 8 + 4 + 2;
  EXPECT_ERROR_MENTIONS(
      ros2::decodeImage(bytes.data(), cut, "a.db3 /cam t=5"),
      "a.db3 /cam t=5: sensor_msgs/msg/Image message of " + std::to_string(cut) + " bytes: it ends inside encoding (");
  ros2::encode(cloud(data), bytes);
  // Too short for 3 fields at all; then cut inside the second one's count.
  EXPECT_ERROR_MENTIONS(ros2::decodePointCloud2(bytes.data(), 50, "w"), "sensor_msgs/msg/PointCloud2",
                        "inside fields (3 elements");
  EXPECT_ERROR_MENTIONS(ros2::decodePointCloud2(bytes.data(), 71, "w"), "inside fields[1].count (");
}

// A sequence claiming 2^32 - 1 elements is refused before anything is allocated.
TEST(Cdr, HugeLengthsRefused) {
  ros2::PointCloud2 pc;
  std::vector<std::uint8_t> bytes;
  ros2::encode(pc, bytes);  // header "" then height, width, fields count at offset 4 + 16 + 8
  std::vector<std::uint8_t> b = bytes;
  putU32(b, 4 + 16 + 8, 0xFFFFFFFFu);
  EXPECT_ERROR_MENTIONS(ros2::decodePointCloud2(b.data(), b.size(), "huge"), "fields", "4294967295");
  b = bytes;
  putU32(b, 4 + 8, 0xFFFFFFFFu);  // frame_id's length
  EXPECT_ERROR_MENTIONS(ros2::decodePointCloud2(b.data(), b.size(), "huge"), "header.frame_id");
  b = bytes;
  putU32(b, b.size() - 5, 0xFFFFFFFFu);  // data's length, before is_dense
  EXPECT_ERROR_MENTIONS(ros2::decodePointCloud2(b.data(), b.size(), "huge"), "inside data");

  ros2::CameraInfo ci;
  ros2::encode(ci, bytes);  // d's count after header (16), height, width, distortion_model "" (5 + 3 pad)
  putU32(bytes, 4 + 16 + 8 + 8, 0xFFFFFFFFu);
  EXPECT_ERROR_MENTIONS(ros2::decodeCameraInfo(bytes.data(), bytes.size(), "huge"), "inside d (");
}

TEST(Cdr, OtherEncapsulationsRefused) {
  std::vector<std::uint8_t> bytes;
  ros2::encode(compressed({}), bytes);
  bytes[1] = 3;  // PL_CDR little-endian
  EXPECT_ERROR_MENTIONS(ros2::decodeCompressedImage(bytes.data(), bytes.size(), "x"), "encapsulation", "not supported");
  EXPECT_ERROR_MENTIONS(ros2::decodeHeader(bytes.data(), 2, "x"), "encapsulation header");
}

// A 4.9 MB cloud encoded again into the same vector: no reallocation, one copy of the data.
TEST(Cdr, EncodeReusesCapacity) {
  const std::vector<std::uint8_t> data = pattern(640 * 480 * 16);
  std::vector<std::uint8_t> out;
  ros2::encode(cloud(data), out);
  const std::uint8_t* first = out.data();
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < 20; ++i) ros2::encode(cloud(data), out);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(out.data(), first);
  EXPECT_LT(s, 2.0) << "20 encodings of a 4.9 MB cloud";
  const ros2::PointCloud2 back = ros2::decodePointCloud2(out.data(), out.size(), "big");
  expectDataInside(back.data, back.data_size, out, data);
}

// ---------------------------------------------------------------- message definitions

namespace rosbag2_storage_test {

const char* const kDecoded[] = {ros2::kPointCloud2, ros2::kImage, ros2::kCameraInfo, ros2::kCompressedImage};

// `text` with the first occurrence of `from` replaced by `to` (which must exist).
std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const std::size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

}  // namespace rosbag2_storage_test

TEST(MessageDefinition, OwnDefinitionsPass) {
  for (const char* type : kDecoded) {
    EXPECT_TRUE(ros2::isDecodedType(type));
    EXPECT_TRUE(ros2::checkDefinition(type, "ros2msg", ros2::messageDefinition(type), "own")) << type;
  }
  EXPECT_FALSE(ros2::isDecodedType("std_msgs/msg/Header"));
  EXPECT_FALSE(ros2::isDecodedType("sensor_msgs/msg/Imu"));
  EXPECT_THROW(ros2::messageDefinition("std_msgs/msg/String"), Error);
}

// rosbag2's layout: the type's text, then its dependencies depth first in sorted order.
TEST(MessageDefinition, Rosbag2Layout) {
  const std::string sep = "\n" + std::string(80, '=') + "\n";
  const std::string pc = ros2::messageDefinition(ros2::kPointCloud2);
  const std::size_t field = pc.find(sep + "MSG: sensor_msgs/PointField\n");
  const std::size_t hdr = pc.find(sep + "MSG: std_msgs/Header\n");
  const std::size_t time = pc.find(sep + "MSG: builtin_interfaces/Time\n");
  EXPECT_NE(field, std::string::npos);
  EXPECT_LT(field, hdr);
  EXPECT_LT(hdr, time);
  EXPECT_NE(time, std::string::npos);
  EXPECT_EQ(pc.find("bool is_dense"), pc.rfind("bool is_dense"));
  const std::string ci = ros2::messageDefinition(ros2::kCameraInfo);
  EXPECT_LT(ci.find("MSG: sensor_msgs/RegionOfInterest"), ci.find("MSG: std_msgs/Header"));
  EXPECT_NE(ci.find("float64[12] p"), std::string::npos);
}

TEST(MessageDefinition, EmptyIsNotChecked) {
  EXPECT_FALSE(ros2::checkDefinition(ros2::kImage, "ros2msg", "", "w"));
  EXPECT_FALSE(ros2::checkDefinition(ros2::kImage, "", "", "w"));
  EXPECT_FALSE(ros2::checkDefinition("test_msgs/msg/Strings", "unknown", "", "w"));
}

TEST(MessageDefinition, OtherEncodingsRefused) {
  EXPECT_ERROR_MENTIONS(ros2::checkDefinition(ros2::kImage, "ros2idl", "module sensor_msgs {};", "bag.mcap"),
                        "bag.mcap", ros2::kImage, "ros2idl", "not supported");
}

// Spellings rosbag2 and hand-written files use for the same layout.
TEST(MessageDefinition, EquivalentSpellingsAccepted) {
  const std::string own = ros2::messageDefinition(ros2::kPointCloud2);
  std::string d = replaced(own, "std_msgs/Header header", "std_msgs/msg/Header header");
  d = replaced(d, "PointField[] fields", "sensor_msgs/msg/PointField[] fields  # qualified");
  d = replaced(d, "MSG: std_msgs/Header", "MSG: std_msgs/msg/Header");
  d = replaced(d, "string frame_id", "string<=64 frame_id \"default # not a comment\"");
  d = replaced(d, "uint8[] data", "uint8[<=100000000] data");
  d = replaced(d, "bool is_dense", "int32 SOME_CONSTANT = 5\n\nbool is_dense true  # a default value");
  EXPECT_TRUE(ros2::checkDefinition(ros2::kPointCloud2, "ros2msg", d, "variants"));
  // Unqualified Header (as ROS 1 wrote it), no comments, CRLF line ends.
  const std::string image =
      "Header header\r\nuint32 height\r\nuint32 width\r\nstring encoding\r\nuint8 is_bigendian\r\nuint32 step\r\n"
      "uint8[] data\r\n" +
      std::string(80, '=') + "\r\nMSG: std_msgs/Header\r\nbuiltin_interfaces/Time stamp\r\nstring frame_id\r\n" +
      std::string(80, '=') + "\r\nMSG: builtin_interfaces/Time\r\nint32 sec\r\nuint32 nanosec\r\n";
  EXPECT_TRUE(ros2::checkDefinition("sensor_msgs/Image", "ros2msg", image, "minimal"));
}

TEST(MessageDefinition, MutationsRefusedNamingTheField) {
  const std::string pc = ros2::messageDefinition(ros2::kPointCloud2);
  const std::string ci = ros2::messageDefinition(ros2::kCameraInfo);
  const std::string img = ros2::messageDefinition(ros2::kImage);
  const std::string pcs = ros2::kPointCloud2;
  EXPECT_ERROR_MENTIONS(ros2::checkDefinition(pcs, "ros2msg", replaced(pc, "point_step", "pointstep"), "w.db3"),
                        "w.db3", pcs, "point_step");
  EXPECT_ERROR_MENTIONS(
      ros2::checkDefinition(ros2::kCameraInfo, "ros2msg", replaced(ci, "float64[] d", "float32[] d"), "w"), "field d ",
      "float32[] d", "float64[] d");
  EXPECT_ERROR_MENTIONS(
      ros2::checkDefinition(pcs, "ros2msg", replaced(pc, "bool is_dense", "bool is_dense\nuint32 extra"), "w"),
      "extra field `uint32 extra`");
  EXPECT_ERROR_MENTIONS(ros2::checkDefinition(pcs, "ros2msg", replaced(pc, "bool is_dense", ""), "w"), "is_dense",
                        "missing");
  EXPECT_ERROR_MENTIONS(
      ros2::checkDefinition(ros2::kImage, "ros2msg", replaced(img, "uint8[] data", "uint8[64] data"), "w"),
      "field data ", "uint8[64] data");
  // In a nested type: the path names the field through its parents.
  EXPECT_ERROR_MENTIONS(ros2::checkDefinition(pcs, "ros2msg", replaced(pc, "uint32 offset", "uint32 offs"), "w"),
                        "fields.offset", "sensor_msgs/PointField");
  EXPECT_ERROR_MENTIONS(ros2::checkDefinition(pcs, "ros2msg", replaced(pc, "int32 sec", "int64 sec"), "w"),
                        "header.stamp.sec");
  EXPECT_ERROR_MENTIONS(ros2::checkDefinition(pcs, "ros2msg", pc.substr(0, pc.find("\n=====")), "w"),
                        "no section \"MSG: std_msgs/Header\"");
  EXPECT_ERROR_MENTIONS(ros2::checkDefinition(ros2::kImage, "ros2msg", pc, "w"), "field encoding ");
}

TEST(MessageDefinition, MalformedRefusedNamingTheLine) {
  EXPECT_ERROR_MENTIONS(ros2::checkDefinition(ros2::kImage, "ros2msg", "# c\nuint32\n", "w"), "line 2", "no name");
  EXPECT_ERROR_MENTIONS(ros2::checkDefinition(ros2::kImage, "ros2msg", "uint8[x] data\n", "w"), "line 1", "array");
  EXPECT_ERROR_MENTIONS(
      ros2::checkDefinition(ros2::kImage, "ros2msg", "uint8 a\n" + std::string(80, '=') + "\nstring b\n", "w"),
      "line 3", "MSG:");
}

// A type we do not decode: its definition is parsed, then refused as not decoded.
TEST(MessageDefinition, NotDecodedTypeNamed) {
  EXPECT_ERROR_MENTIONS(ros2::checkDefinition("std_msgs/msg/String", "ros2msg", "string data\n", "t.db3"), "t.db3",
                        "std_msgs/msg/String", "not a type vsgrasp decodes");
}

// ---------------------------------------------------------------- real rosbag2 recordings

namespace rosbag2_storage_test {

struct FolderReport {
  std::string folder, storage;
  std::vector<std::string> lines;  // what was found, printed at the end
};

// Every stored definition parses; not being one of ours is the only complaint.
void checkStoredDefinitions(const bag2::SqliteBag& bag, FolderReport& report) {
  for (const auto& [id, t] : bag.topics()) {
    if (t.definition.empty()) continue;
    report.lines.push_back("  definition of " + t.type + " (" + t.definition_encoding + ", " +
                           std::to_string(t.definition.size()) + " bytes)");
    try {
      ros2::checkDefinition(t.type, t.definition_encoding, t.definition, bag.name());
      ADD_FAILURE() << bag.name() << ": " << t.type << " is not a decoded type, yet its definition passed";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("not a type vsgrasp decodes"), std::string::npos) << e.what();
    }
  }
}

// Opens each .db3 of a sqlite3 bag folder and checks it against metadata.yaml.
void checkSqliteFolder(const fs::path& folder, const bag2::BagMetadata& meta, FolderReport& report) {
  std::map<std::string, std::pair<std::string, std::uint64_t>> found;  // name -> type, count
  std::uint64_t total = 0;
  for (const std::string& rel : meta.relative_file_paths) {
    bag2::SqliteBag bag((folder / rel).string());
    std::map<std::int64_t, std::uint64_t> per_topic;
    for (const bag2::SqliteMessageRef& m : bag.messages()) {
      const std::vector<std::uint8_t>& bytes = bag.read(m.id);
      EXPECT_GE(bytes.size(), 4u) << rel << " message " << m.id;
      EXPECT_LE(bag.readPrefix(m.id, 4).size(), 4u);
      ++per_topic[m.topic_id];
      ++total;
    }
    for (const auto& [id, t] : bag.topics()) {
      auto& [type, count] = found[t.name];
      EXPECT_TRUE(type.empty() || type == t.type) << rel << ": " << t.name;
      type = t.type;
      count += per_topic[id];
    }
    report.lines.push_back("  " + rel + ": schema version " + std::to_string(bag.schemaVersion()) + ", ros_distro '" +
                           bag.rosDistro() + "', " + std::to_string(bag.topics().size()) + " topics");
    checkStoredDefinitions(bag, report);
  }
  EXPECT_EQ(total, meta.message_count) << folder;
  EXPECT_EQ(found.size(), meta.topics.size()) << folder;
  for (const bag2::BagTopic& t : meta.topics) {
    EXPECT_EQ(found[t.name].first, t.type) << folder << ": " << t.name;
    EXPECT_EQ(found[t.name].second, t.message_count) << folder << ": " << t.name;
  }
}

}  // namespace rosbag2_storage_test

TEST(SqliteBag, Rosbag2TestRecordings) {
  VSGRASP_REQUIRE_SHARED(root, "rosbag2");
  std::vector<FolderReport> reports;
  std::set<std::string> non_cdr;
  for (auto it = fs::recursive_directory_iterator(root); it != fs::recursive_directory_iterator(); ++it) {
    if (!it->is_directory()) continue;
    // reindex_test_bags holds split files without metadata.yaml on purpose (for `ros2 bag reindex`).
    if (it->path().filename() == "reindex_test_bags") {
      it.disable_recursion_pending();
      continue;
    }
    if (!fs::exists(it->path() / "metadata.yaml")) continue;
    SCOPED_TRACE(it->path().string());
    const bag2::BagMetadata meta = bag2::readBagMetadata(it->path().string());
    EXPECT_FALSE(meta.topics.empty());
    FolderReport report{fs::relative(it->path(), root).string(), meta.storage_identifier, {}};
    report.lines.push_back("  metadata version " + std::to_string(meta.version) + ", " +
                           std::to_string(meta.message_count) + " messages");
    for (const bag2::BagTopic& t : meta.topics) {
      report.lines.push_back("  " + t.name + " " + t.type + " [" + t.serialization_format + "] " +
                             std::to_string(t.message_count));
      if (t.serialization_format != "cdr") non_cdr.insert(report.folder);
    }
    if (meta.storage_identifier == "sqlite3") checkSqliteFolder(it->path(), meta, report);
    reports.push_back(report);
  }
  for (const FolderReport& r : reports) {
    std::cout << r.folder << " (" << r.storage << ")\n";
    for (const std::string& l : r.lines) std::cout << l << "\n";
  }
  EXPECT_GE(reports.size(), 10u);
  // wrong_rmw_test declares a serialization format no reader knows: reported, read without a crash.
  EXPECT_TRUE(non_cdr.count("rosbag2_tests/resources/sqlite3/wrong_rmw_test")) << "non-cdr folders: " << non_cdr.size();
  for (const std::string& f : non_cdr) std::cout << "not cdr: " << f << "\n";
}

// Our writer's tables are rosbag2 Jazzy's, to the letter (sqlite_master's text).
TEST(SqliteBag, WriterSchemaIsRosbag2s) {
  VSGRASP_REQUIRE_SHARED(real, "rosbag2/rosbag2_tests/resources/sqlite3/cdr_test/cdr_test_0.db3");
  TempDir dir;
  bag2::SqliteBagWriter w(dir / "ours.db3");
  w.close();
  const std::string q = "SELECT type, name, tbl_name, sql FROM sqlite_master ORDER BY name";
  EXPECT_EQ(sqlRows(dir / "ours.db3", q), sqlRows(real, q));
  EXPECT_EQ(bag2::SqliteBag(dir / "ours.db3").schemaVersion(), 4);
}

// ---------------------------------------------------------------- writer and reader

namespace rosbag2_storage_test {

struct Written {
  bag2::TopicInfo topic;
  std::int64_t timestamp;
  std::vector<std::uint8_t> bytes;
};

std::vector<Written> sampleMessages() {
  bag2::TopicInfo points{"/camera/points", ros2::kPointCloud2, "cdr", "", "", ""};
  points.definition = ros2::messageDefinition(ros2::kPointCloud2);
  points.definition_encoding = "ros2msg";
  points.offered_qos_profiles = "- history: 3\n  depth: 0\n";
  bag2::TopicInfo images{"/camera/image", ros2::kImage, "cdr", "", ros2::messageDefinition(ros2::kImage), "ros2msg"};
  bag2::TopicInfo other{"/chatter", "std_msgs/msg/String", "cdr", "", "string data\n", "ros2msg"};
  std::vector<Written> out;
  std::vector<std::uint8_t> bytes;
  const std::vector<std::uint8_t> big = pattern(640 * 480 * 16, 3);  // 4.9 MB
  ros2::encode(cloud(big), bytes);
  out.push_back({points, 3000, bytes});
  const std::vector<std::uint8_t> small = pattern(18, 4);
  ros2::encode(image(small), bytes);
  out.push_back({images, 1000, bytes});
  out.push_back({images, 3000, bytes});  // same time: by id
  out.push_back({other, 2000, {0, 1, 0, 0, 3, 0, 0, 0, 'h', 'i', 0}});
  out.push_back({other, 500, {}});  // an empty message
  return out;
}

// Writes `messages` (topics in order of appearance) to `path`.
void writeBag(const std::string& path, const std::vector<Written>& messages) {
  bag2::SqliteBagWriter w(path);
  for (const Written& m : messages) {
    const std::int64_t id = w.addTopic(m.topic);
    w.write(id, m.timestamp, m.bytes.data(), m.bytes.size());
  }
  bag2::BagMetadata meta;
  meta.storage_identifier = "sqlite3";
  meta.relative_file_paths = {fs::path(path).filename().string()};
  w.close(bag2::bagMetadataYaml(meta));
}

void expectSameBag(bag2::SqliteBag& bag, const std::vector<Written>& written) {
  EXPECT_EQ(bag.schemaVersion(), 4);
  EXPECT_EQ(bag.rosDistro(), "jazzy");
  ASSERT_EQ(bag.topics().size(), 3u);
  const std::vector<bag2::SqliteMessageRef> refs = bag.messages();
  ASSERT_EQ(refs.size(), written.size());
  // Expected order: by timestamp, then by id (the order written).
  const std::vector<std::size_t> order = {4, 1, 3, 0, 2};
  for (std::size_t i = 0; i < refs.size(); ++i) {
    const Written& w = written[order[i]];
    const bag2::TopicInfo& t = bag.topics().at(refs[i].topic_id);
    EXPECT_EQ(refs[i].timestamp, w.timestamp);
    EXPECT_EQ(t.name, w.topic.name);
    EXPECT_EQ(t.type, w.topic.type);
    EXPECT_EQ(t.serialization_format, "cdr");
    EXPECT_EQ(t.offered_qos_profiles, w.topic.offered_qos_profiles);
    EXPECT_EQ(t.definition, w.topic.definition);
    EXPECT_EQ(t.definition_encoding, "ros2msg");
    EXPECT_TRUE(bag.read(refs[i].id) == w.bytes) << "message " << i;
    const std::vector<std::uint8_t>& prefix = bag.readPrefix(refs[i].id, 16);
    EXPECT_EQ(prefix.size(), std::min<std::size_t>(16, w.bytes.size()));
    EXPECT_TRUE(std::equal(prefix.begin(), prefix.end(), w.bytes.begin()));
  }
}

}  // namespace rosbag2_storage_test

TEST(SqliteBag, WriterRoundTrip) {
  TempDir dir;
  const std::vector<Written> written = sampleMessages();
  const std::string path = dir / "out.db3";
  writeBag(path, written);
  EXPECT_FALSE(fs::exists(dir / ".tmp-out.db3"));
  bag2::SqliteBag bag(path);
  expectSameBag(bag, written);
  for (const auto& [id, t] : bag.topics())
    if (ros2::isDecodedType(t.type)) {
      EXPECT_TRUE(ros2::checkDefinition(t.type, t.definition_encoding, t.definition, path));
    }
  // The metadata row holds metadata.yaml's content without its top key, as rosbag2 stores it.
  const std::vector<std::string> meta = sqlRows(path, "SELECT metadata_version, metadata FROM metadata");
  ASSERT_EQ(meta.size(), 1u);
  EXPECT_EQ(meta[0].rfind("9|version: 9\nstorage_identifier: sqlite3", 0), 0u) << meta[0];
  EXPECT_EQ(sqlRows(path, "SELECT topic_type, encoding FROM message_definitions ORDER BY id").size(), 3u);
}

TEST(SqliteBag, FromBytes) {
  TempDir dir;
  const std::vector<Written> written = sampleMessages();
  writeBag(dir / "b.db3", written);
  bag2::SqliteBag bag(readFile(dir / "b.db3"), "in-memory.db3");
  EXPECT_EQ(bag.name(), "in-memory.db3");
  expectSameBag(bag, written);
}

TEST(SqliteBag, WriterWithoutCloseLeavesNothing) {
  TempDir dir;
  {
    bag2::SqliteBagWriter w(dir / "x.db3");
    const std::int64_t id = w.addTopic({"/t", "std_msgs/msg/String", "cdr", "", "", ""});
    EXPECT_TRUE(fs::exists(dir / ".tmp-x.db3"));
    w.write(id, 1, nullptr, 0);
    EXPECT_ERROR_MENTIONS(w.write(id + 7, 1, nullptr, 0), "x.db3", "never added");
  }
  EXPECT_TRUE(fs::is_empty(dir.path()));
  EXPECT_ERROR_MENTIONS(bag2::SqliteBagWriter(dir / "no/such/folder/x.db3"), "does not exist");
}

TEST(SqliteBag, GarbageAndTruncatedFilesRefused) {
  TempDir dir;
  writeFile(dir / "garbage.db3", pattern(10000));
  EXPECT_ERROR_MENTIONS(bag2::SqliteBag(dir / "garbage.db3"), "garbage.db3", "not a SQLite database");
  EXPECT_ERROR_MENTIONS(bag2::SqliteBag(pattern(10000), "g.db3"), "g.db3", "not a SQLite database");
  EXPECT_ERROR_MENTIONS(bag2::SqliteBag(std::vector<std::uint8_t>{}, "e.db3"), "e.db3");
  EXPECT_ERROR_MENTIONS(bag2::SqliteBag(dir / "missing.db3"), "missing.db3", "no such file");

  writeBag(dir / "whole.db3", sampleMessages());
  const std::vector<std::uint8_t> whole = readFile(dir / "whole.db3");
  // Cut anywhere, the file is refused (at open, listing or reading), always naming it.
  for (std::size_t keep :
       {std::size_t(100), std::size_t(4096), std::size_t(4096 * 5 + 17), whole.size() / 2, whole.size() - 4096}) {
    const std::vector<std::uint8_t> cut(whole.begin(), whole.begin() + std::ptrdiff_t(keep));
    writeFile(dir / "cut.db3", cut);
    EXPECT_ERROR_MENTIONS(
        {
          bag2::SqliteBag bag(dir / "cut.db3");
          readEverything(bag);
        },
        "cut.db3");
    EXPECT_ERROR_MENTIONS(
        {
          bag2::SqliteBag bag(cut, "cut-bytes.db3");
          readEverything(bag);
        },
        "cut-bytes.db3");
  }
}

TEST(SqliteBag, BrokenTablesRefused) {
  TempDir dir;
  writeBag(dir / "a.db3", sampleMessages());
  fs::copy_file(dir / "a.db3", dir / "dropped.db3");
  sqlExec(dir / "dropped.db3", "DROP TABLE messages");
  EXPECT_ERROR_MENTIONS(bag2::SqliteBag(dir / "dropped.db3"), "dropped.db3", "no table messages");
  fs::copy_file(dir / "a.db3", dir / "orphan.db3");
  sqlExec(dir / "orphan.db3", "UPDATE messages SET topic_id = 99 WHERE id = 2");
  bag2::SqliteBag orphan(dir / "orphan.db3");
  EXPECT_ERROR_MENTIONS(orphan.messages(), "orphan.db3", "message 2 has topic_id 99");
  EXPECT_ERROR_MENTIONS(orphan.read(12345), "orphan.db3", "message 12345");
  fs::copy_file(dir / "a.db3", dir / "nocol.db3");
  sqlExec(dir / "nocol.db3", "ALTER TABLE topics DROP COLUMN serialization_format");
  EXPECT_ERROR_MENTIONS(bag2::SqliteBag(dir / "nocol.db3"), "nocol.db3", "topics has no column serialization_format");
}

// A schema version 1 file (no schema table, no QoS column), with NULLs where rosbag2 never writes them.
TEST(SqliteBag, OldSchemaAndNulls) {
  TempDir dir;
  const std::string path = dir / "v1.db3";
  sqlExec(path,
          "CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT, type TEXT, serialization_format TEXT);"
          "CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER, timestamp INTEGER, data BLOB);"
          "INSERT INTO topics VALUES (1, '/a', 'std_msgs/msg/String', NULL);"
          "INSERT INTO messages VALUES (1, 1, 10, x'00010000');"
          "INSERT INTO messages VALUES (2, 1, 20, NULL);");
  bag2::SqliteBag bag(path);
  EXPECT_EQ(bag.schemaVersion(), 1);
  EXPECT_EQ(bag.topics().at(1).serialization_format, "");
  EXPECT_TRUE(bag.topics().at(1).definition.empty());
  ASSERT_EQ(bag.messages().size(), 2u);
  EXPECT_EQ(bag.read(1).size(), 4u);
  EXPECT_ERROR_MENTIONS(bag.read(2), "v1.db3", "message 2");
  sqlExec(path, "INSERT INTO messages VALUES (3, 1, NULL, x'00');");
  // Opened anew: a reader takes its file as immutable (no -shm / -wal beside a recording).
  EXPECT_ERROR_MENTIONS(bag2::SqliteBag(path).messages(), "v1.db3", "message 3: timestamp is NULL");
  // messages.id not the rowid: read through a statement instead of the blob API.
  sqlExec(dir / "norowid.db3",
          "CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT, type TEXT, serialization_format TEXT, "
          "offered_qos_profiles TEXT);"
          "CREATE TABLE messages(id INT PRIMARY KEY, topic_id INTEGER, timestamp INTEGER, data BLOB);"
          "INSERT INTO topics VALUES (1, '/a', 't/msg/T', 'cdr', '');"
          "INSERT INTO messages VALUES (7, 1, 10, x'0001000041');");
  bag2::SqliteBag norowid(dir / "norowid.db3");
  EXPECT_EQ(norowid.schemaVersion(), 2);
  EXPECT_EQ(norowid.read(7).size(), 5u);
  EXPECT_EQ(norowid.readPrefix(7, 2).size(), 2u);
}

// Large clouds must read far faster than a camera records them.
TEST(SqliteBag, ReadsLargeMessagesFast) {
  TempDir dir;
  const std::string path = dir / "big.db3";
  const int n = 40;
  std::vector<std::uint8_t> bytes;
  const std::vector<std::uint8_t> data = pattern(640 * 480 * 16);
  {
    bag2::SqliteBagWriter w(path);
    const std::int64_t id = w.addTopic({"/points", ros2::kPointCloud2, "cdr", "", "", ""});
    for (int i = 0; i < n; ++i) {
      ros2::encode(cloud(data), bytes);
      w.write(id, i, bytes.data(), bytes.size());
    }
    w.close();
  }
  bag2::SqliteBag bag(path);
  const auto t0 = std::chrono::steady_clock::now();
  std::size_t total = 0;
  for (const bag2::SqliteMessageRef& m : bag.messages()) {
    const std::vector<std::uint8_t>& b = bag.read(m.id);
    total += ros2::decodePointCloud2(b.data(), b.size(), "big").data_size;
  }
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(total, std::size_t(n) * data.size());
  std::cout << n << " messages of " << bytes.size() << " bytes read in " << s << " s (" << n / s << " /s)\n";
  EXPECT_GT(n / s, 100.0);
}

// The fuzz seeds (tests/fuzz/corpus/db3): small bags of each decoded type from our
// writer. VSGRASP_WRITE_DB3_SEEDS=FOLDER writes them there.
TEST(SqliteBag, FuzzSeeds) {
  TempDir dir;
  const char* out = std::getenv("VSGRASP_WRITE_DB3_SEEDS");
  const std::string folder = out && *out ? std::string(out) : dir.path().string();
  std::vector<std::uint8_t> bytes;
  const std::vector<std::uint8_t> data = pattern(48);
  auto seed = [&](const std::string& name, const char* type, const std::string& topic) {
    const std::string path = folder + "/" + name;
    bag2::SqliteBagWriter w(path);
    const std::int64_t id = w.addTopic({topic, type, "cdr", "", ros2::messageDefinition(type), "ros2msg"});
    for (int i = 0; i < 2; ++i) w.write(id, 1000 + i, bytes.data(), bytes.size());
    w.close();
    sqlExec(path, "PRAGMA page_size = 512; VACUUM;");  // 7 pages of 512 bytes, not of 4 KiB
    EXPECT_LT(fs::file_size(path), 30000u) << path;
    bag2::SqliteBag bag(path);
    EXPECT_EQ(readEverything(bag), 2u);
  };
  ros2::encode(cloud(data), bytes);
  seed("pointcloud2.db3", ros2::kPointCloud2, "/points");
  ros2::encode(image(data), bytes);
  seed("image.db3", ros2::kImage, "/image");
  ros2::encode(cameraInfo(5), bytes);
  seed("camera_info.db3", ros2::kCameraInfo, "/camera_info");
  ros2::encode(compressed(data), bytes);
  seed("compressed_image.db3", ros2::kCompressedImage, "/image/compressed");
}

// ---------------------------------------------------------------- metadata.yaml

namespace rosbag2_storage_test {

bag2::BagMetadata sampleMetadata() {
  bag2::BagMetadata m;
  m.storage_identifier = "sqlite3";
  m.relative_file_paths = {"run_0.db3"};
  m.starting_time_ns = 1700000000123456789;
  m.duration_ns = 2500000000;
  m.message_count = 12;
  m.ros_distro = "jazzy";
  m.topics = {{"/camera/points", ros2::kPointCloud2, "cdr", "", 10},
              {"/camera/info", ros2::kCameraInfo, "cdr",
               "- history: 3\n  depth: 0\n  reliability: 1\n  durability: 2\n  deadline:\n    sec: 0\n    nsec: 0\n"
               "  lifespan:\n    sec: 0\n    nsec: 0\n  liveliness: 1\n  liveliness_lease_duration:\n    sec: 0\n"
               "    nsec: 0\n  avoid_ros_namespace_conventions: false",
               2}};
  return m;
}

std::string writeYaml(const TempDir& dir, const std::string& text) {
  const std::string path = dir / "metadata.yaml";
  std::ofstream(path) << text;
  return path;
}

}  // namespace rosbag2_storage_test

TEST(BagMetadata, RoundTrip) {
  TempDir dir;
  const bag2::BagMetadata in = sampleMetadata();
  const std::string yaml = bag2::bagMetadataYaml(in);
  writeYaml(dir, yaml);
  const bag2::BagMetadata out = bag2::readBagMetadata(dir.path().string());  // the folder works too
  EXPECT_EQ(out.version, 9);
  EXPECT_EQ(out.storage_identifier, "sqlite3");
  EXPECT_EQ(out.relative_file_paths, in.relative_file_paths);
  EXPECT_EQ(out.starting_time_ns, in.starting_time_ns);
  EXPECT_EQ(out.duration_ns, in.duration_ns);
  EXPECT_EQ(out.message_count, 12u);
  EXPECT_EQ(out.ros_distro, "jazzy");
  EXPECT_EQ(out.compression_format, "");
  ASSERT_EQ(out.topics.size(), 2u);
  EXPECT_EQ(out.topics[0].name, "/camera/points");
  EXPECT_EQ(out.topics[0].type, ros2::kPointCloud2);
  EXPECT_EQ(out.topics[0].message_count, 10u);
  EXPECT_EQ(out.topics[1].serialization_format, "cdr");
  // Version 9 holds QoS profiles as a sequence; read back as its YAML text.
  EXPECT_NE(out.topics[1].offered_qos_profiles.find("history: 3"), std::string::npos)
      << out.topics[1].offered_qos_profiles;
  // What rosbag2's decoder requires of a version 9 file.
  for (const char* key : {"files:", "custom_data: ~", "type_description_hash: \"\"", "offered_qos_profiles: []\n",
                          "nanoseconds_since_epoch: 1700000000123456789", "compression_mode: \"\""})
    EXPECT_NE(yaml.find(key), std::string::npos) << key << " in\n" << yaml;
}

TEST(BagMetadata, QosSequenceOfVersion9) {
  TempDir dir;
  const std::string path =
      writeYaml(dir,
                "rosbag2_bagfile_information:\n  version: 9\n  storage_identifier: mcap\n"
                "  relative_file_paths: [a.mcap]\n  unknown_key: {x: 1}\n"
                "  topics_with_message_count:\n    - topic_metadata:\n        name: /a\n"
                "        type: std_msgs/msg/String\n        serialization_format: cdr\n"
                "        offered_qos_profiles:\n          - history: keep_last\n            depth: 5\n"
                "      message_count: 3\n");
  const bag2::BagMetadata m = bag2::readBagMetadata(path);
  ASSERT_EQ(m.topics.size(), 1u);
  EXPECT_NE(m.topics[0].offered_qos_profiles.find("history: keep_last"), std::string::npos);
  EXPECT_EQ(m.topics[0].message_count, 3u);
}

TEST(BagMetadata, MissingAndWrongFieldsRefused) {
  TempDir dir;
  const std::string good = bag2::bagMetadataYaml(sampleMetadata());
  auto without = [&](const std::string& from, const std::string& to) {
    return writeYaml(dir, replaced(good, from, to));
  };
  EXPECT_ERROR_MENTIONS(bag2::readBagMetadata(without("storage_identifier: sqlite3", "")), "metadata.yaml",
                        "storage_identifier is missing");
  EXPECT_ERROR_MENTIONS(bag2::readBagMetadata(without("relative_file_paths:", "other_paths:")),
                        "relative_file_paths is missing");
  EXPECT_ERROR_MENTIONS(bag2::readBagMetadata(without("topics_with_message_count:", "topics:")),
                        "topics_with_message_count is missing");
  EXPECT_ERROR_MENTIONS(bag2::readBagMetadata(without("message_count: 12", "message_count: twelve")),
                        "rosbag2_bagfile_information.message_count is not an unsigned integer");
  EXPECT_ERROR_MENTIONS(bag2::readBagMetadata(without("message_count: 10", "message_count: [1]")),
                        "topics_with_message_count[0].message_count");
  EXPECT_ERROR_MENTIONS(bag2::readBagMetadata(without("name: /camera/info", "name: {a: 1}")),
                        "topics_with_message_count[1].topic_metadata.name is not a string");
  EXPECT_ERROR_MENTIONS(bag2::readBagMetadata(writeYaml(dir, "a: [b\n")), "metadata.yaml", "not YAML");
  EXPECT_ERROR_MENTIONS(bag2::readBagMetadata(writeYaml(dir, "other: 1\n")), "no rosbag2_bagfile_information");
  EXPECT_ERROR_MENTIONS(bag2::readBagMetadata(dir / "none.yaml"), "none.yaml", "cannot read");
}
