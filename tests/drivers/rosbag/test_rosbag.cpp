// ROS 1 bags as frame sources (drivers/rosbag): bags written here with
// rosbag::Bag, read back through openFrameSource; bad bags give errors that
// name the file and the topic.
#include <rosbag/bag.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/PointCloud2.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "../../test_util.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/clouds/frame_source.h"
#include "vsgrasp/clouds/synthetic_scene.h"
#include "vsgrasp/rosbag/bag_frame_source.h"

namespace fs = std::filesystem;
using vsgrasp::test::TempDir;

namespace vsgrasp {
namespace {

constexpr int kW = 32, kH = 24;
constexpr double kFx = 30.0, kFy = 31.0, kCx = 15.5, kCy = 11.5;

// Depth of pixel (u, v) in frame i, metres; the top-left pixel has none.
float depthAt(int u, int v, int i) {
  return u == 0 && v == 0 ? NAN : 0.5f + 0.01f * float(u) + 0.02f * float(v) + 0.1f * float(i);
}
cv::Vec3b bgrAt(int u, int v, int i) { return {std::uint8_t(u * 7), std::uint8_t(v * 9), std::uint8_t(100 + i)}; }

sensor_msgs::PointField field(const char* name, std::uint32_t offset, std::uint8_t type) {
  sensor_msgs::PointField f;
  f.name = name;
  f.offset = offset;
  f.datatype = type;
  f.count = 1;
  return f;
}

// PCL's PointXYZRGB layout as ROS drivers publish it: x y z at 0, 4, 8, rgb at 16, 32 bytes a point.
sensor_msgs::PointCloud2 cloudMsg(int i, int width = kW, int height = kH, const char* colour = "rgb") {
  sensor_msgs::PointCloud2 m;
  m.header.stamp = ros::Time(100.0 + i / 30.0);
  m.header.frame_id = "test_optical_frame";
  m.width = std::uint32_t(width);
  m.height = std::uint32_t(height);
  m.fields = {field("x", 0, sensor_msgs::PointField::FLOAT32), field("y", 4, sensor_msgs::PointField::FLOAT32),
              field("z", 8, sensor_msgs::PointField::FLOAT32), field(colour, 16, sensor_msgs::PointField::FLOAT32)};
  m.point_step = 32;
  m.row_step = m.point_step * m.width;
  m.data.assign(std::size_t(m.row_step) * m.height, 0);
  for (int v = 0; v < height; ++v)
    for (int u = 0; u < width; ++u) {
      std::uint8_t* p = m.data.data() + std::size_t(v) * m.row_step + std::size_t(u) * m.point_step;
      const float z = depthAt(u % kW, v % kH, i);
      const float xyz[3] = {float((u - kCx) * z / kFx), float((v - kCy) * z / kFy), z};
      std::memcpy(p, xyz, 12);
      const cv::Vec3b c = bgrAt(u % kW, v % kH, i);
      const std::uint8_t rgba[4] = {c[0], c[1], c[2], 255};  // packed 0xAARRGGBB, little-endian
      std::memcpy(p + 16, rgba, 4);
    }
  return m;
}

sensor_msgs::Image colourMsg(double stamp, int i, const std::string& encoding) {
  sensor_msgs::Image m;
  m.header.stamp = ros::Time(stamp);
  m.width = kW;
  m.height = kH;
  m.encoding = encoding;
  m.step = 3 * kW;
  m.data.resize(std::size_t(m.step) * kH);
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u) {
      const cv::Vec3b c = bgrAt(u, v, i);
      std::uint8_t* p = m.data.data() + std::size_t(v) * m.step + 3 * u;
      if (encoding == "rgb8")
        p[0] = c[2], p[1] = c[1], p[2] = c[0];
      else
        p[0] = c[0], p[1] = c[1], p[2] = c[2];
    }
  return m;
}

sensor_msgs::Image depthMsg(double stamp, int i, const std::string& encoding) {
  sensor_msgs::Image m;
  m.header.stamp = ros::Time(stamp);
  m.header.frame_id = "color_optical_frame";
  m.width = kW;
  m.height = kH;
  m.encoding = encoding;
  const bool mm = encoding == "16UC1";
  m.step = (mm ? 2 : 4) * kW;
  m.data.resize(std::size_t(m.step) * kH);
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u) {
      const float z = depthAt(u, v, i);
      std::uint8_t* p = m.data.data() + std::size_t(v) * m.step;
      if (mm) {
        const std::uint16_t raw = std::isfinite(z) ? std::uint16_t(std::lround(z * 1000.f)) : 0;
        std::memcpy(p + 2 * u, &raw, 2);
      } else {
        const float f = std::isfinite(z) ? z : 0.f;
        std::memcpy(p + 4 * u, &f, 4);
      }
    }
  return m;
}

