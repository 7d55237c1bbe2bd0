#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <fstream>

#include "../test_util.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/clouds/frame_source.h"
#include "vsgrasp/clouds/image_io.h"
#include "vsgrasp/clouds/intrinsics_estimation.h"
#include "vsgrasp/clouds/pcd_io.h"
#include "vsgrasp/clouds/synthetic_scene.h"
#include "vsgrasp/clouds/tum.h"

using namespace vsgrasp;
using vsgrasp::test::TempDir;
namespace fs = std::filesystem;

namespace {

RgbdFrame demoFrame() { return demoTableScene().render(defaultSyntheticIntrinsics(), demoCameraPose()); }

void writeText(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

void truncateFile(const std::string& from, const std::string& to, double fraction) {
  std::ifstream in(from, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), {});
  std::ofstream(to, std::ios::binary).write(bytes.data(), std::streamsize(bytes.size() * fraction));
}

}  // namespace

TEST(Pcd, WriteReadRoundTrip) {
  TempDir dir;
  const RgbdFrame f = demoFrame();
  const Cloud::Ptr cloud = frameToCloud(f);
  writePcd(dir / "a.pcd", *cloud);
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.path()), fs::directory_iterator{}), 1)
      << "no temporary left behind";
  // binary_compressed, as the design asks
  std::ifstream in(dir / "a.pcd");
  std::string header((std::istreambuf_iterator<char>(in)), {});
  EXPECT_NE(header.find("DATA binary_compressed"), std::string::npos);

  const PcdContents back = readOrganizedPcd(dir / "a.pcd");
  ASSERT_EQ(back.cloud->size(), cloud->size());
  EXPECT_EQ(back.cloud->width, cloud->width);
  EXPECT_TRUE(back.labels.empty());
  for (std::size_t i = 0; i < cloud->size(); ++i) {
    const PointT &a = (*cloud)[i], &b = (*back.cloud)[i];
    ASSERT_EQ(std::isnan(a.z), std::isnan(b.z)) << i;
    if (!std::isnan(a.z)) {
      ASSERT_EQ(a.x, b.x);
      ASSERT_EQ(a.z, b.z);
    }
    ASSERT_EQ(a.rgba, b.rgba) << i;
  }
  // The camera pose travels as the PCD VIEWPOINT.
  const RgbdFrame g = cloudToFrame(*back.cloud, f.intrinsics);
  EXPECT_TRUE(g.T_base_camera.isApprox(f.T_base_camera, 1e-5));
}

TEST(Pcd, TruncatedCorruptAndMissingFilesAreErrors) {
  TempDir dir;
  writePcd(dir / "good.pcd", *frameToCloud(demoFrame()));
  truncateFile(dir / "good.pcd", dir / "cut.pcd", 0.5);
  EXPECT_ERROR_MENTIONS(readPcd(dir / "cut.pcd"), dir / "cut.pcd");
  truncateFile(dir / "good.pcd", dir / "header_only.pcd", 0.0001);
  EXPECT_ERROR_MENTIONS(readPcd(dir / "header_only.pcd"), dir / "header_only.pcd");
  writeText(dir / "garbage.pcd", "this is not a point cloud\n\x01\x02\x03");
  EXPECT_ERROR_MENTIONS(readPcd(dir / "garbage.pcd"), dir / "garbage.pcd");
  writeText(dir / "empty.pcd", "");
  EXPECT_ERROR_MENTIONS(readPcd(dir / "empty.pcd"), "empty");
  EXPECT_ERROR_MENTIONS(readPcd(dir / "missing.pcd"), "no such");
}

TEST(Pcd, UnorganisedWhereOrganisedIsNeeded) {
  TempDir dir;
  Cloud flat;
  for (int i = 0; i < 50; ++i) {
    PointT p;
    p.x = p.y = 0.01f * i;
    p.z = 1.0f;
    flat.push_back(p);
  }
  writePcd(dir / "flat.pcd", flat);
  EXPECT_NO_THROW(readPcd(dir / "flat.pcd"));
  EXPECT_ERROR_MENTIONS(readOrganizedPcd(dir / "flat.pcd"), dir / "flat.pcd", "organised");
}

TEST(Pcd, WriteIntoMissingFolderLeavesNothing) {
  TempDir dir;
  EXPECT_ERROR_MENTIONS(writePcd(dir / "no/such/x.pcd", *frameToCloud(demoFrame())), "does not exist");
  EXPECT_FALSE(fs::exists(dir / "no"));
}

