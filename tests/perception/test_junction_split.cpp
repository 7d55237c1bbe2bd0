// The junction split stage (perception/junction_split.h): objects standing on
// or leaning against objects come out as ROIs of their own; convex creases
// and concave surfaces do not split.
#include <map>

#include "../test_util.h"
#include "depth_noise_frame.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/clouds/synthetic_scene.h"
#include "vsgrasp/perception/junction_split.h"
#include "vsgrasp/perception/roi_extractor.h"

using namespace vsgrasp;

namespace {

// A table seen from above the arm's base (the paper's set-up), ~0.9 m away;
// moveAway(1.4): the same view from 1.4 x as far.
struct JunctionScene {
  SyntheticScene scene;
  PinholeIntrinsics k = defaultSyntheticIntrinsics();
  Eigen::Isometry3d pose = lookAt({-0.15, 0.0, 0.55}, {0.55, 0.0, 0.0});
  JunctionScene() { scene.planes.push_back({{0, 0, 0}, {0, 0, 1}, {}}); }  // label 0; boxes from 1, then cylinders
  void moveAway(double factor) {
    const Eigen::Vector3d target(0.55, 0.0, 0.0);
    pose = lookAt(target + factor * (Eigen::Vector3d(-0.15, 0.0, 0.55) - target), target);
  }
};

// Depth noise growing as z^2 (sigma_1m_m at 1 m; 1.5 mm: a Kinect-class sensor).
RgbdFrame noisyJunctionFrame(const JunctionScene& t, unsigned seed, double sigma_1m_m = 0.0015) {
  return test::withNoise(t.scene.render(t.k, t.pose), sigma_1m_m, seed);
}

double junctionIou(const pcl::Indices& roi, const cv::Mat& labels, int label) {
  int inter = 0;
  const int gt = cv::countNonZero(labels == label);
  for (auto i : roi) inter += labels.at<int>(int(i) / labels.cols, int(i) % labels.cols) == label;
  return double(inter) / double(roi.size() + gt - inter);
}

// Best IoU of any ROI with each primitive label.
std::map<int, double> bestIous(const RoiResult& r, const cv::Mat& labels, const std::vector<int>& which) {
  std::map<int, double> best;
  for (int l : which) {
    best[l] = 0;
    for (const Roi& roi : r.rois) best[l] = std::max(best[l], junctionIou(roi.indices, labels, l));
  }
  return best;
}

RoiParams junctionParams(bool split) {
  RoiParams p = loadRoiParams(kConfigs + "/perception.yaml");
  p.junction.enabled = split;
  return p;
}

// The scenes of the issue, each with the labels of its two objects.
struct StackCase {
  const char* name;
  JunctionScene scene;
  std::vector<int> objects;
};

std::vector<StackCase> stackCases() {
  std::vector<StackCase> cases;
  {  // a can standing on a box
    StackCase c{"can on a box", {}, {1, 2}};
    SceneBox box;
    box.pose.translation() = Eigen::Vector3d(0.55, 0.0, 0.05);
    box.half_extents = {0.07, 0.07, 0.05};
    c.scene.scene.boxes.push_back(box);
    c.scene.scene.cylinders.push_back({{0.55, 0.0, 0.10}, {0, 0, 1}, 0.033, 0.12, {}});
    cases.push_back(c);
  }
  {  // a can on an upturned bowl (a frustum, 14 cm across at the table, 8 cm at its foot)
    StackCase c{"can on a bowl", {}, {1, 2}};
    SceneCylinder bowl{{0.55, 0.0, 0.0}, {0, 0, 1}, 0.07, 0.06, {}};
    bowl.top_radius_m = 0.04;
    c.scene.scene.cylinders.push_back(bowl);
    c.scene.scene.cylinders.push_back({{0.55, 0.0, 0.06}, {0, 0, 1}, 0.033, 0.12, {}});
    c.objects = {1, 2};
    cases.push_back(c);
  }
  {  // a box lying on a larger box, set back from its front face
    StackCase c{"box on a box", {}, {1, 2}};
    SceneBox lower, upper;
    lower.pose.translation() = Eigen::Vector3d(0.55, 0.0, 0.04);
    lower.half_extents = {0.08, 0.10, 0.04};
    upper.pose.translation() = Eigen::Vector3d(0.57, 0.01, 0.13);
    upper.half_extents = {0.04, 0.05, 0.05};
    c.scene.scene.boxes.push_back(lower);
    c.scene.scene.boxes.push_back(upper);
    cases.push_back(c);
  }
  {  // a bottle leaning on a tall box, touching its face near the bottle's top
    StackCase c{"bottle leaning on a box", {}, {1, 2}};
    SceneBox box;
    box.pose.translation() = Eigen::Vector3d(0.63, 0.0, 0.11);
    box.half_extents = {0.03, 0.09, 0.11};
    c.scene.scene.boxes.push_back(box);
    const Eigen::Vector3d axis = Eigen::Vector3d(0.28, 0.0, 0.96).normalized();
    c.scene.scene.cylinders.push_back({{0.505, 0.0, 0.0}, axis, 0.03, 0.22, {}});
    cases.push_back(c);
  }
  return cases;
}

}  // namespace

