// The region support check (perception/region_support.h): ROIs record what
// they stand on; those below the table's plane or hanging in the air are
// dropped unless roi.require_support is false.
#include "../test_util.h"
#include "depth_noise_frame.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/clouds/synthetic_scene.h"
#include "vsgrasp/perception/region_support.h"
#include "vsgrasp/perception/roi_extractor.h"

using namespace vsgrasp;

namespace {

// A 0.70 m high table (a box) on the floor, seen from above its near edge:
// a can on the table, a box on the table, a can hanging in the air
// above the table, a can on the floor beside the table, and a tall can whose
// bottom is hidden behind a box in front of it.
struct SupportScene {
  SyntheticScene scene;
  PinholeIntrinsics k = defaultSyntheticIntrinsics();
  Eigen::Isometry3d pose = lookAt({-0.25, 0.0, 1.45}, {0.55, -0.1, 0.70});
  // Primitive labels (planes, then boxes, then cylinders).
  static constexpr int kOnTable = 4, kFloating = 5, kOnFloor = 6, kBehindBox = 7;
  SupportScene() {
    scene.planes.push_back({{0, 0, 0}, {0, 0, 1}, {}});  // 0: floor
    SceneBox table, box, front;
    table.pose.translation() = Eigen::Vector3d(0.70, 0.0, 0.35);
    table.half_extents = {0.45, 0.40, 0.35};
    box.pose.translation() = Eigen::Vector3d(0.60, 0.18, 0.74);
    box.half_extents = {0.07, 0.07, 0.04};
    front.pose.translation() = Eigen::Vector3d(0.45, -0.25, 0.78);
    front.half_extents = {0.03, 0.07, 0.08};
    scene.boxes = {table, box, front};                                             // 1, 2, 3
    scene.cylinders.push_back({{0.55, -0.02, 0.70}, {0, 0, 1}, 0.033, 0.12, {}});  // 4: on the table
    // (No can on the box here: from this height part merging joins a can to
    // the box it stands on, a known limit; ACanOnABoxStandsOnTheBox has one.)
    scene.cylinders.push_back({{0.85, -0.05, 0.90}, {0, 0, 1}, 0.04, 0.10, {}});   // 5: in the air
    scene.cylinders.push_back({{0.40, -0.62, 0.0}, {0, 0, 1}, 0.04, 0.22, {}});    // 6: on the floor
    scene.cylinders.push_back({{0.54, -0.25, 0.70}, {0, 0, 1}, 0.033, 0.30, {}});  // 7: behind the front box
  }
};

double supportIou(const Roi& roi, const cv::Mat& labels, int label) {
  int inter = 0;
  const int gt = cv::countNonZero(labels == label);
  for (auto i : roi.indices) inter += labels.at<int>(int(i) / labels.cols, int(i) % labels.cols) == label;
  return double(inter) / double(roi.indices.size() + gt - inter);
}

// The ROI (kept or dropped) that is the object, or nullptr.
const Roi* roiOf(const RoiResult& r, const cv::Mat& labels, int label, bool* kept) {
  for (const Roi& roi : r.rois)
    if (supportIou(roi, labels, label) > 0.5) return *kept = true, &roi;
  for (const Roi& roi : r.unsupported)
    if (supportIou(roi, labels, label) > 0.5) return *kept = false, &roi;
  return nullptr;
}

RoiParams supportParams(bool require) {
  RoiParams p = loadRoiParams(kConfigs + "/perception.yaml");
  p.region_support.require_support = require;
  return p;
}

}  // namespace

