// The rules every recorded-topic reader shares (clouds/sensor_layouts.h): topic
// names, what `--topic` picks, CameraInfo matrices and stamp pairing.
#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "../test_util.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/clouds/sensor_layouts.h"

namespace vsgrasp {
namespace {

using test::errorOf;

TEST(SensorLayouts, TopicNamesFollowRosConventions) {
  EXPECT_EQ(absoluteTopic("camera/points"), "/camera/points");
  EXPECT_EQ(absoluteTopic("/camera/points"), "/camera/points");
  EXPECT_EQ(absoluteTopic(""), "");
  EXPECT_EQ(cameraInfoTopicBeside("/camera/rgb/image_raw"), "/camera/rgb/camera_info");
  EXPECT_EQ(cameraInfoTopicBeside("image"), "/camera_info");
}

TEST(SensorLayouts, AnEmptyTopicPicksTheOnlyCloudAndNamesTheChoiceOtherwise) {
  const TopicChoice only = chooseTopics("a.bag", "", {"/cam/points"}, "bag", "/cam/points (PointCloud2)");
  EXPECT_EQ(only.cloud, "/cam/points");
  EXPECT_TRUE(only.colour.empty() && only.depth.empty() && only.camera_info.empty());

  const std::string none = errorOf([] { chooseTopics("a.mcap", "", {}, "recording", "/chatter (String)"); });
  EXPECT_NE(none.find("a.mcap: no PointCloud2 topic"), std::string::npos) << none;
  EXPECT_NE(none.find("--topic COLOR,DEPTH[,CAMERA_INFO]"), std::string::npos) << none;
  EXPECT_NE(none.find("(the recording has /chatter (String))"), std::string::npos) << none;

  const std::string several = errorOf([] { chooseTopics("b.bag", "", {"/a", "/b"}, "bag", "/a, /b"); });
  EXPECT_NE(several.find("b.bag: several PointCloud2 topics"), std::string::npos) << several;
  EXPECT_NE(several.find("(the bag has /a, /b)"), std::string::npos) << several;
}

TEST(SensorLayouts, ATopicValueIsACloudOrAnImagePairWithOptionalCameraInfo) {
  const TopicChoice cloud = chooseTopics("r", "cam/points", {"/x", "/y"}, "recording", "");
  EXPECT_EQ(cloud.cloud, "/cam/points");  // named: the cloud topics are not consulted

  const TopicChoice pair = chooseTopics("r", "rgb/image,/depth/image", {}, "recording", "");
  EXPECT_TRUE(pair.cloud.empty());
  EXPECT_EQ(pair.colour, "/rgb/image");
  EXPECT_EQ(pair.depth, "/depth/image");
  EXPECT_TRUE(pair.camera_info.empty());

  const TopicChoice three = chooseTopics("r", "/c,/d,/info", {}, "recording", "");
  EXPECT_EQ(three.camera_info, "/info");

  const std::string four = errorOf([] { chooseTopics("r.db3", "/a,/b,/c,/d", {}, "recording", ""); });
  EXPECT_NE(four.find("r.db3: topic '/a,/b,/c,/d': expected CLOUD or COLOR,DEPTH[,CAMERA_INFO]"), std::string::npos)
      << four;
}

TEST(SensorLayouts, CameraInfoMatricesArePinholeWithIdentityRectification) {
  PinholeIntrinsics k;
  k.width = 640, k.height = 480, k.fx = 525, k.fy = 526, k.cx = 319.5, k.cy = 239.5;
  const CameraInfoMatrices m = cameraInfoMatrices(k);
  EXPECT_EQ(m.K, (std::array<double, 9>{525, 0, 319.5, 0, 526, 239.5, 0, 0, 1}));
  EXPECT_EQ(m.R, (std::array<double, 9>{1, 0, 0, 0, 1, 0, 0, 0, 1}));
  EXPECT_EQ(m.P, (std::array<double, 12>{525, 0, 319.5, 0, 0, 526, 239.5, 0, 0, 0, 1, 0}));
  const PinholeIntrinsics back = intrinsicsFromCameraInfo(640, 480, m.K.data(), "plumb_bob", {}, "info");
  EXPECT_DOUBLE_EQ(back.fx, 525);
  EXPECT_DOUBLE_EQ(back.cy, 239.5);
  const std::array<double, 9> uncalibrated{};
  EXPECT_NE(errorOf([&] {
              intrinsicsFromCameraInfo(640, 480, uncalibrated.data(), "", {}, "cam_info");
            }).find("cam_info: K has no focal lengths"),
            std::string::npos);
}

TEST(SensorLayouts, APairIsAFrameOfOneSizeWithItsIntrinsics) {
  PinholeIntrinsics k;  // a CameraInfo without its size
  k.fx = k.fy = 50, k.cx = 31.5, k.cy = 23.5;
  const cv::Mat colour(48, 64, CV_8UC3, cv::Scalar(1, 2, 3)), depth(48, 64, CV_32FC1, cv::Scalar(1.5));
  const RgbdFrame f = pairedFrame(colour, depth, k, 12.5, "", "depth at 12.5", "/rgb", "/info");
  EXPECT_EQ(f.intrinsics.width, 64);
  EXPECT_EQ(f.intrinsics.height, 48);
  EXPECT_DOUBLE_EQ(f.stamp_s, 12.5);
  EXPECT_EQ(f.frame_id, RgbdFrame().frame_id);
  EXPECT_EQ(pairedFrame(colour, depth, k, 0, "cam", "d", "/rgb", "/info").frame_id, "cam");

  const cv::Mat small(24, 32, CV_8UC3);
  const std::string sizes = errorOf([&] { pairedFrame(small, depth, k, 0, "", "depth at 1", "/rgb", "/info"); });
  EXPECT_NE(sizes.find("depth at 1: mismatched sizes: depth 64 x 48, colour (/rgb) 32 x 24"), std::string::npos)
      << sizes;
  k.width = 32, k.height = 24;
  const std::string info = errorOf([&] { pairedFrame(colour, depth, k, 0, "", "depth at 2", "/rgb", "/info"); });
  EXPECT_NE(info.find("depth at 2: mismatched sizes"), std::string::npos) << info;
  EXPECT_NE(info.find("/info"), std::string::npos) << info;
}

TEST(SensorLayouts, DepthTakesTheNearestColourWithinHalfAFramePeriod) {
  const std::int64_t ms = 1000000;
  // Depth at 30 Hz (33 ms); colour 5 ms late, one colour frame missing, one far off.
  const std::vector<std::int64_t> depth{0, 33 * ms, 66 * ms, 99 * ms};
  const std::vector<std::int64_t> colour{5 * ms, 38 * ms, 120 * ms};
  const StampPairing p = pairByStamp(colour, depth);
  EXPECT_NEAR(p.tolerance_s, 0.0165, 1e-9);
  ASSERT_EQ(p.pairs.size(), 2u);
  EXPECT_EQ(p.pairs[0], (std::pair<std::size_t, std::size_t>{0, 0}));
  EXPECT_EQ(p.pairs[1], (std::pair<std::size_t, std::size_t>{1, 1}));
  EXPECT_EQ(p.unmatched_depth, 2);  // 66 ms has no colour within 16.5 ms; 99 ms's nearest is 21 ms away

  // Out of order in the recording: the indices still name the messages as given.
  const StampPairing shuffled = pairByStamp({38 * ms, 5 * ms}, {33 * ms, 0});
  ASSERT_EQ(shuffled.pairs.size(), 2u);
  EXPECT_EQ(shuffled.pairs[0], (std::pair<std::size_t, std::size_t>{1, 1}));
  EXPECT_EQ(shuffled.pairs[1], (std::pair<std::size_t, std::size_t>{0, 0}));

  const std::vector<std::int64_t> sorted{0, 10, 20};
  EXPECT_EQ(nearestStamp(sorted, -5), 0u);
  EXPECT_EQ(nearestStamp(sorted, 14), 1u);
  EXPECT_EQ(nearestStamp(sorted, 1000), 2u);
}

}  // namespace
}  // namespace vsgrasp