TEST(JunctionSplit, StackedObjectsAreRoisOfTheirOwnWhereTheEdgesLeaveThemJoined) {
  // At 1.2-1.5 m with a noisy sensor (3 mm at 1 m) the concave crease where
  // one object stands on another no longer closes: without the stage most of
  // these come out joined; with it, each object is a ROI of its own.
  int joined_without_stage = 0;
  for (StackCase& c : stackCases()) {
    if (std::string(c.name).find("leaning") != std::string::npos) continue;  // below
    c.scene.moveAway(1.4);
    const cv::Mat labels = c.scene.scene.labels(c.scene.k, c.scene.pose);
    const RgbdFrame f = noisyJunctionFrame(c.scene, 3, 0.003);
    const RoiResult r = RoiExtractor(junctionParams(true)).extract(f);
    EXPECT_GE(r.junctions.split_superpixels, 1) << c.name;
    for (const auto& [label, v] : bestIous(r, labels, c.objects)) EXPECT_GT(v, 0.5) << c.name << ": object " << label;
    const std::map<int, double> without = bestIous(RoiExtractor(junctionParams(false)).extract(f), labels, c.objects);
    joined_without_stage += std::min(without.begin()->second, without.rbegin()->second) < 0.5;
  }
  EXPECT_GE(joined_without_stage, 2) << "the test is about the stage, not about what the edges already separate";
}

TEST(JunctionSplit, EveryStackedOrLeaningPairIsTwoRoisAtTheNominalNoise) {
  // At ~0.9 m and 1.5 mm the edges and the junction split together keep all
  // four pairs apart, the bottle leaning on the box included. (The leaning
  // bottle at 1.4 x the distance and 3 mm stays joined: a known limit.)
  for (const StackCase& c : stackCases()) {
    const cv::Mat labels = c.scene.scene.labels(c.scene.k, c.scene.pose);
    const RoiResult r = RoiExtractor(junctionParams(true)).extract(noisyJunctionFrame(c.scene, 3));
    for (const auto& [label, v] : bestIous(r, labels, c.objects)) EXPECT_GT(v, 0.5) << c.name << ": object " << label;
  }
}