TEST(RegionSupport, ObjectsOnTheTableOrHiddenStayAndTheRestIsDropped) {
  const SupportScene t;
  const cv::Mat labels = t.scene.labels(t.k, t.pose);
  for (unsigned seed : {1u, 2u}) {
    const RoiResult r =
        RoiExtractor(supportParams(true)).extract(test::withNoise(t.scene.render(t.k, t.pose), 0.0015, seed));
    ASSERT_TRUE(r.region_support.plane_found);
    EXPECT_GT(r.region_support.plane.normal.dot(*upInCamera(t.scene.render(t.k, t.pose))), 0.99f)
        << "the supporting plane is the table's top";
    struct Expect {
      int label;
      bool kept;
      std::vector<SupportKind> kinds;
    };
    for (const Expect& e : {Expect{SupportScene::kOnTable, true, {SupportKind::Plane}},
                            Expect{SupportScene::kFloating, false, {SupportKind::None}},
                            Expect{SupportScene::kOnFloor, false, {SupportKind::Below}},
                            Expect{SupportScene::kBehindBox, true, {SupportKind::Hidden, SupportKind::Region}}}) {
      bool kept = false;
      const Roi* roi = roiOf(r, labels, e.label, &kept);
      ASSERT_NE(roi, nullptr) << "object " << e.label << " has no ROI at all, seed " << seed;
      EXPECT_EQ(kept, e.kept) << "object " << e.label << ", seed " << seed;
      EXPECT_NE(std::find(e.kinds.begin(), e.kinds.end(), roi->support.kind), e.kinds.end())
          << "object " << e.label << ": support " << toString(roi->support.kind) << ", seed " << seed;
      if (!e.kept)
        EXPECT_EQ(r.verdicts[std::size_t(roi->cluster)],
                  e.kinds[0] == SupportKind::Below ? RegionVerdict::BelowSupport : RegionVerdict::NoSupport);
    }
    EXPECT_EQ(r.region_support.below + r.region_support.none, int(r.unsupported.size()));
  }
}

TEST(RegionSupport, ACanOnABoxStandsOnTheBox) {
  // A can on a box on the table, seen from ~0.9 m: the can's bottom is the
  // box's top, 10 cm above the table; the box stands on the table.
  SyntheticScene scene;
  scene.planes.push_back({{0, 0, 0}, {0, 0, 1}, {}});
  SceneBox box;
  box.pose.translation() = Eigen::Vector3d(0.55, 0.0, 0.05);
  box.half_extents = {0.07, 0.07, 0.05};
  scene.boxes.push_back(box);                                                  // 1
  scene.cylinders.push_back({{0.55, 0.0, 0.10}, {0, 0, 1}, 0.033, 0.12, {}});  // 2
  const PinholeIntrinsics k = defaultSyntheticIntrinsics();
  const Eigen::Isometry3d pose = lookAt({-0.15, 0.0, 0.55}, {0.55, 0.0, 0.0});
  const cv::Mat labels = scene.labels(k, pose);
  const RoiResult r = RoiExtractor(supportParams(true)).extract(test::withNoise(scene.render(k, pose), 0.0015, 3));
  bool kept = false;
  const Roi* can = roiOf(r, labels, 2, &kept);
  const Roi* on = roiOf(r, labels, 1, &kept);
  ASSERT_NE(can, nullptr);
  ASSERT_NE(on, nullptr);
  EXPECT_EQ(on->support.kind, SupportKind::Plane);
  EXPECT_EQ(can->support.kind, SupportKind::Region);
  EXPECT_EQ(can->support.region, on->cluster) << "it stands on the box";
  EXPECT_NEAR(can->support.bottom_m, 0.10, 0.03);
  EXPECT_TRUE(r.unsupported.empty());
}

TEST(RegionSupport, NotRequiredKeepsEveryRoiWithItsSupportRecorded) {
  const SupportScene t;
  const cv::Mat labels = t.scene.labels(t.k, t.pose);
  const RoiResult r =
      RoiExtractor(supportParams(false)).extract(test::withNoise(t.scene.render(t.k, t.pose), 0.0015, 1));
  EXPECT_TRUE(r.unsupported.empty());
  bool kept = false;
  const Roi* floating = roiOf(r, labels, SupportScene::kFloating, &kept);
  ASSERT_NE(floating, nullptr);
  EXPECT_TRUE(kept);
  EXPECT_EQ(floating->support.kind, SupportKind::None);
  EXPECT_GT(floating->support.bottom_m, 0.1f);
}

TEST(RegionSupport, WithoutAPlaneInViewEveryRoiIsUnknownAndKept) {
  // A can in front of a wall only: no large horizontal plane (the pose says
  // which way is up), so nothing can be judged and nothing is dropped.
  SyntheticScene scene;
  scene.planes.push_back({{1.2, 0, 0}, {-1, 0, 0}, {}});
  scene.cylinders.push_back({{0.6, 0.0, 0.3}, {0, 0, 1}, 0.035, 0.15, {}});
  const Eigen::Isometry3d pose = lookAt({0.0, 0.0, 0.35}, {1.0, 0.0, 0.35});
  const RoiResult r = RoiExtractor(supportParams(true))
                          .extract(test::withNoise(scene.render(defaultSyntheticIntrinsics(), pose), 0.0015, 1));
  EXPECT_FALSE(r.region_support.plane_found);
  ASSERT_FALSE(r.rois.empty());
  for (const Roi& roi : r.rois) EXPECT_EQ(roi.support.kind, SupportKind::Unknown);
}