sensor_msgs::CameraInfo infoMsg(double stamp, int width = kW, int height = kH) {
  sensor_msgs::CameraInfo m;
  m.header.stamp = ros::Time(stamp);
  m.width = std::uint32_t(width);
  m.height = std::uint32_t(height);
  m.distortion_model = "plumb_bob";
  m.D = {0, 0, 0, 0, 0};
  m.K = {kFx, 0, kCx, 0, kFy, kCy, 0, 0, 1};
  return m;
}

template <typename M>
void put(rosbag::Bag& bag, const std::string& topic, const M& m) {
  bag.write(topic, m.header.stamp, m);
}

// Three cloud frames on /camera/depth_registered/points, nothing else.
std::string writeCloudBag(const TempDir& dir, const std::string& name = "clouds.bag") {
  rosbag::Bag bag(dir / name, rosbag::bagmode::Write);
  for (int i = 0; i < 3; ++i) put(bag, "/camera/depth_registered/points", cloudMsg(i));
  bag.close();
  return dir / name;
}

// Colour (rgb8) + depth (16UC1, mm) + CameraInfo, RealSense names; the
// colour stamps lag by 5 ms; a fourth depth image has no colour near it.
std::string writeImageBag(const TempDir& dir, const std::string& depth_encoding = "16UC1",
                          const std::string& colour_encoding = "rgb8") {
  const std::string path = dir / ("images_" + depth_encoding + ".bag");
  rosbag::Bag bag(path, rosbag::bagmode::Write);
  for (int i = 0; i < 3; ++i) {
    const double t = 200.0 + i / 30.0;
    put(bag, "/camera/color/image_raw", colourMsg(t + 0.005, i, colour_encoding));
    put(bag, "/camera/aligned_depth_to_color/image_raw", depthMsg(t, i, depth_encoding));
    put(bag, "/camera/aligned_depth_to_color/camera_info", infoMsg(t));
  }
  put(bag, "/camera/aligned_depth_to_color/image_raw", depthMsg(201.0, 3, depth_encoding));
  bag.close();
  return path;
}

// A bag's bytes, and patching them (the format: http://wiki.ros.org/Bags/Format/2.0).
std::string fileBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}
void writeBytes(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
}
// Writes `good` patched by `patch` to `path`; returns the time, from which an open is timed.
template <class Patch>
std::chrono::steady_clock::time_point writePatched(const std::string& path, const std::string& good, Patch patch) {
  std::string b = good;
  patch(b);
  writeBytes(path, b);
  return std::chrono::steady_clock::now();
}
std::uint32_t u32At(const std::string& b, std::size_t at) {
  std::uint32_t v;
  std::memcpy(&v, b.data() + at, 4);  // little-endian, as on every machine we build for
  return v;
}
void setU32(std::string& b, std::size_t at, std::uint32_t v) { std::memcpy(&b[at], &v, 4); }
// The record at `at` (<header_len><header><data_len><data>) ends where the next one starts.
std::size_t recordEnd(const std::string& b, std::size_t at) {
  const std::uint32_t header_len = u32At(b, at);
  return at + 8 + header_len + u32At(b, at + 4 + header_len);
}
constexpr std::size_t kBagHeader = 13;  // after "#ROSBAG V2.0\n"

constexpr const char* kPairTopics = "/camera/color/image_raw,/camera/aligned_depth_to_color/image_raw";

FrameSourceOptions topic(const std::string& t) {
  FrameSourceOptions o;
  o.topic = t;
  return o;
}

class RosBag : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { registerBagFrameSource(); }
  TempDir dir;
};

