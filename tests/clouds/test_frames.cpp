#include <cmath>
#include <random>

#include "../test_util.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/clouds/intrinsics_estimation.h"
#include "vsgrasp/clouds/organized_cloud.h"
#include "vsgrasp/clouds/synthetic_scene.h"

using namespace vsgrasp;

namespace {

// A frame with random depth, holes and colours: nothing about it is special.
RgbdFrame randomFrame(unsigned seed, int w = 64, int h = 48) {
  PinholeIntrinsics k;
  k.width = w;
  k.height = h;
  k.fx = 80.0;
  k.fy = 82.0;
  k.cx = w / 2.0 - 0.5;
  k.cy = h / 2.0 + 1.25;
  RgbdFrame f = makeEmptyFrame(k);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> z(0.4f, 3.0f);
  std::uniform_int_distribution<int> c(0, 255);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      f.depth.at<float>(v, u) = (rng() % 5 == 0) ? NAN : z(rng);
      f.color.at<cv::Vec3b>(v, u) = cv::Vec3b(c(rng), c(rng), c(rng));
    }
  f.stamp_s = 1355492575.814212;
  f.T_base_camera =
      Eigen::Translation3d(0.1, -0.2, 0.55) * Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized());
  return f;
}

bool sameDepth(const cv::Mat& a, const cv::Mat& b) {
  for (int v = 0; v < a.rows; ++v)
    for (int u = 0; u < a.cols; ++u) {
      const float x = a.at<float>(v, u), y = b.at<float>(v, u);
      if (std::isnan(x) != std::isnan(y) || (!std::isnan(x) && x != y)) return false;
    }
  return true;
}

}  // namespace

TEST(FrameCloud, RoundTripIsExact) {
  const RgbdFrame f = randomFrame(1);
  const Cloud::Ptr cloud = frameToCloud(f);
  ASSERT_TRUE(cloud->isOrganized());
  EXPECT_EQ(cloud->width, 64u);
  EXPECT_EQ(cloud->height, 48u);
  EXPECT_FALSE(cloud->is_dense);
  const RgbdFrame back = cloudToFrame(*cloud, f.intrinsics);
  EXPECT_TRUE(sameDepth(f.depth, back.depth));
  EXPECT_EQ(cv::norm(f.color, back.color, cv::NORM_INF), 0.0);
  EXPECT_NEAR(back.stamp_s, f.stamp_s, 1e-6);
  EXPECT_TRUE(back.T_base_camera.isApprox(f.T_base_camera, 1e-6));
}

TEST(FrameCloud, PointsBackprojectThroughIntrinsics) {
  const RgbdFrame f = randomFrame(2);
  const Cloud::Ptr cloud = frameToCloud(f);
  int checked = 0;
  for (int v = 0; v < f.height(); ++v)
    for (int u = 0; u < f.width(); ++u) {
      const PointT& p = (*cloud)[pixelToIndex(u, v, f.width())];
      const float z = f.depth.at<float>(v, u);
      if (std::isnan(z)) {
        EXPECT_TRUE(std::isnan(p.x) && std::isnan(p.y) && std::isnan(p.z));
        continue;
      }
      const Eigen::Vector2d px = f.intrinsics.project(p.getVector3fMap().cast<double>());
      EXPECT_NEAR(px.x(), u, 1e-3);
      EXPECT_NEAR(px.y(), v, 1e-3);
      ++checked;
    }
  EXPECT_GT(checked, 64 * 48 / 2);
}

TEST(FrameCloud, PixelIndexMappingAndMasks) {
  for (int i : {0, 1, 63, 64, 1000, 64 * 48 - 1}) {
    const cv::Point p = indexToPixel(i, 64);
    EXPECT_EQ(pixelToIndex(p.x, p.y, 64), i);
  }
  const std::vector<int> idx = {3, 70, 71, 500, 3071};
  const cv::Mat mask = indicesToMask(idx, 64, 48);
  EXPECT_EQ(cv::countNonZero(mask), 5);
  EXPECT_EQ(mask.at<uchar>(1, 6), 255);  // index 70 = (u 6, v 1)
  EXPECT_EQ(maskToIndices(mask), idx);
}

TEST(FrameCloud, RejectsInconsistentFrames) {
  RgbdFrame f = randomFrame(3);
  f.color = cv::Mat(10, 10, CV_8UC3);
  EXPECT_ERROR_MENTIONS(frameToCloud(f), "colour is 10x10");
  f = randomFrame(3);
  f.depth.convertTo(f.depth, CV_16U);
  EXPECT_ERROR_MENTIONS(frameToCloud(f), "CV_32FC1");
  f = randomFrame(3);
  f.intrinsics.fx = -1;
  EXPECT_ERROR_MENTIONS(frameToCloud(f), "focal");
}

