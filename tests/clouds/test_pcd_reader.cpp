// The PCD reader (clouds/src/pcd_io.cpp) against PCL's writer in its three
// encodings and PCL's reader on real files, and mutated headers and data
// (issue 18: each is a named error, never a crash, a hang or gigabytes).
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>

#include "../test_util.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/clouds/pcd_io.h"

using namespace vsgrasp;
using vsgrasp::test::TempDir;
namespace fs = std::filesystem;

namespace {

// An organised 7 x 5 cloud with NaN holes, colours, alpha and labels.
template <typename P>
pcl::PointCloud<P> sampleCloud() {
  pcl::PointCloud<P> c(7, 5);
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-2, 2);
  for (std::size_t i = 0; i < c.size(); ++i) {
    P& p = c[i];
    p.x = u(rng), p.y = u(rng), p.z = i % 6 == 0 ? std::numeric_limits<float>::quiet_NaN() : 1 + u(rng);
    if constexpr (pcl::traits::has_color_v<P>) p.rgba = std::uint32_t(rng());
    if constexpr (pcl::traits::has_label_v<P>) p.label = std::uint32_t(i * 10);
  }
  c.sensor_origin_ = Eigen::Vector4f(0.1f, -0.2f, 0.3f, 0);
  c.sensor_orientation_ = Eigen::Quaternionf(0.5f, 0.5f, -0.5f, 0.5f);
  return c;
}

bool same(float a, float b) { return (std::isnan(a) && std::isnan(b)) || a == b; }

template <typename P>
void expectReadsAsWritten(const std::string& path, const pcl::PointCloud<P>& c) {
  const PcdContents r = readPcd(path);
  ASSERT_EQ(r.cloud->width, c.width) << path;
  ASSERT_EQ(r.cloud->height, c.height) << path;
  for (std::size_t i = 0; i < c.size(); ++i) {
    const PointT& p = (*r.cloud)[i];
    ASSERT_TRUE(same(p.x, c[i].x) && same(p.y, c[i].y) && same(p.z, c[i].z)) << path << " point " << i;
    if constexpr (pcl::traits::has_color_v<P>) {
      // PointXYZRGB has no alpha of its own: PCL writes rgb as F 4 of the same bits.
      ASSERT_EQ(p.rgba & 0xffffffu, c[i].rgba & 0xffffffu) << path << " point " << i;
    } else {
      ASSERT_EQ(p.a, 255) << path;
    }
    if constexpr (pcl::traits::has_label_v<P>) {
      ASSERT_EQ(r.labels.at(i), c[i].label) << path;
    }
  }
  EXPECT_TRUE(r.cloud->sensor_origin_.isApprox(c.sensor_origin_)) << path;
  EXPECT_TRUE(r.cloud->sensor_orientation_.isApprox(c.sensor_orientation_)) << path;
}

template <typename P>
void roundTripAllEncodings(const TempDir& dir, const std::string& stem) {
  const auto c = sampleCloud<P>();
  pcl::PCDWriter w;
  ASSERT_EQ(w.writeASCII(dir / (stem + "_ascii.pcd"), c), 0);
  ASSERT_EQ(w.writeBinary(dir / (stem + "_binary.pcd"), c), 0);
  ASSERT_EQ(w.writeBinaryCompressed(dir / (stem + "_compressed.pcd"), c), 0);
  for (const char* enc : {"_ascii.pcd", "_binary.pcd", "_compressed.pcd"}) expectReadsAsWritten(dir / (stem + enc), c);
}

// A small valid PCD header with one field line replaced.
std::string header(const std::string& data, std::uint64_t width = 2, std::uint64_t height = 1, std::uint64_t points = 2,
                   const std::string& size = "4 4 4", const std::string& type = "F F F",
                   const std::string& count = "1 1 1") {
  return "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE " + size + "\nTYPE " + type + "\nCOUNT " + count + "\nWIDTH " +
         std::to_string(width) + "\nHEIGHT " + std::to_string(height) + "\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " +
         std::to_string(points) + "\nDATA " + data + "\n";
}

std::string binaryPoints(int n) {
  std::string b(std::size_t(n) * 12, '\0');
  for (int i = 0; i < n * 3; ++i) {
    const float v = float(i);
    std::memcpy(&b[std::size_t(i) * 4], &v, 4);
  }
  return b;
}

std::string u32pair(std::uint32_t a, std::uint32_t b) {
  std::string s(8, '\0');
  std::memcpy(&s[0], &a, 4);
  std::memcpy(&s[4], &b, 4);
  return s;
}

}  // namespace

