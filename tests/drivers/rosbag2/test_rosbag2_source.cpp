// ROS 2 recordings as frame sources (drivers/rosbag2): recordings written here
// (our Rosbag2CloudWriter, or messages encoded here into our McapWriter and
// SqliteBagWriter), read back through openFrameSource; rosbag2's own test
// recordings (VSGRASP_DATA/rosbag2) opened and listed; bad recordings give
// errors that name the file and the topic.
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "../../test_util.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/clouds/frame_source.h"
#include "vsgrasp/rosbag2/mcap.h"
#include "vsgrasp/rosbag2/ros2_messages.h"
#include "vsgrasp/rosbag2/rosbag2_frame_source.h"
#include "vsgrasp/rosbag2/rosbag2_storage.h"

namespace fs = std::filesystem;
using vsgrasp::test::TempDir;

namespace vsgrasp {
namespace {

constexpr int kW = 32, kH = 24;

PinholeIntrinsics camera() {
  PinholeIntrinsics k;
  k.width = kW, k.height = kH, k.fx = 30, k.fy = 31, k.cx = 15.5, k.cy = 11.5;
  return k;
}

// Depth of pixel (u, v) in frame i, metres (a whole number of mm, so 16UC1 is
// exact); the top-left pixel has none.
float depthAt(int u, int v, int i) { return u == 0 && v == 0 ? NAN : float(500 + 10 * u + 20 * v + 100 * i) / 1000.f; }
cv::Vec3b bgrAt(int u, int v, int i) { return {std::uint8_t(u * 7), std::uint8_t(v * 9), std::uint8_t(100 + i)}; }

RgbdFrame frameAt(int i) {
  RgbdFrame f = makeEmptyFrame(camera());
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u)
      f.depth.at<float>(v, u) = depthAt(u, v, i), f.color.at<cv::Vec3b>(v, u) = bgrAt(u, v, i);
  f.stamp_s = 100.0 + i / 30.0;
  f.frame_id = "test_optical_frame";
  return f;
}

void expectSameFrame(const RgbdFrame& a, const RgbdFrame& b, float depth_tol = 0.f) {
  ASSERT_EQ(a.depth.size(), b.depth.size());
  for (int v = 0; v < a.height(); ++v)
    for (int u = 0; u < a.width(); ++u) {
      const float x = a.depth.at<float>(v, u), y = b.depth.at<float>(v, u);
      if (std::isnan(x)) {
        EXPECT_TRUE(std::isnan(y)) << u << "," << v;
      } else {
        EXPECT_NEAR(x, y, depth_tol) << u << "," << v;
      }
    }
  EXPECT_EQ(cv::norm(a.color, b.color, cv::NORM_INF), 0.0);
  EXPECT_NEAR(a.stamp_s, b.stamp_s, 1e-6);
  EXPECT_EQ(a.frame_id, b.frame_id);
  EXPECT_DOUBLE_EQ(a.intrinsics.fx, b.intrinsics.fx);
  EXPECT_DOUBLE_EQ(a.intrinsics.cy, b.intrinsics.cy);
}

// The cloud writer's recordings, both storages and every MCAP compression, read
// back pixel for pixel.
TEST(Rosbag2Source, CloudRecordingsRoundTrip) {
  TempDir dir;
  registerRosbag2FrameSource();
  struct Case {
    std::string name;
    Rosbag2CloudWriter::Storage storage;
    std::string compression;
  };
  for (const Case& c : {Case{"plain.mcap", Rosbag2CloudWriter::Storage::Mcap, ""},
                        Case{"lz4.mcap", Rosbag2CloudWriter::Storage::Mcap, "lz4"},
                        Case{"zstd.mcap", Rosbag2CloudWriter::Storage::Mcap, "zstd"},
                        Case{"bag_db3", Rosbag2CloudWriter::Storage::Sqlite3, ""}}) {
    SCOPED_TRACE(c.name);
    const std::string path = (dir.path() / c.name).string();
    {
      Rosbag2CloudWriter w(path, c.storage, "/camera/depth/points", "test_optical_frame", c.compression);
      for (int i = 0; i < 3; ++i) w.add(frameAt(i));
      w.close();
    }
    auto src = openFrameSource(path);
    EXPECT_EQ(src->size(), 3);
    EXPECT_NE(src->describe().find("intrinsics from /camera/depth/camera_info"), std::string::npos) << src->describe();
    for (int i = 0; i < 3; ++i) {
      const auto f = src->next();
      ASSERT_TRUE(f);
      expectSameFrame(*f, frameAt(i));
    }
    EXPECT_FALSE(src->next());
  }
  // A rosbag2 folder is a metadata.yaml and its .db3: the file alone reads too.
  EXPECT_TRUE(fs::exists(dir.path() / "bag_db3" / "metadata.yaml"));
  EXPECT_EQ(openFrameSource((dir.path() / "bag_db3" / "bag_db3_0.db3").string())->size(), 3);
}

TEST(Rosbag2Source, WriterLeavesNothingWithoutClose) {
  TempDir dir;
  const std::string mcap = (dir.path() / "x.mcap").string(), folder = (dir.path() / "x_bag").string();
  {
    Rosbag2CloudWriter a(mcap, Rosbag2CloudWriter::Storage::Mcap);
    Rosbag2CloudWriter b(folder, Rosbag2CloudWriter::Storage::Sqlite3);
    a.add(frameAt(0));
    b.add(frameAt(0));
  }
  EXPECT_TRUE(fs::is_empty(dir.path())) << "temporaries left behind";
}

// Messages encoded here: colour and depth as Image or CompressedImage, and a
// CameraInfo, into an MCAP (with schemas) or a .db3 (with definitions).
class RecordingBuilder {
 public:
  RecordingBuilder(const std::string& path, bool sqlite) : sqlite_(sqlite) {
    if (sqlite)
      db_.emplace(path);
    else
      mcap_.emplace(path, mcap::McapWriteOptions{});
  }
  void topic(const std::string& name, const std::string& type, std::string definition = "",
             const std::string& format = "cdr") {
    if (definition.empty()) definition = ros2::messageDefinition(type);
    if (sqlite_) {
      ids_[name] = db_->addTopic({name, type, format, "", definition, "ros2msg"});
    } else {
      const std::uint16_t s = mcap_->addSchema(type, "ros2msg", definition);
      ids_[name] = mcap_->addChannel(s, name, format);
    }
  }
  void write(const std::string& name, double t, const std::vector<std::uint8_t>& bytes) {
    const std::int64_t ns = std::llround(t * 1e9);
    if (sqlite_)
      db_->write(ids_.at(name), ns, bytes.data(), bytes.size());
    else
      mcap_->write(std::uint16_t(ids_.at(name)), std::uint64_t(ns), std::uint64_t(ns), bytes.data(), bytes.size());
  }
  void close() {
    if (sqlite_)
      db_->close();
    else
      mcap_->close();
  }