TEST(CameraInfo, RoundTripAndRosFields) {
  TempDir dir;
  PinholeIntrinsics k = defaultSyntheticIntrinsics();
  k.fx = 570.342;
  k.cy = 241.75;
  k.distortion_model = "plumb_bob";
  k.distortion = {0.01, -0.02, 0.0, 0.001, 0.0};
  writeCameraInfo(dir / "ci.yaml", k);
  const PinholeIntrinsics r = readCameraInfo(dir / "ci.yaml");
  EXPECT_EQ(r.width, 640);
  EXPECT_EQ(r.height, 480);
  EXPECT_DOUBLE_EQ(r.fx, k.fx);
  EXPECT_DOUBLE_EQ(r.cy, k.cy);
  EXPECT_EQ(r.distortion, k.distortion);

  // A file as written by ROS camera_calibration.
  writeText(dir / "ros.yaml",
            "image_width: 640\nimage_height: 480\ncamera_name: rgb_PS1080_PrimeSense\n"
            "camera_matrix:\n  rows: 3\n  cols: 3\n  data: [525.0, 0.0, 319.5, 0.0, 526.0, 239.5, 0.0, 0.0, 1.0]\n"
            "distortion_model: plumb_bob\ndistortion_coefficients:\n  rows: 1\n  cols: 5\n"
            "  data: [0.0, 0.0, 0.0, 0.0, 0.0]\nrectification_matrix:\n  rows: 3\n  cols: 3\n"
            "  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]\nprojection_matrix:\n  rows: 3\n  cols: 4\n"
            "  data: [525.0, 0.0, 319.5, 0.0, 0.0, 526.0, 239.5, 0.0, 0.0, 0.0, 1.0, 0.0]\n");
  const PinholeIntrinsics ros = readCameraInfo(dir / "ros.yaml");
  EXPECT_DOUBLE_EQ(ros.fy, 526.0);
  EXPECT_EQ(ros.distortion.size(), 5u);
}

TEST(CameraInfo, BadFieldsNameFileAndField) {
  TempDir dir;
  writeText(dir / "a.yaml", "image_width: 640\ncamera_matrix:\n  rows: 3\n  cols: 3\n  data: [1,0,0,0,1,0,0,0,1]\n");
  EXPECT_ERROR_MENTIONS(readCameraInfo(dir / "a.yaml"), dir / "a.yaml", "image_height", "missing");
  writeText(dir / "b.yaml",
            "image_width: 640\nimage_height: 480\ncamera_matrix:\n  rows: 3\n  cols: 3\n  data: [1,0,0]\n");
  EXPECT_ERROR_MENTIONS(readCameraInfo(dir / "b.yaml"), "camera_matrix.data", "9 entries");
  writeText(dir / "c.yaml", "image_width: -5\nimage_height: 480\n");
  EXPECT_ERROR_MENTIONS(readCameraInfo(dir / "c.yaml"), "image_width", "-5");
  writeText(dir / "d.yaml", "image_width: [640\n");
  EXPECT_ERROR_MENTIONS(readCameraInfo(dir / "d.yaml"), dir / "d.yaml", "syntax");
}

TEST(PngPair, RoundTripKeepsMillimetres) {
  TempDir dir;
  const RgbdFrame f = demoFrame();
  writePngPair(dir / "pair", f);
  ASSERT_TRUE(isPngPairFolder(dir / "pair"));
  const RgbdFrame g = readPngPair(dir / "pair");
  EXPECT_EQ(cv::norm(f.color, g.color, cv::NORM_INF), 0.0);
  double worst = 0;
  for (int v = 0; v < f.height(); ++v)
    for (int u = 0; u < f.width(); ++u)
      if (std::isfinite(f.depth.at<float>(v, u)))
        worst = std::max(worst, double(std::abs(f.depth.at<float>(v, u) - g.depth.at<float>(v, u))));
  EXPECT_LE(worst, 0.0005 + 1e-6);  // half a millimetre: the PNG's quantum
}