TEST(FrameCloud, UnorganisedCloudIsRejected) {
  Cloud flat;
  flat.resize(100);  // width 100, height 1
  PinholeIntrinsics k = randomFrame(4).intrinsics;
  EXPECT_ERROR_MENTIONS(cloudToFrame(flat, k, "flat.pcd"), "flat.pcd", "organised");
  EXPECT_ERROR_MENTIONS(estimateIntrinsics(flat, "flat.pcd"), "flat.pcd", "organised");
}

TEST(Intrinsics, RecoveredFromSyntheticGrid) {
  PinholeIntrinsics k;
  k.width = 320;
  k.height = 240;
  k.fx = 287.3;
  k.fy = 291.9;
  k.cx = 161.7;
  k.cy = 118.2;
  SyntheticScene s;
  s.planes.push_back({{0, 0, 0}, {0, 0, 1}, {}});
  s.cylinders.push_back({{0.6, 0.05, 0.0}, {0, 0, 1}, 0.04, 0.2, {}});
  RgbdFrame f = s.render(k, lookAt({-0.1, 0, 0.6}, {0.6, 0, 0}), 3.0);
  const IntrinsicsEstimate e = estimateIntrinsics(*frameToCloud(f));
  EXPECT_NEAR(e.intrinsics.fx, k.fx, 0.005 * k.fx);
  EXPECT_NEAR(e.intrinsics.fy, k.fy, 0.005 * k.fy);
  EXPECT_NEAR(e.intrinsics.cx, k.cx, 0.005 * k.cx);
  EXPECT_NEAR(e.intrinsics.cy, k.cy, 0.005 * k.cy);
  EXPECT_LT(e.rms_u_px, 0.01);
  EXPECT_GT(e.points_used, 1000u);
}

TEST(Intrinsics, TooFewPointsIsAnError) {
  RgbdFrame f = makeEmptyFrame(defaultSyntheticIntrinsics());
  for (int v = 0; v < f.height(); ++v) f.depth.at<float>(v, 10) = 1.0f;  // one column only
  EXPECT_ERROR_MENTIONS(estimateIntrinsics(*frameToCloud(f), "one-column"), "one-column", "too few");
}

TEST(SyntheticScene, PlaneDepthIsExact) {
  // A wall 1.5 m in front of a camera looking straight at it: every pixel reads 1.5 m.
  SyntheticScene s;
  s.planes.push_back({{1.5, 0, 0}, {-1, 0, 0}, {}});
  const RgbdFrame f = s.render(defaultSyntheticIntrinsics(), lookAt({0, 0, 0.5}, {1, 0, 0.5}));
  const DepthStats st = depthStats(f.depth);
  EXPECT_EQ(st.valid_fraction, 1.0);
  EXPECT_NEAR(st.min_m, 1.5, 1e-6);
  EXPECT_NEAR(st.max_m, 1.5, 1e-6);
}

TEST(SyntheticScene, CylinderSilhouetteMatchesProjection) {
  // A cylinder of radius r at distance D seen side-on spans 2*fx*r/sqrt(D^2-r^2) px at its middle row.
  SyntheticScene s;
  const double D = 1.0, r = 0.05;
  s.cylinders.push_back({{D, 0, 0.4}, {0, 0, 1}, r, 0.2, {}});
  const PinholeIntrinsics k = defaultSyntheticIntrinsics();
  const RgbdFrame f = s.render(k, lookAt({0, 0, 0.5}, {1, 0, 0.5}));
  int width = 0;
  for (int u = 0; u < k.width; ++u) width += std::isfinite(f.depth.at<float>(240, u));
  const double expected = 2 * k.fx * r / std::sqrt(D * D - r * r);
  EXPECT_NEAR(width, expected, 2.0);
  EXPECT_NEAR(f.depth.at<float>(240, 320), D - r, 2e-3);
}

TEST(DepthStats, IgnoresMissingDepth) {
  cv::Mat d(2, 3, CV_32FC1, cv::Scalar(NAN));
  d.at<float>(0, 0) = 1.0f;
  d.at<float>(1, 2) = 3.0f;
  d.at<float>(0, 1) = 2.0f;
  const DepthStats s = depthStats(d);
  EXPECT_EQ(s.valid, 3u);
  EXPECT_DOUBLE_EQ(s.valid_fraction, 0.5);
  EXPECT_FLOAT_EQ(s.min_m, 1.0f);
  EXPECT_FLOAT_EQ(s.median_m, 2.0f);
  EXPECT_FLOAT_EQ(s.max_m, 3.0f);
  const DepthStats none = depthStats(cv::Mat(2, 2, CV_32FC1, cv::Scalar(NAN)));
  EXPECT_EQ(none.valid, 0u);
  EXPECT_TRUE(std::isnan(none.median_m));
}
