#include <algorithm>
#include <cmath>
#include <random>

#include "../test_util.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/clouds/frame_source.h"
#include "vsgrasp/clouds/organise.h"
#include "vsgrasp/clouds/pcd_io.h"
#include "vsgrasp/clouds/synthetic_scene.h"

using namespace vsgrasp;
using vsgrasp::test::TempDir;

namespace {

RgbdFrame demoTableFrame() { return demoTableScene().render(defaultSyntheticIntrinsics(), demoCameraPose()); }

// The finite points of an organised cloud as a W x 1 list, in a shuffled
// order (an unorganised file promises no order).
Cloud finitePointList(const Cloud& organised, unsigned seed) {
  Cloud list;
  for (const PointT& p : organised)
    if (std::isfinite(p.z)) list.push_back(p);
  std::shuffle(list.begin(), list.end(), std::mt19937(seed));
  list.width = std::uint32_t(list.size());
  list.height = 1;
  return list;
}

PointT point(float x, float y, float z, std::uint8_t r = 0) {
  PointT p;
  p.x = x, p.y = y, p.z = z;
  p.r = r, p.g = p.b = 0, p.a = 255;
  return p;
}

}  // namespace

TEST(Organise, RoundTripGivesTheSameGrid) {
  RgbdFrame frame = demoTableFrame();
  // Holes, as a depth camera leaves them: random pixels and a block.
  std::mt19937 rng(5);
  for (int v = 0; v < frame.height(); ++v)
    for (int u = 0; u < frame.width(); ++u)
      if (rng() % 7 == 0 || (u > 100 && u < 180 && v > 300 && v < 360)) frame.depth.at<float>(v, u) = NAN;
  const Cloud::Ptr grid = frameToCloud(frame);
  const Cloud list = finitePointList(*grid, 7);
  ASSERT_GT(list.size(), 100000u);
  ASSERT_LT(list.size(), grid->size());  // the scene has holes: the mask matters
  const OrganisedCloud back = organiseCloud(list, frame.intrinsics);
  ASSERT_EQ(back.cloud->width, grid->width);
  ASSERT_EQ(back.cloud->height, grid->height);
  EXPECT_EQ(back.stats.input, list.size());
  EXPECT_EQ(back.stats.placed, list.size());
  EXPECT_EQ(back.stats.dropped(), 0u);
  std::size_t mismatched = 0;
  for (std::size_t i = 0; i < grid->size(); ++i) {
    const PointT &a = (*grid)[i], &b = (*back.cloud)[i];
    if (std::isfinite(a.z) != std::isfinite(b.z)) {
      ++mismatched;
      continue;
    }
    if (!std::isfinite(a.z)) {
      EXPECT_EQ(back.source_index[i], -1);
      EXPECT_EQ(int(b.r) + b.g + b.b, 0) << "an empty pixel is black";
      continue;
    }
    EXPECT_FLOAT_EQ(a.x, b.x);
    EXPECT_FLOAT_EQ(a.y, b.y);
    EXPECT_FLOAT_EQ(a.z, b.z);
    EXPECT_EQ(a.rgba, b.rgba);
  }
  EXPECT_EQ(mismatched, 0u);
}

TEST(Organise, CollisionsKeepTheNearestPoint) {
  PinholeIntrinsics k = kinectDefaultIntrinsics();
  Cloud list;
  // Three points on the ray through pixel (319.5 + 52.5, 239.5) ~ (372, 240):
  // the nearest wins whatever the order.
  list.push_back(point(0.2f, 0.0f, 2.0f, 1));
  list.push_back(point(0.1f, 0.0f, 1.0f, 2));
  list.push_back(point(0.3f, 0.0f, 3.0f, 3));
  list.push_back(point(NAN, 0.0f, 1.0f));    // invalid
  list.push_back(point(0.0f, 0.0f, 0.0f));   // z <= 0
  list.push_back(point(0.0f, 0.0f, -1.0f));  // behind the camera
  list.push_back(point(5.0f, 0.0f, 1.0f));   // u = 2945: outside
  list.push_back(point(0.0f, -1.0f, 1.0f));  // v = -285: outside
  list.width = std::uint32_t(list.size());
  list.height = 1;
  const OrganisedCloud o = organiseCloud(list, k);
  EXPECT_EQ(o.stats.placed, 1u);
  EXPECT_EQ(o.stats.collisions, 2u);
  EXPECT_EQ(o.stats.dropped_invalid, 3u);
  EXPECT_EQ(o.stats.dropped_outside, 2u);
  const int u = int(std::lround(525.0 * 0.1 + 319.5)), v = int(std::lround(239.5));
  const std::size_t j = std::size_t(v * 640 + u);
  EXPECT_EQ(o.source_index[j], 1);
  EXPECT_FLOAT_EQ((*o.cloud)[j].z, 1.0f);
  EXPECT_EQ((*o.cloud)[j].r, 2);
  std::size_t finite = 0;
  for (const PointT& p : *o.cloud) finite += std::isfinite(p.z);
  EXPECT_EQ(finite, 1u);
}