TEST(PngPair, WrongSizeOrBitDepthIsAnError) {
  TempDir dir;
  const RgbdFrame f = demoFrame();
  writePngPair(dir / "pair", f);
  cv::imwrite(dir / "pair/depth.png", cv::Mat(240, 320, CV_16UC1, cv::Scalar(1000)));
  EXPECT_ERROR_MENTIONS(readPngPair(dir / "pair"), "depth.png", "320x240", "expected 640x480");
  cv::imwrite(dir / "pair/depth.png", cv::Mat(480, 640, CV_8UC1, cv::Scalar(100)));
  EXPECT_ERROR_MENTIONS(readPngPair(dir / "pair"), "depth.png", "16-bit");
  writeText(dir / "pair/depth.png", "\x89PNG broken");
  EXPECT_ERROR_MENTIONS(readPngPair(dir / "pair"), "depth.png", "decode");
  writeDepthPng(dir / "pair/depth.png", f.depth, 1000.0);
  cv::imwrite(dir / "pair/color.png", cv::Mat(480, 600, CV_8UC3));
  EXPECT_ERROR_MENTIONS(readPngPair(dir / "pair"), "color.png", "600x480");
}

TEST(Tum, ListParsingAndErrors) {
  TempDir dir;
  writeText(dir / "rgb.txt",
            "# color images\n# file: 'x.bag'\n# timestamp filename\n1305031102.175304 "
            "rgb/1305031102.175304.png\n\n1305031102.211214 rgb/1305031102.211214.png\n");
  const auto list = readTumList(dir / "rgb.txt");
  ASSERT_EQ(list.size(), 2u);
  EXPECT_DOUBLE_EQ(list[1].stamp_s, 1305031102.211214);
  EXPECT_EQ(list[0].path, "rgb/1305031102.175304.png");
  writeText(dir / "bad.txt", "# header\n1.0 a.png\nnot-a-number b.png\n");
  EXPECT_ERROR_MENTIONS(readTumList(dir / "bad.txt"), dir / "bad.txt:3");
}

TEST(Tum, AssociationIsNearestOneToOneWithinTolerance) {
  // rgb at 30 Hz, depth offset by a few ms and with one dropped and one stray frame.
  std::vector<StampedFile> rgb, depth;
  for (int i = 0; i < 10; ++i) rgb.push_back({i / 30.0, "r" + std::to_string(i)});
  for (int i = 0; i < 10; ++i)
    if (i != 4) depth.push_back({i / 30.0 + 0.004, "d" + std::to_string(i)});
  depth.push_back({5.0, "stray"});
  const auto pairs = associateByStamp(rgb, depth, 0.02);
  ASSERT_EQ(pairs.size(), 9u);
  for (const auto& p : pairs) {
    EXPECT_EQ(rgb[p.rgb].path.substr(1), depth[p.depth].path.substr(1));
    EXPECT_LE(std::abs(rgb[p.rgb].stamp_s - depth[p.depth].stamp_s), 0.02);
  }
  // Two depth frames near one rgb frame: only the closer one gets it.
  const auto two = associateByStamp({{1.0, "r"}}, {{1.010, "far"}, {1.003, "near"}}, 0.02);
  ASSERT_EQ(two.size(), 1u);
  EXPECT_EQ(two[0].depth, 1u);
}

TEST(Tum, WriterThenSourceRoundTrip) {
  TempDir dir;
  RgbdFrame f = demoFrame();
  {
    TumWriter w(dir / "seq");
    for (int i = 0; i < 3; ++i) {
      f.stamp_s = 100.0 + i / 30.0;
      w.add(f);
    }
    w.close();
  }
  ASSERT_TRUE(isTumFolder(dir / "seq"));
  auto src = openFrameSource(dir / "seq");
  EXPECT_EQ(src->size(), 3);
  EXPECT_NE(src->describe().find("camera_info.yaml"), std::string::npos);
  int n = 0;
  while (auto g = src->next()) {
    EXPECT_NEAR(g->stamp_s, 100.0 + n / 30.0, 1e-6);
    EXPECT_EQ(cv::norm(f.color, g->color, cv::NORM_INF), 0.0);
    // 5000 units per metre: 0.1 mm quantum
    EXPECT_NEAR(g->depth.at<float>(240, 320), f.depth.at<float>(240, 320), 1e-4 + 1e-6);
    ++n;
  }
  EXPECT_EQ(n, 3);
}