TEST_F(RosBag, OrganisedCloudTopicReadsBackWithStampsColoursDepthAndFittedIntrinsics) {
  const std::string path = writeCloudBag(dir);
  auto src = openFrameSource(path);  // the only PointCloud2 topic: no --topic needed
  EXPECT_EQ(src->size(), 3);
  EXPECT_NE(src->describe().find("/camera/depth_registered/points"), std::string::npos) << src->describe();
  EXPECT_NE(src->describe().find("estimated"), std::string::npos) << src->describe();
  for (int i = 0; i < 3; ++i) {
    const auto f = src->next();
    ASSERT_TRUE(f);
    EXPECT_NO_THROW(validateFrame(*f, path));
    ASSERT_EQ(f->width(), kW);
    ASSERT_EQ(f->height(), kH);
    EXPECT_NEAR(f->stamp_s, 100.0 + i / 30.0, 1e-6);
    EXPECT_EQ(f->frame_id, "test_optical_frame");
    EXPECT_TRUE(std::isnan(f->depth.at<float>(0, 0)));
    EXPECT_FLOAT_EQ(f->depth.at<float>(5, 7), depthAt(7, 5, i));
    EXPECT_EQ(f->color.at<cv::Vec3b>(5, 7), bgrAt(7, 5, i));
    EXPECT_NEAR(f->intrinsics.fx, kFx, 1e-3);
    EXPECT_NEAR(f->intrinsics.fy, kFy, 1e-3);
    EXPECT_NEAR(f->intrinsics.cx, kCx, 1e-3);
    EXPECT_NEAR(f->intrinsics.cy, kCy, 1e-3);
  }
  EXPECT_FALSE(src->next());
}

TEST_F(RosBag, RgbaFieldIsReadLikeRgb) {
  const std::string path = dir / "rgba.bag";
  {
    rosbag::Bag bag(path, rosbag::bagmode::Write);
    put(bag, "/points", cloudMsg(0, kW, kH, "rgba"));
  }
  const auto f = openFrameSource(path, topic("/points"))->next();
  ASSERT_TRUE(f);
  EXPECT_EQ(f->color.at<cv::Vec3b>(3, 4), bgrAt(4, 3, 0));
}

TEST_F(RosBag, ImagePairsMatchByStampWithCameraInfoIntrinsics) {
  for (const char* enc : {"16UC1", "32FC1"}) {
    SCOPED_TRACE(enc);
    const std::string path = writeImageBag(dir, enc);
    auto src = openFrameSource(path, topic(kPairTopics));
    EXPECT_EQ(src->size(), 3);  // the fourth depth image has no colour within half a period
    EXPECT_NE(src->describe().find("1 depth images without colour skipped"), std::string::npos) << src->describe();
    for (int i = 0; i < 3; ++i) {
      const auto f = src->next();
      ASSERT_TRUE(f);
      EXPECT_NO_THROW(validateFrame(*f, path));
      EXPECT_NEAR(f->stamp_s, 200.0 + i / 30.0, 1e-6);  // the depth image's stamp
      EXPECT_EQ(f->frame_id, "color_optical_frame");
      EXPECT_TRUE(std::isnan(f->depth.at<float>(0, 0)));
      EXPECT_NEAR(f->depth.at<float>(5, 7), depthAt(7, 5, i), std::string(enc) == "16UC1" ? 0.0006 : 1e-7);
      EXPECT_EQ(f->color.at<cv::Vec3b>(5, 7), bgrAt(7, 5, i));  // rgb8 turned into BGR
      EXPECT_EQ(f->intrinsics.width, kW);
      EXPECT_EQ(f->intrinsics.height, kH);
      EXPECT_DOUBLE_EQ(f->intrinsics.fx, kFx);
      EXPECT_DOUBLE_EQ(f->intrinsics.fy, kFy);
      EXPECT_DOUBLE_EQ(f->intrinsics.cx, kCx);
      EXPECT_DOUBLE_EQ(f->intrinsics.cy, kCy);
    }
    EXPECT_FALSE(src->next());
  }
}

TEST_F(RosBag, Bgr8ColourAndTopicsWithoutLeadingSlash) {
  const std::string path = writeImageBag(dir, "16UC1", "bgr8");
  const auto f = openFrameSource(path, topic("camera/color/image_raw,camera/aligned_depth_to_color/image_raw"))->next();
  ASSERT_TRUE(f);
  EXPECT_EQ(f->color.at<cv::Vec3b>(2, 9), bgrAt(9, 2, 0));
}