TEST(PcdReader, ReadsWhatPclWritesInEveryEncoding) {
  TempDir dir;
  roundTripAllEncodings<pcl::PointXYZRGBA>(dir, "xyzrgba");
  roundTripAllEncodings<pcl::PointXYZRGB>(dir, "xyzrgb");
  roundTripAllEncodings<pcl::PointXYZ>(dir, "xyz");
  roundTripAllEncodings<pcl::PointXYZRGBL>(dir, "xyzrgbl");
  roundTripAllEncodings<pcl::PointXYZRGBNormal>(dir, "xyzrgbnormal");  // extra fields and padding
}

TEST(PcdReader, InMemoryEntryPointNamesTheGivenName) {
  EXPECT_ERROR_MENTIONS(parsePcd("", "mem.pcd"), "mem.pcd", "empty");
  const PcdContents r = parsePcd(header("binary") + binaryPoints(2), "mem.pcd");
  ASSERT_EQ(r.cloud->size(), 2u);
  EXPECT_EQ((*r.cloud)[1].z, 5.0f);
}

// Issue 18: header numbers that disagree with each other or with the data
// crashed `vsgrasp info` (SIGSEGV) or ended in std::bad_alloc; each is now an
// error naming the file and the field, found before anything is allocated.
TEST(PcdReader, HeaderNumbersThatDisagreeAreNamedErrors) {
  const std::string asc = "1 2 3\n4 5 6\n";
  const std::string bin = binaryPoints(2);
  struct Case {
    std::string bytes;
    std::vector<std::string> needles;
  };
  const std::vector<Case> cases = {
      {header("ascii", 4000000000u, 1, 4000000000u) + asc, {"truncated", "POINTS 4000000000"}},
      {header("binary", 4000000000u, 1, 4000000000u) + bin, {"truncated", "POINTS 4000000000"}},
      {header("binary_compressed", 4000000000u, 1, 4000000000u) + u32pair(10, 48) + "0123456789",
       {"uncompressed size 48", "POINTS"}},
      {header("binary", 2, 2000000000u, 4000000000u) + bin, {"truncated"}},
      {header("ascii", 2, 1, 4000000000u) + asc, {"POINTS", "WIDTH x HEIGHT"}},
      {header("ascii", 65536, 65536, 4294967296u) + asc, {"POINTS", "4294967296", "0..4294967295"}},
      {header("binary", 2, 1, 1) + bin, {"POINTS: 1 is not WIDTH x HEIGHT = 2 x 1"}},
      {header("ascii", 4000000000u, 1, 4000000000u, "4 4 4", "F F F", "1 1 4000000000") + asc,
       {"SIZE x COUNT", "too large"}},
      {header("ascii", 2, 1, 2, "4 4 4000000000") + asc, {"SIZE", "field 'z'", "size 4000000000"}},
      {header("ascii", 2, 1, 2, "4 4 0") + asc, {"SIZE", "size 0"}},
      {header("ascii", 2, 1, 2, "4 4 3") + asc, {"SIZE", "size 3"}},
      {header("ascii", 2, 1, 2, "4 4") + asc, {"SIZE", "2 values for 3 FIELDS"}},
      {header("ascii", 2, 1, 2, "4 4 4", "F F Q") + asc, {"TYPE", "'Q'"}},
      {header("ascii", 2, 1, 2, "4 4 2", "F F F") + asc, {"TYPE", "F 2"}},
      {header("ascii", 2, 1, 2, "4 4 8", "F F I") + asc, {"field 'z'", "F 4"}},
      {header("ascii", 2, 1, 2, "4 4 4", "F F F", "1 1 0") + asc, {"COUNT", "count 0"}},
      {header("ascii", 2, 1, 2, "4 4 4", "F F F", "1 1 2") + asc, {"field 'z'", "COUNT 1"}},
      {header("ascii") + "1 2 3\n4 5           \n", {"data line 13", "2 values, expected 3"}},
      {header("ascii") + "1 2 3\n", {"truncated", "POINTS 2"}},
      {header("ascii") + "1 2 3\n\n\n\n\n\n\n\n", {"truncated", "1 points of ascii data, POINTS 2"}},
      {header("ascii") + "1 2 3\n4 5 6\n7 8 9\n", {"data line 14", "more points than POINTS 2"}},
      {header("ascii") + "1 2 3\na b c\n", {"data line 13", "field 'x'", "'a'"}},
      {header("ascii") + "1 2 3\n1e99 0 0\n", {"data line 13", "'1e99'"}},
      {header("binary") + bin.substr(0, 20), {"truncated", "expected at least"}},
      {header("binary_compressed") + u32pair(100, 24) + "abc", {"truncated", "compressed size 100"}},
      {header("binary_compressed") + u32pair(4000000000u, 24) + "abc", {"truncated", "compressed size 4000000000"}},
      {header("binary_compressed") + u32pair(3, 4000000000u) + "abc", {"uncompressed size 4000000000"}},
      {header("binary_compressed") + u32pair(3, 4) + "abc", {"uncompressed size 4", "24"}},
      {header("binary_compressed") + u32pair(3, 24) +
           "\x1f"
           "ab",
       {"LZF"}},
      {header("binary_compressed") + "\x01\x02", {"truncated", "no compressed data"}},
      {"# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nHEIGHT 1\nDATA ascii\n" + asc,
       {"POINTS", "missing"}},
      {"# .PCD v0.7\nWIDTH -5\n", {"line 2", "WIDTH", "'-5'"}},
      {"# .PCD v0.7\nWIDTH 2\nWIDTH 2\n", {"line 3", "WIDTH", "twice"}},
      {"# .PCD v0.7\nSIZE 4\n", {"SIZE", "before FIELDS"}},
      {"# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nBOGUS 1\n", {"line 4", "'BOGUS'", "keyword"}},
      {"# .PCD v0.7\nVERSION 0.7\nFIELDS x x z\n", {"FIELDS", "'x' named twice"}},
      {"# .PCD v0.7\nVERSION 0.7\nVIEWPOINT 0 0 0 1 0 0 nan\n", {"VIEWPOINT", "'nan'"}},
      {"# .PCD v0.7\nVERSION 0.7\nDATA foo\n", {"DATA", "'foo'"}},
      {"# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\n", {"no DATA line"}},
      {"this is not a point cloud\n", {"not a PCD file"}},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.bytes.substr(0, 400));
    try {
      parsePcd(c.bytes, "m.pcd");
      ADD_FAILURE() << "no error";
    } catch (const Error& e) {
      const std::string what = e.what();
      EXPECT_EQ(what.rfind("m.pcd: ", 0), 0u) << what;
      for (const std::string& n : c.needles) EXPECT_NE(what.find(n), std::string::npos) << what << " lacks " << n;
    }
  }
}