TEST(Organise, SpecParsing) {
  const PinholeIntrinsics k = parsePinholeSpec("kinect");
  EXPECT_EQ(k.width, 640);
  EXPECT_EQ(k.height, 480);
  EXPECT_DOUBLE_EQ(k.fx, 525.0);
  EXPECT_DOUBLE_EQ(k.cx, 319.5);
  const PinholeIntrinsics g = parsePinholeSpec("570.3,571.5,320,240.25,640,480");
  EXPECT_DOUBLE_EQ(g.fy, 571.5);
  EXPECT_DOUBLE_EQ(g.cy, 240.25);
  EXPECT_ERROR_MENTIONS(parsePinholeSpec("525,525,319.5,239.5,640"), "--organise", "525,525,319.5,239.5,640",
                        "5 values");
  EXPECT_ERROR_MENTIONS(parsePinholeSpec("525,525,319.5,239.5,640,480,1"), "7 values");
  EXPECT_ERROR_MENTIONS(parsePinholeSpec("525,abc,319.5,239.5,640,480"), "fy 'abc' is not a number");
  EXPECT_ERROR_MENTIONS(parsePinholeSpec("525,525,319.5,239.5,640,"), "H '' is not a number");
  EXPECT_ERROR_MENTIONS(parsePinholeSpec("525x,525,319.5,239.5,640,480"), "fx '525x'");
  EXPECT_ERROR_MENTIONS(parsePinholeSpec("nan,525,319.5,239.5,640,480"), "fx 'nan'");
  EXPECT_ERROR_MENTIONS(parsePinholeSpec("-525,525,319.5,239.5,640,480"), "positive");
  EXPECT_ERROR_MENTIONS(parsePinholeSpec("525,0,319.5,239.5,640,480"), "positive");
  EXPECT_ERROR_MENTIONS(parsePinholeSpec("525,525,319.5,239.5,0,480"), "W must be an integer in [1, 16384]");
  EXPECT_ERROR_MENTIONS(parsePinholeSpec("525,525,319.5,239.5,640,480.5"), "H must be");
  EXPECT_ERROR_MENTIONS(parsePinholeSpec("525,525,319.5,239.5,640,100000"), "H must be");
  EXPECT_ERROR_MENTIONS(parsePinholeSpec("Kinect"), "1 values");
}

// An unorganised PCD file: rejected with the way out; with the intrinsics,
// the frame source gives the original frame back.
TEST(Organise, FrameSourceReprojectsUnorganisedFiles) {
  TempDir dir;
  const RgbdFrame frame = demoTableFrame();
  writePcd(dir / "list.pcd", finitePointList(*frameToCloud(frame), 3));
  EXPECT_ERROR_MENTIONS(readOrganizedPcd(dir / "list.pcd"), "list.pcd", "unorganised", "--organise kinect");
  EXPECT_ERROR_MENTIONS(openFrameSource(dir / "list.pcd")->next(), "--organise kinect");
  FrameSourceOptions opt;
  opt.organise = frame.intrinsics;
  std::size_t reported = 0;
  opt.on_organise = [&](const std::string& file, const OrganiseStats& s) {
    EXPECT_EQ(file, dir / "list.pcd");
    EXPECT_EQ(s.dropped(), 0u);
    reported = s.placed;
  };
  auto src = openFrameSource(dir / "list.pcd", opt);
  const auto back = src->next();
  ASSERT_TRUE(back);
  EXPECT_GT(reported, 100000u);
  EXPECT_EQ(back->intrinsics.fx, frame.intrinsics.fx);
  EXPECT_EQ(back->intrinsics.cy, frame.intrinsics.cy);
  ASSERT_EQ(back->depth.size(), frame.depth.size());
  int differ = 0;
  for (int v = 0; v < frame.height(); ++v)
    for (int u = 0; u < frame.width(); ++u) {
      const float a = frame.depth.at<float>(v, u), b = back->depth.at<float>(v, u);
      differ += std::isfinite(a) != std::isfinite(b) || (std::isfinite(a) && std::abs(a - b) > 1e-6f);
      if (std::isfinite(a)) differ += frame.color.at<cv::Vec3b>(v, u) != back->color.at<cv::Vec3b>(v, u);
    }
  EXPECT_EQ(differ, 0);
  // Organised files are read as they are, the option notwithstanding.
  writePcd(dir / "grid.pcd", *frameToCloud(frame));
  reported = 0;
  EXPECT_TRUE(openFrameSource(dir / "grid.pcd", opt)->next());
  EXPECT_EQ(reported, 0u);
}