TEST_F(RosBag, WriterRoundTripIsExactAndLeavesNoTemporary) {
  const PinholeIntrinsics k = kinectDefaultIntrinsics();
  SyntheticScene scene;
  std::vector<RgbdFrame> frames;
  for (int i = 0; i < 2; ++i) {
    frames.push_back(scene.render(k, Eigen::Isometry3d::Identity()));
    frames.back().stamp_s = i * 0.5;  // 0: recorded at ros::TIME_MIN, the header keeps 0
  }
  const std::string path = dir / "out.bag";
  {
    BagCloudWriter w(path, "/cam/points", "my_frame");
    for (const auto& f : frames) w.add(f);
    EXPECT_FALSE(fs::exists(path));  // still under its temporary name
    w.close();
  }
  EXPECT_TRUE(fs::exists(path));
  for (const auto& e : fs::directory_iterator(dir.path()))
    EXPECT_EQ(e.path().filename().string().rfind(".tmp-", 0), std::string::npos) << e.path();
  auto src = openFrameSource(path);
  EXPECT_EQ(src->size(), 2);
  EXPECT_NE(src->describe().find("from /cam/camera_info"), std::string::npos) << src->describe();
  for (const auto& want : frames) {
    const auto f = src->next();
    ASSERT_TRUE(f);
    EXPECT_EQ(f->frame_id, "my_frame");
    EXPECT_DOUBLE_EQ(f->stamp_s, want.stamp_s);
    EXPECT_DOUBLE_EQ(f->intrinsics.fx, k.fx);
    EXPECT_DOUBLE_EQ(f->intrinsics.cy, k.cy);
    ASSERT_EQ(f->depth.size(), want.depth.size());
    int diff = 0;
    for (int v = 0; v < k.height; ++v)
      for (int u = 0; u < k.width; ++u) {
        const float a = f->depth.at<float>(v, u), b = want.depth.at<float>(v, u);
        diff += !(a == b || (std::isnan(a) && std::isnan(b)));
      }
    EXPECT_EQ(diff, 0);
    EXPECT_EQ(cv::norm(f->color, want.color, cv::NORM_INF), 0.0);
  }
}

TEST_F(RosBag, WriterWithoutCloseLeavesNothing) {
  const std::string path = dir / "abandoned.bag";
  {
    BagCloudWriter w(path);
    w.add(SyntheticScene{}.render(kinectDefaultIntrinsics(), Eigen::Isometry3d::Identity()));
  }
  EXPECT_TRUE(fs::is_empty(dir.path()));
  EXPECT_ERROR_MENTIONS(BagCloudWriter(dir / "no/such/folder/x.bag"), "no/such/folder");
}

TEST_F(RosBag, MissingNonBagAndTruncatedFilesAreErrorsNamingTheFile) {
  EXPECT_ERROR_MENTIONS(openFrameSource(dir / "nowhere.bag"), "nowhere.bag", "no such file");
  { std::ofstream(dir / "text.bag") << "this is not a bag\n"; }
  EXPECT_ERROR_MENTIONS(openFrameSource(dir / "text.bag"), "text.bag", "not a readable ROS bag");
  { std::ofstream(dir / "empty.bag"); }
  EXPECT_ERROR_MENTIONS(openFrameSource(dir / "empty.bag"), "empty.bag");
  const std::string good = writeCloudBag(dir);
  const auto size = fs::file_size(good);
  for (const double keep : {0.02, 0.3, 0.5, 0.9, 0.999}) {
    SCOPED_TRACE(keep);
    const std::string cut = dir / "cut.bag";
    fs::copy_file(good, cut, fs::copy_options::overwrite_existing);
    fs::resize_file(cut, std::uintmax_t(double(size) * keep));
    // Open or read: one of them must fail with our error, never crash or hang.
    EXPECT_ERROR_MENTIONS(
        {
          auto src = openFrameSource(cut);
          while (src->next()) {
          }
        },
        "cut.bag");
  }
}