 private:
  bool sqlite_;
  std::optional<rosbag2::SqliteBagWriter> db_;
  std::optional<mcap::McapWriter> mcap_;
  std::map<std::string, std::int64_t> ids_;
};

ros2::Header headerAt(double t) {
  const std::int64_t ns = std::llround(t * 1e9);
  return {{std::int32_t(ns / 1000000000), std::uint32_t(ns % 1000000000)}, "test_optical_frame"};
}

std::vector<std::uint8_t> imageMsg(const cv::Mat& img, const std::string& encoding, double t) {
  ros2::Image m;
  m.header = headerAt(t);
  m.height = std::uint32_t(img.rows), m.width = std::uint32_t(img.cols);
  m.encoding = encoding;
  m.step = std::uint32_t(img.cols * img.elemSize());
  m.data = img.data, m.data_size = img.total() * img.elemSize();
  std::vector<std::uint8_t> out;
  ros2::encode(m, out);
  return out;
}

std::vector<std::uint8_t> compressedMsg(const std::vector<std::uint8_t>& data, const std::string& format, double t) {
  ros2::CompressedImage m;
  m.header = headerAt(t);
  m.format = format;
  m.data = data.data(), m.data_size = data.size();
  std::vector<std::uint8_t> out;
  ros2::encode(m, out);
  return out;
}

std::vector<std::uint8_t> infoMsg(double t) {
  ros2::CameraInfo m;
  const PinholeIntrinsics k = camera();
  m.header = headerAt(t);
  m.width = kW, m.height = kH;
  m.distortion_model = "plumb_bob";
  m.d = {0, 0, 0, 0, 0};
  m.k = {k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1};
  std::vector<std::uint8_t> out;
  ros2::encode(m, out);
  return out;
}

cv::Mat depthMm(int i) {
  cv::Mat mm(kH, kW, CV_16UC1);
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u) {
      const float d = depthAt(u, v, i);
      mm.at<std::uint16_t>(v, u) = std::isnan(d) ? 0 : std::uint16_t(std::lround(d * 1000));
    }
  return mm;
}

