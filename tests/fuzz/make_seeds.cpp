// Writes the seed corpora of tests/fuzz/corpus/ that are binary or generated:
// small valid files made by the project's own writers (and PCL's, for the PCD
// encodings our writer does not use). Run once when a format changes:
//   build/bin/make_fuzz_seeds tests/fuzz/corpus
// Hand-written seeds (configs, results.json) are copied by scripts/fuzz.sh's
// neighbours in the corpus folders themselves; see tests/fuzz/README.md.
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>

#include "vsgrasp/clouds/image_io.h"
#include "vsgrasp/clouds/pcd_io.h"
#include "vsgrasp/perception/reference_database.h"

#ifdef VSGRASP_WITH_ROSBAG
#include <rosbag/bag.h>

#include "vsgrasp/rosbag/bag_frame_source.h"
#include "vsgrasp/rosbag/frame_messages.h"
#endif

namespace fs = std::filesystem;
using namespace vsgrasp;

namespace {

template <typename P>
pcl::PointCloud<P> smallCloud(int w, int h) {
  pcl::PointCloud<P> c(w, h);
  for (std::size_t i = 0; i < c.size(); ++i) {
    c[i].x = 0.01f * float(i % w);
    c[i].y = 0.01f * float(i / w);
    c[i].z = i == 1 ? std::numeric_limits<float>::quiet_NaN() : 1.0f + 0.001f * float(i);
    if constexpr (pcl::traits::has_color_v<P>) c[i].rgba = 0xff000000u | std::uint32_t(i * 0x010203u);
    if constexpr (pcl::traits::has_label_v<P>) c[i].label = std::uint32_t(i % 3) * 10;
  }
  return c;
}

template <typename P>
void allEncodings(const fs::path& dir, const std::string& stem, const pcl::PointCloud<P>& c) {
  pcl::PCDWriter w;
  w.writeASCII((dir / (stem + "_ascii.pcd")).string(), c);
  w.writeBinary((dir / (stem + "_binary.pcd")).string(), c);
  w.writeBinaryCompressed((dir / (stem + "_compressed.pcd")).string(), c);
}

void pcdSeeds(const fs::path& dir) {
  fs::create_directories(dir);
  allEncodings(dir, "xyzrgba_4x3", smallCloud<pcl::PointXYZRGBA>(4, 3));
  allEncodings(dir, "xyz_5x1", smallCloud<pcl::PointXYZ>(5, 1));
  allEncodings(dir, "xyzrgbl_3x2", smallCloud<pcl::PointXYZRGBL>(3, 2));
  allEncodings(dir, "xyzrgbnormal_2x2", smallCloud<pcl::PointXYZRGBNormal>(2, 2));
}

void refdbSeeds(const fs::path& dir) {
  fs::create_directories(dir);
  ReferenceDatabase db;
  db.object = "mug";
  for (int r = 0; r < 2; ++r) {
    Reference ref;
    ref.source = "frame" + std::to_string(r) + ".pcd";
    ref.roi_size_px = cv::Size(40, 30);
    ref.width_m = 0.08f, ref.height_m = 0.1f;
    ref.stamp_s = 1.5 * r;
    ref.features.region = cv::Rect(10, 20, 40, 30);
    for (int k = 0; k < 3; ++k)
      ref.features.keypoints.emplace_back(cv::Point2f(12.f + k, 25.f + k), 8.f, 45.f, 0.5f, 1);
    ref.features.descriptors = cv::Mat(3, 8, CV_32F, cv::Scalar(0.25));
    db.references.push_back(ref);
  }
  db.save((dir / "mug_v1.db").string(), 1);
  db.references[1].object = "bottle";
  db.save((dir / "two_objects_v2.db").string());
  db.references[0].features = FeatureSet{};  // no keypoints, no descriptors
  db.references[0].features.region = cv::Rect(0, 0, 1, 1);
  db.save((dir / "empty_features_v2.db").string());
}

void cameraInfoSeed(const fs::path& yaml_dir) {
  fs::create_directories(yaml_dir);
  PinholeIntrinsics k;
  k.width = 640, k.height = 480, k.fx = 525, k.fy = 525, k.cx = 319.5, k.cy = 239.5;
  const fs::path tmp = yaml_dir / ".camera_info.tmp.yaml";
  writeCameraInfo(tmp.string(), k);
  // fuzz_yaml: first byte 11 picks readCameraInfo.
  std::ifstream in(tmp);
  const std::string text((std::istreambuf_iterator<char>(in)), {});
  std::ofstream(yaml_dir / "11_camera_info.yaml", std::ios::binary) << char(11) << text;
  fs::remove(tmp);
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), {});
}