TEST(RegionSupport, BadParametersNameTheParameter) {
  RegionSupportParams p;
  p.probe_px = 0;
  EXPECT_ERROR_MENTIONS(p.validate(), "region support", "probe_px");
  p = {};
  p.max_plane_tilt_rad = 2.0;
  EXPECT_ERROR_MENTIONS(p.validate(), "max_plane_tilt_deg");
  p = {};
  p.max_flat_tilt_rad = -0.1;
  EXPECT_ERROR_MENTIONS(p.validate(), "max_flat_tilt_deg");
}

namespace {

// Hand-made points (camera frame, up = -y, the plane y = 0): a lower box's
// front, standing on the plane (heights 0..0.04 m, 1.1 m away), and in front
// of it a region 7 cm up (the box's top, hidden under the region, is 3 cm
// lower: beyond the 2 cm tolerance). `flat`: the region is 20 x 5 cm across
// and 5 mm high, a box lying across the lower one, seen from above; else the
// same pixels stand 13 cm tall, a thin object hanging in front.
struct LyingAcross {
  Cloud cloud;
  std::vector<pcl::PointIndices> clusters{2};
  explicit LyingAcross(bool flat) {
    const int w = 60, h = 40;
    cloud.width = w, cloud.height = h, cloud.is_dense = false;
    cloud.points.resize(std::size_t(w * h));
    for (int v = 0; v < h; ++v)
      for (int u = 0; u < w; ++u) {
        PointT& p = cloud.points[std::size_t(v * w + u)];
        const bool region = u >= 20 && u < 40 && v >= 8 && v < 19, box = !region && u >= 5 && u < 55 && v >= 10;
        const float x = 0.01f * float(u - 30);
        if (region) {
          const float t = float(v - 8) / 10.f;  // 0 at its top row, 1 at its bottom row
          p.getVector3fMap() = flat ? Eigen::Vector3f(x, -0.075f + 0.005f * t, 1.0f + 0.05f * t)
                                    : Eigen::Vector3f(0.002f * float(u - 30), -0.20f + 0.13f * t, 1.0f);
          clusters[1].indices.push_back(v * w + u);
        } else if (box) {
          p.getVector3fMap() = Eigen::Vector3f(x, -0.04f + 0.04f * float(v - 10) / 29.f, 1.1f);
          clusters[0].indices.push_back(v * w + u);
        } else {
          p.x = p.y = p.z = std::numeric_limits<float>::quiet_NaN();
        }
      }
  }
};

}  // namespace

TEST(RegionSupport, ABoxLyingAcrossABoxRestsOnItThoughItsBottomIsUnseen) {
  FoundPlane plane;
  plane.normal = -Eigen::Vector3f::UnitY(), plane.d = 0.f, plane.pixels = 100000;
  for (const bool flat : {true, false}) {
    const LyingAcross s(flat);
    std::vector<Roi> rois(2), dropped;
    for (int c = 0; c < 2; ++c)
      rois[std::size_t(c)].cluster = c, rois[std::size_t(c)].indices = s.clusters[std::size_t(c)].indices;
    std::vector<RegionVerdict> verdicts(2, RegionVerdict::Accepted);
    const RegionSupportParams p = supportParams(true).region_support;
    checkRegionSupport(s.cloud, s.clusters, {plane}, -Eigen::Vector3f::UnitY(), 1.0, DepthEdgeParams{}, p, rois,
                       verdicts, dropped);
    if (flat) {
      ASSERT_EQ(rois.size(), 2u);
      EXPECT_EQ(rois[0].support.kind, SupportKind::Plane);
      EXPECT_EQ(rois[1].support.kind, SupportKind::Region) << "lying flat across the box";
      EXPECT_EQ(rois[1].support.region, 0);
      EXPECT_NEAR(rois[1].support.bottom_m, 0.07, 0.005);
    } else {
      ASSERT_EQ(dropped.size(), 1u) << "standing tall in front of the box, 3 cm above its top: on nothing";
      EXPECT_EQ(dropped[0].cluster, 1);
      EXPECT_EQ(dropped[0].support.kind, SupportKind::None);
    }
  }
}