// The same as files, through `readPcd` as `vsgrasp info` calls it.
TEST(PcdReader, MutatedFileNamesThePath) {
  TempDir dir;
  std::ofstream(dir / "huge.pcd", std::ios::binary) << header("binary", 4000000000u, 1, 4000000000u) + binaryPoints(2);
  EXPECT_ERROR_MENTIONS(readPcd(dir / "huge.pcd"), dir / "huge.pcd", "truncated", "POINTS 4000000000");
}

// Our reader and PCL's agree, point for point, on real files.
TEST(SharedData, PcdReaderAgreesWithPcl) {
  VSGRASP_REQUIRE_SHARED(root, "mosd");
  std::vector<std::string> files;
  for (const char* rel : {"mosd/learn0.pcd", "mosd/learn33.pcd", "pcl/milk_cartoon_all_small_clorox.pcd",
                          "pcl/grabber_sequences/pcd/frame_20121214T142255.814212.pcd"}) {
    const std::string p = vsgrasp::test::sharedData(rel);
    if (!p.empty()) files.push_back(p);
  }
  for (const std::string& path : files) {
    pcl::PointCloud<pcl::PointXYZRGBA> theirs;
    ASSERT_EQ(pcl::io::loadPCDFile(path, theirs), 0) << path;
    const PcdContents ours = readPcd(path);
    ASSERT_EQ(ours.cloud->size(), theirs.size()) << path;
    ASSERT_EQ(ours.cloud->width, theirs.width);
    for (std::size_t i = 0; i < theirs.size(); ++i) {
      const PointT &a = (*ours.cloud)[i], &b = theirs[i];
      ASSERT_TRUE(same(a.x, b.x) && same(a.y, b.y) && same(a.z, b.z)) << path << " " << i;
      ASSERT_EQ(a.rgba, b.rgba) << path << " " << i;
    }
    EXPECT_TRUE(ours.cloud->sensor_orientation_.isApprox(theirs.sensor_orientation_)) << path;
    EXPECT_EQ(ours.cloud->is_dense, theirs.is_dense) << path;
  }
}