TEST(JunctionSplit, ConvexCreasesAndSingleObjectsStayWhole) {
  // A bottle with a sharp shoulder (a convex crease all round), a box, and a
  // can: each exactly one ROI, and the stage cuts nothing.
  JunctionScene t;
  SceneCylinder body{{0.55, -0.12, 0.0}, {0, 0, 1}, 0.035, 0.16, {}};
  SceneCylinder shoulder{{0.55, -0.12, 0.16}, {0, 0, 1}, 0.035, 0.004, {}};
  shoulder.top_radius_m = 0.012;
  SceneBox box;
  box.pose.translation() = Eigen::Vector3d(0.55, 0.12, 0.07);
  box.half_extents = {0.04, 0.06, 0.07};
  t.scene.boxes.push_back(box);                                                 // 1
  t.scene.cylinders.push_back(body);                                            // 2
  t.scene.cylinders.push_back(shoulder);                                        // 3
  t.scene.cylinders.push_back({{0.70, 0.0, 0.0}, {0, 0, 1}, 0.033, 0.12, {}});  // 4
  cv::Mat labels = t.scene.labels(t.k, t.pose);
  labels.setTo(2, labels == 3);  // one bottle
  for (unsigned seed : {5u, 6u, 7u}) {
    const RoiResult r = RoiExtractor(junctionParams(true)).extract(noisyJunctionFrame(t, seed));
    EXPECT_EQ(r.junctions.split_superpixels, 0) << "seed " << seed;
    for (const auto& [label, v] : bestIous(r, labels, {1, 2, 4})) EXPECT_GT(v, 0.7) << "object " << label;
    for (int label : {1, 2, 4}) {
      int overlapping = 0;
      for (const Roi& roi : r.rois) overlapping += junctionIou(roi.indices, labels, label) > 0.05;
      EXPECT_EQ(overlapping, 1) << "object " << label << ", seed " << seed;
    }
  }
}

TEST(JunctionSplit, StageAloneSplitsOneSuperpixelAlongAConcaveJunction) {
  // Two planes meeting at a right angle along a concave line (a box face on
  // a box top), given as ONE superpixel: the stage cuts it into two parts
  // along the line; the same planes meeting convexly stay one.
  for (const bool concave : {true, false}) {
    const int w = 160, h = 120;
    Cloud cloud(w, h);
    const float f = 525.f;
    Superpixels sp;
    sp.labels = cv::Mat(h, w, CV_32SC1, cv::Scalar(1));
    sp.count = 1;
    sp.pixel_count = {0, w * h};
    for (int v = 0; v < h; ++v)
      for (int u = 0; u < w; ++u) {
        // A fold along column 80: depth recedes (concave, a valley) or comes
        // nearer (convex, a ridge) towards the fold at 45 degrees.
        const float x_img = (float(u) - 80.f) / f, y_img = (float(v) - 60.f) / f;
        const float s = concave ? 1.f : -1.f;  // z = 0.8 + s * |x| ... solved per ray
        const float z = 0.8f / (1.f + s * std::abs(x_img));
        PointT& p = cloud(u, v);
        p.x = x_img * z, p.y = y_img * z, p.z = z;
      }
    JunctionSplitParams prm;
    prm.min_pixels = 300;
    const JunctionSplitReport rep = splitJunctions(cloud, f, 1000000, 1.5, prm, sp);
    if (concave) {
      EXPECT_EQ(rep.split_superpixels, 1);
      EXPECT_EQ(sp.count, 2);
      // Left and right of the fold carry different labels, each most of its side.
      EXPECT_NE(sp.labels.at<int>(60, 20), sp.labels.at<int>(60, 140));
      EXPECT_EQ(sp.pixel_count[1] + sp.pixel_count[2], w * h);
    } else {
      EXPECT_EQ(rep.split_superpixels, 0);
      EXPECT_EQ(sp.count, 1);
    }
  }
}

TEST(JunctionSplit, BadParametersNameTheParameter) {
  JunctionSplitParams p;
  p.patch_size_m = 0;
  EXPECT_ERROR_MENTIONS(p.validate(), "junction split", "patch_size_m");
  p = {};
  p.max_band_fraction = 1.5;
  EXPECT_ERROR_MENTIONS(p.validate(), "max_band_fraction");
  Cloud cloud(8, 8);
  Superpixels sp;
  sp.labels = cv::Mat(8, 8, CV_32SC1, cv::Scalar(1));
  sp.count = 1;
  sp.pixel_count = {0, 64};
  EXPECT_ERROR_MENTIONS(splitJunctions(cloud, 0.0, 100, 1.5, JunctionSplitParams{}, sp), "focal length");
}