// Image pairs as a RealSense driver records them: colour rgb8 and depth 16UC1
// or 32FC1, the depth lagging the colour by 5 ms, one colour frame missing.
TEST(Rosbag2Source, ImagePairsBothStorages) {
  TempDir dir;
  for (const bool sqlite : {false, true}) {
    for (const std::string depth_enc : {"16UC1", "32FC1"}) {
      SCOPED_TRACE(std::string(sqlite ? "db3 " : "mcap ") + depth_enc);
      const std::string path =
          (dir.path() / ((sqlite ? "p_" : "p_") + depth_enc + (sqlite ? ".db3" : ".mcap"))).string();
      RecordingBuilder b(path, sqlite);
      b.topic("/camera/color/image_raw", ros2::kImage);
      b.topic("/camera/depth/image_rect_raw", ros2::kImage);
      b.topic("/camera/depth/camera_info", ros2::kCameraInfo);
      for (int i = 0; i < 4; ++i) {
        const double t = 100.0 + i / 30.0;
        const RgbdFrame f = frameAt(i);
        cv::Mat rgb;
        cv::cvtColor(f.color, rgb, cv::COLOR_BGR2RGB);
        if (i != 2) b.write("/camera/color/image_raw", t, imageMsg(rgb, "rgb8", t));
        b.write("/camera/depth/image_rect_raw", t + 0.005,
                imageMsg(depth_enc == "16UC1" ? depthMm(i) : f.depth, depth_enc, t + 0.005));
        b.write("/camera/depth/camera_info", t + 0.005, infoMsg(t + 0.005));
      }
      b.close();
      Rosbag2FrameSource src(path, "/camera/color/image_raw,/camera/depth/image_rect_raw");
      EXPECT_EQ(src.size(), 3) << src.describe();
      EXPECT_NE(src.describe().find("1 depth images without colour skipped"), std::string::npos) << src.describe();
      for (int i : {0, 1, 3}) {
        auto f = src.next();
        ASSERT_TRUE(f);
        RgbdFrame want = frameAt(i);
        want.stamp_s += 0.005;
        expectSameFrame(*f, want, 1e-6f);
      }
    }
  }
}

// CompressedImage: PNG colour (lossless) and compressedDepth PNG depth.
TEST(Rosbag2Source, CompressedImages) {
  TempDir dir;
  const std::string path = (dir.path() / "c.mcap").string();
  RecordingBuilder b(path, false);
  b.topic("/cam/color/image_raw/compressed", ros2::kCompressedImage);
  b.topic("/cam/depth/image_raw/compressedDepth", ros2::kCompressedImage);
  b.topic("/cam/depth/camera_info", ros2::kCameraInfo);
  for (int i = 0; i < 2; ++i) {
    const double t = 5.0 + i / 30.0;
    std::vector<std::uint8_t> png, depth_png;
    cv::imencode(".png", frameAt(i).color, png);
    cv::imencode(".png", depthMm(i), depth_png);
    std::vector<std::uint8_t> depth(12, 0);  // compressedDepth's header: format, quantisation (unused for 16UC1)
    depth.insert(depth.end(), depth_png.begin(), depth_png.end());
    b.write("/cam/color/image_raw/compressed", t, compressedMsg(png, "bgr8; png compressed bgr8", t));
    b.write("/cam/depth/image_raw/compressedDepth", t, compressedMsg(depth, "16UC1; compressedDepth png", t));
  }
  b.write("/cam/depth/camera_info", 5.0, infoMsg(5.0));
  b.close();
  Rosbag2FrameSource src(path,
                         "/cam/color/image_raw/compressed,/cam/depth/image_raw/compressedDepth,/cam/depth/camera_info");
  ASSERT_EQ(src.size(), 2);
  for (int i = 0; i < 2; ++i) {
    auto f = src.next();
    ASSERT_TRUE(f);
    RgbdFrame want = frameAt(i);
    want.stamp_s = 5.0 + i / 30.0;
    expectSameFrame(*f, want, 1e-6f);
  }
}

template <typename F>
void expectError(F&& f, std::initializer_list<std::string> parts) {
  try {
    f();
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    for (const std::string& p : parts) EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << e.what();
  }
}