TEST_F(RosBag, TopicErrorsNameTheFileAndTheTopic) {
  const std::string clouds = writeCloudBag(dir);
  EXPECT_ERROR_MENTIONS(openFrameSource(clouds, topic("/camera/rgb/points")), "clouds.bag", "/camera/rgb/points",
                        "no such topic", "/camera/depth_registered/points (sensor_msgs/PointCloud2)");
  const std::string images = writeImageBag(dir);
  EXPECT_ERROR_MENTIONS(openFrameSource(images, topic("/camera/aligned_depth_to_color/camera_info")),
                        "images_16UC1.bag", "/camera/aligned_depth_to_color/camera_info",
                        "holds sensor_msgs/CameraInfo", "expected sensor_msgs/PointCloud2");
  EXPECT_ERROR_MENTIONS(openFrameSource(images), "images_16UC1.bag", "no PointCloud2 topic", "--topic",
                        "/camera/color/image_raw (sensor_msgs/Image)");
  EXPECT_ERROR_MENTIONS(
      openFrameSource(images, topic("/camera/color/image_raw,/camera/aligned_depth_to_color/camera_info")),
      "/camera/aligned_depth_to_color/camera_info", "expected sensor_msgs/Image");
  EXPECT_ERROR_MENTIONS(openFrameSource(images, topic("/a,/b,/c,/d")), "images_16UC1.bag",
                        "expected CLOUD or COLOR,DEPTH");
  // Colour and depth in namespaces without a camera_info.
  const std::string bare = dir / "bare.bag";
  {
    rosbag::Bag bag(bare, rosbag::bagmode::Write);
    put(bag, "/rgb/image", colourMsg(1.0, 0, "rgb8"));
    put(bag, "/depth/image", depthMsg(1.0, 0, "16UC1"));
  }
  EXPECT_ERROR_MENTIONS(openFrameSource(bare, topic("/rgb/image,/depth/image")), "bare.bag", "no CameraInfo",
                        "/depth/camera_info");
}

TEST_F(RosBag, BadContentIsAnErrorNamingFileTopicAndWhat) {
  const std::string path = dir / "bad.bag";
  {
    rosbag::Bag bag(path, rosbag::bagmode::Write);
    put(bag, "/flat", cloudMsg(0, kW * kH, 1));  // unorganised: W x 1
    sensor_msgs::PointCloud2 short_data = cloudMsg(0);
    short_data.data.resize(short_data.data.size() / 2);
    put(bag, "/short", short_data);
    sensor_msgs::PointCloud2 no_colour = cloudMsg(0);
    no_colour.fields.pop_back();
    put(bag, "/nocolour", no_colour);
    put(bag, "/rgb/image_raw", colourMsg(1.0, 0, "mono8"));
    put(bag, "/depth/image_raw", depthMsg(1.0, 0, "16UC1"));
    put(bag, "/depth/camera_info", infoMsg(1.0));
    put(bag, "/good_rgb/image_raw", colourMsg(1.0, 0, "rgb8"));
    put(bag, "/d8/image_raw", [] {
      sensor_msgs::Image m = depthMsg(1.0, 0, "16UC1");
      m.encoding = "8UC1";
      return m;
    }());
    put(bag, "/d8/camera_info", infoMsg(1.0));
    put(bag, "/small/camera_info", infoMsg(1.0, kW / 2, kH / 2));
  }
  auto first = [&](const std::string& t) { return openFrameSource(path, topic(t))->next(); };
  EXPECT_ERROR_MENTIONS(first("/flat"), "bad.bag", "/flat", "unorganised cloud", "height > 1");
  EXPECT_ERROR_MENTIONS(first("/short"), "bad.bag", "/short", "mismatched sizes");
  EXPECT_ERROR_MENTIONS(first("/nocolour"), "bad.bag", "/nocolour", "no rgb or rgba field", "x y z");
  EXPECT_ERROR_MENTIONS(first("/rgb/image_raw,/depth/image_raw"), "bad.bag", "/rgb/image_raw", "'mono8'",
                        "rgb8 or bgr8");
  EXPECT_ERROR_MENTIONS(first("/good_rgb/image_raw,/d8/image_raw"), "bad.bag", "/d8/image_raw", "'8UC1'", "16UC1");
  EXPECT_ERROR_MENTIONS(first("/good_rgb/image_raw,/depth/image_raw,/small/camera_info"), "bad.bag", "/depth/image_raw",
                        "mismatched sizes", "/small/camera_info 16 x 12");
}