// A small frame: depth z0 + 1 cm per pixel of u + v, missing where (u + v) % hole_every
// is 0; colour (du * u, dv * v, blue) in BGR.
struct Pattern {
  int width, height;
  double focal_px;
  int hole_every;
  float z0_m;
  int du, dv;
  std::uint8_t blue;
};
RgbdFrame patternFrame(const Pattern& p) {
  PinholeIntrinsics k;
  k.width = p.width, k.height = p.height, k.fx = k.fy = p.focal_px;
  k.cx = (p.width - 1) / 2.0, k.cy = (p.height - 1) / 2.0;
  RgbdFrame f = makeEmptyFrame(k);
  for (int v = 0; v < k.height; ++v)
    for (int u = 0; u < k.width; ++u) {
      if ((u + v) % p.hole_every) f.depth.at<float>(v, u) = p.z0_m + 0.01f * float(u + v);
      f.color.at<cv::Vec3b>(v, u) = cv::Vec3b(std::uint8_t(p.du * u), std::uint8_t(p.dv * v), p.blue);
    }
  return f;
}

// fuzz_pngpair: camera_info.yaml, depth.png, color.png of an 8 x 6 frame in one input.
void pngPairSeeds(const fs::path& dir) {
  fs::create_directories(dir);
  const RgbdFrame f = patternFrame({8, 6, 10, 5, 0.5f, 20, 30, 200});
  const fs::path tmp = dir / ".pair.tmp";
  writePngPair(tmp.string(), f);
  const std::string sep = "\n--vsgrasp-part--\n";
  const std::string info = slurp(tmp / "camera_info.yaml"), depth = slurp(tmp / "depth.png");
  std::ofstream(dir / "pair_8x6.bin", std::ios::binary) << info << sep << depth << sep << slurp(tmp / "color.png");
  std::ofstream(dir / "pair_8x6_no_color.bin", std::ios::binary) << info << sep << depth;
  fs::remove_all(tmp);
}

#ifdef VSGRASP_WITH_ROSBAG
RgbdFrame smallFrame(double stamp) {
  RgbdFrame f = patternFrame({4, 3, 5, 4, 0.6f, 40, 60, 90});
  f.stamp_s = stamp;
  return f;
}

// fuzz_bag: a selector byte (topic argument, see fuzz_bag.cpp), then the bag.
void writeBagSeed(const fs::path& bag, char selector, const fs::path& seed) {
  std::ofstream(seed, std::ios::binary) << selector << slurp(bag);
  fs::remove(bag);
}

void bagSeeds(const fs::path& dir) {
  fs::create_directories(dir);
  const fs::path tmp = dir / ".seed.bag";
  {  // two organised PointCloud2 frames + CameraInfo, by the project's writer
    BagCloudWriter w(tmp.string());
    w.add(smallFrame(1.0));
    w.add(smallFrame(1.1));
    w.close();
  }
  writeBagSeed(tmp, 0, dir / "cloud_2_frames.bin");
  // Colour + depth Image pairs + CameraInfo, uncompressed and in LZ4 chunks.
  for (const auto& [compression, name] : {std::pair{rosbag::compression::Uncompressed, "images_2_frames.bin"},
                                          std::pair{rosbag::compression::LZ4, "images_lz4.bin"}}) {
    rosbag::Bag bag;
    bag.setCompression(compression);
    bag.open(tmp.string(), rosbag::bagmode::Write);
    for (double t : {1.0, 1.1}) {
      const RgbdFrame f = smallFrame(t);
      sensor_msgs::Image colour, depth;
      frameToImages(f, "camera_color_optical_frame", colour, depth);
      const sensor_msgs::CameraInfo info = cameraInfoOf(f.intrinsics, colour.header);
      bag.write("/camera/color/image_raw", colour.header.stamp, colour);
      bag.write("/camera/aligned_depth_to_color/image_raw", depth.header.stamp, depth);
      bag.write("/camera/color/camera_info", info.header.stamp, info);
    }
    bag.close();
    writeBagSeed(tmp, 1, dir / name);
  }
}
#endif

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: make_fuzz_seeds CORPUS_DIR (tests/fuzz/corpus)\n");
    return 2;
  }
  const fs::path root(argv[1]);
  pcdSeeds(root / "pcd");
  refdbSeeds(root / "refdb");
  cameraInfoSeed(root / "yaml");
  pngPairSeeds(root / "pngpair");
#ifdef VSGRASP_WITH_ROSBAG
  bagSeeds(root / "bag");
#endif
  std::printf("wrote seeds under %s\n", root.string().c_str());
  return 0;
}