TEST(Rosbag2Source, BadRecordingsNameFileTopicAndType) {
  TempDir dir;
  const std::string path = (dir.path() / "r.mcap").string();
  {
    Rosbag2CloudWriter w(path, Rosbag2CloudWriter::Storage::Mcap, "/camera/depth/points");
    w.add(frameAt(0));
    w.close();
  }
  expectError([&] { Rosbag2FrameSource(path, "/nope"); }, {path, "/nope", "no such topic", "/camera/depth/points"});
  expectError([&] { Rosbag2FrameSource(path, "/camera/depth/camera_info"); },
              {"holds sensor_msgs/msg/CameraInfo", "expected sensor_msgs/msg/PointCloud2"});
  expectError([&] { Rosbag2FrameSource(path, "/a,/b,/c,/d"); }, {"expected CLOUD or COLOR,DEPTH"});
  // A PointCloud2 of another layout (a field added) is refused naming the type.
  const std::string other = (dir.path() / "other.mcap").string();
  RecordingBuilder b(other, false);
  std::string def = ros2::messageDefinition(ros2::kPointCloud2);
  def.insert(def.find("\n") + 1, "uint32 extra_field\n");
  b.topic("/pts", ros2::kPointCloud2, def);
  b.close();
  expectError([&] { Rosbag2FrameSource(other, "/pts"); }, {other, "sensor_msgs/msg/PointCloud2"});
  // Another serialisation.
  const std::string json = (dir.path() / "json.db3").string();
  RecordingBuilder j(json, true);
  j.topic("/pts", ros2::kPointCloud2, "", "json");
  j.close();
  expectError([&] { Rosbag2FrameSource(json, "/pts"); }, {json, "/pts", "'json'", "not cdr"});
  // Not a recording at all; a truncated one.
  std::ofstream(dir.path() / "junk.mcap") << "not an mcap file at all";
  expectError([&] { Rosbag2FrameSource((dir.path() / "junk.mcap").string()); }, {"junk.mcap"});
  std::string bytes;
  {
    std::ifstream in(path, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  std::ofstream(dir.path() / "cut.mcap", std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  expectError([&] { Rosbag2FrameSource((dir.path() / "cut.mcap").string()); }, {"cut.mcap"});
  // A folder whose metadata.yaml compresses whole files.
  fs::create_directories(dir.path() / "zfile");
  std::ofstream(dir.path() / "zfile" / "metadata.yaml")
      << "rosbag2_bagfile_information:\n  version: 5\n  storage_identifier: sqlite3\n  relative_file_paths:\n"
         "    - zfile_0.db3.zstd\n  duration:\n    nanoseconds: 0\n  starting_time:\n    nanoseconds_since_epoch: 0\n"
         "  message_count: 0\n  topics_with_message_count: []\n  compression_format: zstd\n"
         "  compression_mode: FILE\n";
  expectError([&] { Rosbag2FrameSource((dir.path() / "zfile").string()); }, {"metadata.yaml", "FILE"});
}

// rosbag2's own test recordings (written by rosbag2: ../shared/data/rosbag2):
// every folder opens, lists its topics with the types and counts its
// metadata.yaml gives, and is refused as a frame source for having no camera
// topic, with the topics named. None holds a sensor_msgs type.
TEST(Rosbag2Source, Rosbag2TestRecordings) {
  const fs::path root = fs::path(VSGRASP_SHARED_DATA) / "rosbag2";
  if (!fs::exists(root))
    GTEST_SKIP() << root << " is absent: rosbag2's test recordings (scripts/fetch_datasets.sh fetches them)";
  int folders = 0;
  for (const auto& e : fs::recursive_directory_iterator(root)) {
    if (!e.is_directory() || !fs::exists(e.path() / "metadata.yaml")) continue;
    SCOPED_TRACE(e.path().string());
    const rosbag2::BagMetadata meta = rosbag2::readBagMetadata((e.path() / "metadata.yaml").string());
    std::map<std::string, Rosbag2TopicSummary> listed;
    for (const Rosbag2TopicSummary& t : rosbag2Topics(e.path().string())) listed[t.name] = t;
    for (const rosbag2::BagTopic& t : meta.topics) {
      ASSERT_TRUE(listed.count(t.name)) << t.name;
      EXPECT_EQ(listed[t.name].type, t.type);
      EXPECT_EQ(listed[t.name].message_count, long(t.message_count)) << t.name;
      EXPECT_FALSE(listed[t.name].decoded) << t.name;
    }
    try {
      Rosbag2FrameSource src(e.path().string());
      ADD_FAILURE() << "opened as a frame source: " << src.describe();
    } catch (const Error& err) {
      const std::string what = err.what();
      EXPECT_NE(what.find("no PointCloud2 topic"), std::string::npos) << what;
      for (const rosbag2::BagTopic& t : meta.topics) EXPECT_NE(what.find(t.name), std::string::npos) << what;
    }
    ++folders;
  }
  EXPECT_GE(folders, 10);
  // Reading changed nothing: SQLite readers of a WAL-mode .db3 (rosbag2's) would
  // otherwise leave -shm and -wal files in the dataset folder.
  for (const auto& e : fs::recursive_directory_iterator(root)) {
    const std::string name = e.path().filename().string();
    EXPECT_FALSE(name.size() > 4 && (name.substr(name.size() - 4) == "-shm" || name.substr(name.size() - 4) == "-wal"))
        << e.path() << " was left by a reader";
  }
}

}  // namespace
}  // namespace vsgrasp