// rosbag trusts every length and offset in the file (a fuzzed header_len made
// Bag::open allocate gigabytes: tests/fuzz/regressions/bag): BagFrameSource
// checks the structure first, and says where it is broken.
TEST_F(RosBag, CorruptLengthsAndIndexPosAreQuickErrorsNamingFileByteAndField) {
  const std::string good = fileBytes(writeCloudBag(dir));
  const std::size_t chunk = recordEnd(good, kBagHeader);  // the one chunk record
  const std::size_t index = recordEnd(good, chunk);       // its first index data record
  const std::size_t index_pos_value = good.find("index_pos=") + 10;
  const std::string bad = dir / "bad.bag";
  auto corrupt = [&](auto patch) { return writePatched(bad, good, patch); };
  auto seconds = [](auto t0) { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
  const std::string at_chunk = "chunk or index data record at byte " + std::to_string(chunk);
  const std::string at_index = "chunk or index data record at byte " + std::to_string(index);

  auto t0 = corrupt([&](std::string& b) { setU32(b, chunk, 0x7fffffff); });
  EXPECT_ERROR_MENTIONS(openFrameSource(bad), "bad.bag", at_chunk, "header_len 2147483647",
                        "runs past the end of the file (" + std::to_string(good.size()) + " bytes)");
  EXPECT_LT(seconds(t0), 1.0);
  t0 = corrupt([&](std::string& b) { setU32(b, chunk, std::uint32_t(-16)); });
  EXPECT_ERROR_MENTIONS(openFrameSource(bad), "bad.bag", at_chunk, "header_len -16 is negative");
  EXPECT_LT(seconds(t0), 1.0);
  t0 = corrupt([&](std::string& b) { setU32(b, index, 1377858145); });  // the fuzz finding's value and record
  EXPECT_ERROR_MENTIONS(openFrameSource(bad), "bad.bag", at_index, "header_len 1377858145", "past the end of the file");
  EXPECT_LT(seconds(t0), 1.0);
  t0 = corrupt([&](std::string& b) { setU32(b, chunk + 4 + u32At(b, chunk), 0x40000000); });  // the chunk's data_len
  EXPECT_ERROR_MENTIONS(openFrameSource(bad), "bad.bag", "chunk record at byte " + std::to_string(chunk),
                        "data_len 1073741824", "runs past the end of the file");
  EXPECT_LT(seconds(t0), 1.0);

  t0 = corrupt([&](std::string& b) { setU32(b, index_pos_value, std::uint32_t(good.size() + 1000)); });
  EXPECT_ERROR_MENTIONS(openFrameSource(bad), "bad.bag", "bag header record at byte 13",
                        "index_pos " + std::to_string(good.size() + 1000), "outside the file");
  EXPECT_LT(seconds(t0), 1.0);
  t0 = corrupt([&](std::string& b) { setU32(b, index_pos_value, 0); });
  EXPECT_ERROR_MENTIONS(openFrameSource(bad), "bad.bag", "index_pos is 0", "rosbag reindex");
  EXPECT_LT(seconds(t0), 1.0);
  t0 = corrupt([&](std::string& b) { setU32(b, index_pos_value, std::uint32_t(index + 20)); });  // inside a record
  EXPECT_ERROR_MENTIONS(openFrameSource(bad), "bad.bag", at_index, "runs past index_pos");
  EXPECT_LT(seconds(t0), 1.0);
  // An index entry's offset into the chunk, which rosbag reads at unchecked.
  // (Its data: entries of time u64, offset u32.)
  t0 = corrupt([&](std::string& b) { setU32(b, index + 8 + u32At(b, index) + 8, 3); });
  EXPECT_ERROR_MENTIONS(openFrameSource(bad), "bad.bag", "index data record at byte " + std::to_string(index),
                        "offset 3 is not a message data record");
  EXPECT_LT(seconds(t0), 1.0);
}

TEST_F(RosBag, CompressedChunksReadAndAClaimedHugeChunkSizeIsAnError) {
  for (const auto compression : {rosbag::compression::LZ4, rosbag::compression::BZ2}) {
    SCOPED_TRACE(int(compression));
    const std::string path = dir / "packed.bag";
    {
      rosbag::Bag bag(path, rosbag::bagmode::Write);
      bag.setCompression(compression);
      for (int i = 0; i < 3; ++i) put(bag, "/points", cloudMsg(i));
    }
    auto src = openFrameSource(path);
    int frames = 0;
    while (src->next()) ++frames;
    EXPECT_EQ(frames, 3);
    const std::string good = fileBytes(path);
    const std::size_t chunk = recordEnd(good, kBagHeader);
    const std::size_t size_value = good.find("size=", chunk) + 5;  // the uncompressed size rosbag allocates
    ASSERT_LT(size_value, chunk + 4 + u32At(good, chunk));
    std::string b = good;
    setU32(b, size_value, 0xF0000000u);
    writeBytes(dir / "huge.bag", b);
    EXPECT_ERROR_MENTIONS(openFrameSource(dir / "huge.bag"), "huge.bag",
                          "chunk record at byte " + std::to_string(chunk),
                          "size 4026531840 (uncompressed) is over 1 GiB");
    setU32(b, size_value, 900u << 20);
    writeBytes(dir / "huge.bag", b);
    EXPECT_ERROR_MENTIONS(openFrameSource(dir / "huge.bag"), "huge.bag",
                          "size 943718400 (uncompressed) is over 1000 times");
  }
}

// bz2 / lz4 chunks are decompressed by the structure check, as rosbag will,
// and their index entries checked against the records inside (fuzz finding
// crash-lz4-index-entry-offset-7, tests/fuzz/regressions/bag: an offset 7
// bytes into a record passed, and rosbag read past its buffer).
TEST_F(RosBag, CompressedChunkIndexOffsetsInsideARecordAndBadChunkDataAreQuickErrors) {
  auto seconds = [](auto t0) { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
  for (const auto& [compression, name] :
       {std::pair{rosbag::compression::LZ4, "lz4"}, std::pair{rosbag::compression::BZ2, "bz2"}}) {
    SCOPED_TRACE(name);
    const std::string path = dir / (std::string(name) + ".bag");
    {
      rosbag::Bag bag(path, rosbag::bagmode::Write);
      bag.setCompression(compression);
      for (int i = 0; i < 3; ++i) put(bag, "/points", cloudMsg(i));
    }
    const std::string good = fileBytes(path);
    const std::size_t chunk = recordEnd(good, kBagHeader);    // the one chunk record
    const std::size_t data = chunk + 8 + u32At(good, chunk);  // its compressed data
    const std::size_t size_value = good.find("size=", chunk) + 5;
    ASSERT_LT(size_value, data);
    const std::uint32_t size = u32At(good, size_value);                // uncompressed
    const std::size_t index = recordEnd(good, chunk);                  // its index data record
    const std::size_t offset_at = index + 8 + u32At(good, index) + 8;  // first entry: time u64, offset u32
    const std::uint32_t offset = u32At(good, offset_at);  // the first message, after the connection record at 0
    ASSERT_GT(offset, 0u);
    ASSERT_LT(offset, size);

    const std::string bad = dir / "bad.bag";
    auto corrupt = [&](auto patch) { return writePatched(bad, good, patch); };
    const std::string at_index = "index data record at byte " + std::to_string(index);
    const std::string in_chunk = "in the " + std::string(name) + " chunk record at byte " + std::to_string(chunk);
    const std::string at_chunk = "chunk record at byte " + std::to_string(chunk);

    auto t0 = corrupt([&](std::string& b) { setU32(b, offset_at, offset + 7); });  // inside the message's header
    EXPECT_ERROR_MENTIONS(openFrameSource(bad), "bad.bag", at_index,
                          "offset " + std::to_string(offset + 7) + " is not a message data record " + in_chunk,
                          "no record starts there (it is inside the record at offset " + std::to_string(offset) + ")");
    EXPECT_LT(seconds(t0), 1.0);
    t0 = corrupt([&](std::string& b) { setU32(b, offset_at, 0); });
    EXPECT_ERROR_MENTIONS(openFrameSource(bad), "bad.bag", at_index,
                          "offset 0 is not a message data record " + in_chunk, "a connection record starts there");
    EXPECT_LT(seconds(t0), 1.0);
    t0 = corrupt([&](std::string& b) { setU32(b, offset_at, size); });
    EXPECT_ERROR_MENTIONS(openFrameSource(bad), "bad.bag", at_index, "offset " + std::to_string(size), in_chunk,
                          "past the chunk's " + std::to_string(size) + " bytes (uncompressed)");
    EXPECT_LT(seconds(t0), 1.0);

    // The chunk's data must decompress, to exactly its size field.
    t0 = corrupt([&](std::string& b) { b[data] = char(~b[data]); });
    EXPECT_ERROR_MENTIONS(openFrameSource(bad), "bad.bag", at_chunk, std::string(name) + " data");
    EXPECT_LT(seconds(t0), 1.0);
    t0 = corrupt([&](std::string& b) { setU32(b, size_value, size - 1); });
    EXPECT_ERROR_MENTIONS(openFrameSource(bad), "bad.bag", at_chunk,
                          "decompress to more than its size " + std::to_string(size - 1));
    EXPECT_LT(seconds(t0), 1.0);
    t0 = corrupt([&](std::string& b) { setU32(b, size_value, size + 100); });
    EXPECT_ERROR_MENTIONS(openFrameSource(bad), "bad.bag", at_chunk,
                          "size " + std::to_string(size + 100) + " (uncompressed), but",
                          "decompress to " + std::to_string(size) + " bytes");
    EXPECT_LT(seconds(t0), 1.0);

    // And the bag as written reads through.
    auto src = openFrameSource(path);
    int frames = 0;
    while (src->next()) ++frames;
    EXPECT_EQ(frames, 3);
  }
}

// ros::serialization resizes a vector to the length a message claims before
// checking the message holds it (fuzz finding timeout-d3eb9197,
// tests/fuzz/regressions/bag: a CameraInfo's D claiming 1.6e9 doubles
// allocated 13 GB): the claims are checked against the message's size first.
TEST_F(RosBag, MessageArrayLengthsPastTheMessageAreQuickErrorsNamingTopicAndField) {
  auto seconds = [](auto t0) { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
  // Each serialised message of the kind `prefix` (a length-prefixed string
  // field) is in: the u32 `skip` bytes after it set to `v`.
  auto patchAll = [](std::string& b, const std::string& prefix, std::size_t skip, std::uint32_t v) {
    int n = 0;
    for (std::size_t at = b.find(prefix); at != std::string::npos; at = b.find(prefix, at + 1), ++n)
      setU32(b, at + prefix.size() + skip, v);
    return n;
  };
  const std::string bad = dir / "bad.bag";
  {
    std::string b = fileBytes(writeImageBag(dir));
    ASSERT_GT(patchAll(b, std::string("\x09\0\0\0plumb_bob", 13), 0, 0x62000000u), 0);  // CameraInfo D
    writeBytes(bad, b);
    const auto t0 = std::chrono::steady_clock::now();
    EXPECT_ERROR_MENTIONS(openFrameSource(bad, topic(kPairTopics)), "bad.bag",
                          "/camera/aligned_depth_to_color/camera_info", "sensor_msgs/CameraInfo message of",
                          "D claims 1644167168 float64 values (13153337344 bytes)");
    EXPECT_LT(seconds(t0), 1.0);
  }
  {
    std::string b = fileBytes(writeImageBag(dir));
    ASSERT_GT(patchAll(b, std::string("\x04\0\0\0rgb8", 8), 1 + 4, 0xF0000000u), 0);  // after is_bigendian, step: data
    writeBytes(bad, b);
    const auto t0 = std::chrono::steady_clock::now();
    EXPECT_ERROR_MENTIONS(openFrameSource(bad, topic(kPairTopics))->next(), "bad.bag", "/camera/color/image_raw",
                          "sensor_msgs/Image message of", "data claims 4026531840 bytes");
    EXPECT_LT(seconds(t0), 1.0);
  }
  {
    std::string b = fileBytes(writeCloudBag(dir));
    // The first PointField ("x", offset 0): the u32 before it is the fields count.
    const std::string x = std::string("\x01\0\0\0x\0\0\0\0", 9);
    int n = 0;
    for (std::size_t at = b.find(x); at != std::string::npos; at = b.find(x, at + 1), ++n)
      setU32(b, at - 4, 0x40000000u);
    ASSERT_GT(n, 0);
    writeBytes(bad, b);
    const auto t0 = std::chrono::steady_clock::now();
    EXPECT_ERROR_MENTIONS(openFrameSource(bad)->next(), "bad.bag", "/camera/depth_registered/points",
                          "sensor_msgs/PointCloud2 message of", "fields claims 1073741824 PointFields");
    EXPECT_LT(seconds(t0), 1.0);
  }
}

TEST_F(RosBag, EmptyBagPassesTheStructureCheckAndOtherVersionsAreNamed) {
  const std::string path = dir / "nothing.bag";
  rosbag::Bag(path, rosbag::bagmode::Write).close();
  EXPECT_ERROR_MENTIONS(openFrameSource(path), "nothing.bag", "no PointCloud2 topic", "the bag holds no messages");
  { std::ofstream(dir / "old.bag") << "#ROSBAG V1.2\n"; }
  EXPECT_ERROR_MENTIONS(openFrameSource(dir / "old.bag"), "old.bag", "not a readable ROS bag", "version 1.2");
}

}  // namespace
}  // namespace vsgrasp