TEST(FrameSource, PcdFolderAndStampsFromNames) {
  TempDir dir;
  const RgbdFrame f = demoFrame();
  writePcd(dir / "frame_20121214T142255.814212.pcd", *frameToCloud(f));
  writePcd(dir / "frame_20121214T142256.068683.pcd", *frameToCloud(f));
  PcdFolderSource src(dir.path().string());
  EXPECT_EQ(src.size(), 2);
  auto a = src.next(), b = src.next();
  ASSERT_TRUE(a && b);
  EXPECT_FALSE(src.next());
  EXPECT_NEAR(b->stamp_s - a->stamp_s, 0.254471, 1e-5);
  EXPECT_NEAR(a->intrinsics.fx, 525.0, 0.5);
  EXPECT_NE(src.describe().find("estimated"), std::string::npos);
  EXPECT_FALSE(stampFromPcdFileName("cloud_001.pcd"));
  EXPECT_ERROR_MENTIONS(openFrameSource(dir / "nothing-here"), "nothing-here");
}

// vsgrasp_clouds alone (no bag reader registered, as in a build without
// VSGRASP_WITH_ROSBAG): a bag is a clear error; a topic only fits a bag.
TEST(FrameSource, BagWithoutReaderAndTopicOnOtherSourcesAreErrors) {
  TempDir dir;
  std::ofstream(dir / "x.bag") << "#ROSBAG V2.0\n";
  EXPECT_ERROR_MENTIONS(openFrameSource(dir / "x.bag"), "x.bag", "built without ROS bag support",
                        "VSGRASP_WITH_ROSBAG");
  writePcd(dir / "f.pcd", *frameToCloud(demoFrame()));
  FrameSourceOptions o;
  o.topic = "/camera/depth_registered/points";
  EXPECT_ERROR_MENTIONS(openFrameSource(dir / "f.pcd", o), "f.pcd", "/camera/depth_registered/points", "only ROS bags");
}

// ---- Real frames recorded by others (../shared/data), skipped when absent ----

TEST(SharedData, MilkCartoonIsOrganisedKinectFrame) {
  VSGRASP_REQUIRE_SHARED(path, "pcl/milk_cartoon_all_small_clorox.pcd");
  const PcdContents pcd = readOrganizedPcd(path);
  EXPECT_EQ(pcd.cloud->width, 640u);
  EXPECT_EQ(pcd.cloud->height, 480u);
  const IntrinsicsEstimate e = estimateIntrinsics(*pcd.cloud, path);
  EXPECT_GT(e.intrinsics.fx, 500.0);
  EXPECT_LT(e.intrinsics.fx, 600.0);
  EXPECT_NEAR(e.intrinsics.cx, 320.0, 10.0);
  const DepthStats s = depthStats(cloudToFrame(*pcd.cloud, e.intrinsics).depth);
  EXPECT_EQ(s.valid, 241407u);  // the README's count of finite points
  EXPECT_NEAR(s.min_m, 0.50, 0.01);
  EXPECT_NEAR(s.max_m, 2.06, 0.01);
}

TEST(SharedData, MosdLabelsAreRead) {
  VSGRASP_REQUIRE_SHARED(path, "mosd/learn33.pcd");
  const PcdContents pcd = readOrganizedPcd(path);
  ASSERT_EQ(pcd.labels.size(), pcd.cloud->size());
  std::set<std::uint32_t> labels(pcd.labels.begin(), pcd.labels.end());
  const std::set<std::uint32_t> expected = {0, 1, 20, 30, 40, 41, 50, 51, 60, 61};
  EXPECT_EQ(labels, expected);
  // label 0 marks the NaN points
  for (std::size_t i = 0; i < pcd.labels.size(); ++i)
    if (pcd.labels[i] == 0) {
      ASSERT_TRUE(std::isnan((*pcd.cloud)[i].z)) << i;
    }
}

TEST(SharedData, GrabberSequenceDepthTiffMatchesPcd) {
  VSGRASP_REQUIRE_SHARED(dir, "pcl/grabber_sequences");
  PcdFolderSource src(dir + "/pcd");
  EXPECT_EQ(src.size(), 3);
  auto f = src.next();
  ASSERT_TRUE(f);
  const cv::Mat tiff = cv::imread(dir + "/tiff/frame_20121214T142255.814212_depth.tiff", cv::IMREAD_UNCHANGED);
  ASSERT_EQ(tiff.type(), CV_16UC1);
  int compared = 0;
  for (int v = 0; v < 480; v += 7)
    for (int u = 0; u < 640; u += 7) {
      const float z = f->depth.at<float>(v, u);
      if (!std::isfinite(z) || tiff.at<std::uint16_t>(v, u) == 0) continue;
      EXPECT_NEAR(z, tiff.at<std::uint16_t>(v, u) * 0.001, 0.0011);
      ++compared;
    }
  EXPECT_GT(compared, 1000);
}
