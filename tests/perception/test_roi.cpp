#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <opencv2/imgproc.hpp>

#include "../test_util.h"
#include "depth_noise_frame.h"
#include "vsgrasp/clouds/catalog.h"
#include "vsgrasp/clouds/config.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/clouds/pcd_io.h"
#include "vsgrasp/clouds/synthetic_scene.h"
#include "vsgrasp/perception/depth_edge_filter.h"
#include "vsgrasp/perception/roi_extractor.h"
#include "vsgrasp/perception/segmentation_debug.h"

using namespace vsgrasp;

namespace {

RoiParams shippedParams() { return loadRoiParams(kConfigs + "/perception.yaml"); }

// IoU between a set of point indices and the pixels where `labels` == label.
double iou(const pcl::Indices& roi, const cv::Mat& labels, int label) {
  int inter = 0, gt = cv::countNonZero(labels == label);
  for (auto i : roi) inter += labels.at<int>(int(i) / labels.cols, int(i) % labels.cols) == label;
  return double(inter) / double(roi.size() + gt - inter);
}

// The paper's set-up: camera above the arm base looking down at a table.
struct TableScene {
  SyntheticScene scene;
  PinholeIntrinsics k = defaultSyntheticIntrinsics();
  Eigen::Isometry3d pose = lookAt({-0.15, 0.0, 0.55}, {0.55, 0.0, 0.0});
  TableScene() {
    scene.planes.push_back({{0, 0, 0}, {0, 0, 1}, {}});
    scene.planes.push_back({{1.6, 0, 0}, {-1, 0, 0}, {}});
  }
  RgbdFrame frame() const { return scene.render(k, pose); }
  cv::Mat labels() const { return scene.labels(k, pose); }
};

}  // namespace

TEST(DepthEdges, KernelsAreTheFirstAndSecondDifferences) {
  // z = 1 m + 2 mm per column + 0.05 mm per column^2: D1_h = dz/du, D2_h = d2z/du2.
  cv::Mat depth(40, 60, CV_32FC1);
  for (int v = 0; v < 40; ++v)
    for (int u = 0; u < 60; ++u) depth.at<float>(v, u) = float(1.0 + 0.002 * u + 0.00005 * u * u);
  DepthEdgeParams p;
  p.k1_px = 2;
  p.k2_px = 3;
  DepthEdgeImages e;
  computeDepthEdges(depth, p, e);
  const int u = 30;
  EXPECT_NEAR(e.d1_h.at<float>(20, u), 2.0 + 0.1 * u, 1e-2);  // mm/px at u
  EXPECT_NEAR(e.d2_h.at<float>(20, u), 0.1, 1e-2);            // mm/px^2
  EXPECT_NEAR(e.d1_v.at<float>(20, u), 0.0, 1e-4);            // nothing changes along columns
  EXPECT_TRUE(std::isnan(e.d1_h.at<float>(20, 1)));           // taps outside the image
  EXPECT_TRUE(std::isnan(e.d1_v.at<float>(1, u)));
}

TEST(DepthEdges, InvalidParametersNameTheParameter) {
  cv::Mat depth(10, 10, CV_32FC1, cv::Scalar(1.0f));
  DepthEdgeImages e;
  DepthEdgeParams p;
  p.k1_px = 0;
  EXPECT_ERROR_MENTIONS(computeDepthEdges(depth, p, e), "k1_px");
  p = {};
  p.k2_px = -2;
  EXPECT_ERROR_MENTIONS(computeDepthEdges(depth, p, e), "k2_px");
  p = {};
  p.jump_threshold_mm_px = -1;
  EXPECT_ERROR_MENTIONS(computeDepthEdges(depth, p, e), "jump_threshold_mm_px");
  p = {};
  p.concave_threshold_mm_px2 = 0;
  EXPECT_ERROR_MENTIONS(computeDepthEdges(depth, p, e), "concave_threshold_mm_px2");
  p = {};
  p.contour_dilation_px = 4;
  EXPECT_ERROR_MENTIONS(computeDepthEdges(depth, p, e), "contour_dilation_px");
  DepthEdgeFilter<PointT> f;
  EXPECT_ERROR_MENTIONS(f.setDerivativeSpans(0, 6), "k1_px");
  EXPECT_ERROR_MENTIONS(f.setJumpThreshold(-3), "jump_threshold_mm_px");
  EXPECT_ERROR_MENTIONS(computeDepthEdges(cv::Mat(5, 5, CV_16UC1), DepthEdgeParams{}, e), "CV_32FC1");
}

TEST(DepthEdgeFilter, BehavesLikeAPclFilter) {
  TableScene t;
  t.scene.cylinders.push_back({{0.55, 0.0, 0.0}, {0, 0, 1}, 0.035, 0.23, {}});
  const Cloud::Ptr cloud = frameToCloud(t.frame());
  DepthEdgeFilter<PointT> f;
  f.setInputCloud(cloud);
  pcl::Indices edges, rest;
  f.filter(edges);
  f.setNegative(true);
  f.filter(rest);
  std::size_t valid = 0;
  for (const auto& p : *cloud) valid += std::isfinite(p.z);
  EXPECT_GT(edges.size(), 500u);
  EXPECT_EQ(edges.size() + rest.size(), valid);  // a partition of the valid points
  // Restricting to indices: points outside count as missing, output stays inside.
  pcl::IndicesPtr left = std::make_shared<pcl::Indices>();
  for (int i = 0; i < int(cloud->size()); ++i)
    if (i % 640 < 320) left->push_back(i);
  f.setNegative(false);
  f.setIndices(left);
  pcl::Indices sub;
  f.filter(sub);
  for (auto i : sub) ASSERT_LT(i % 640, 320);
  // Unorganised input is refused with a clear error.
  auto flat = std::make_shared<Cloud>();
  flat->resize(100);
  DepthEdgeFilter<PointT> g;
  g.setInputCloud(flat);
  EXPECT_ERROR_MENTIONS(g.filter(sub), "organised");
}

TEST(Roi, BoxAndCylinderOnATableAreExactlyTheRois) {
  TableScene t;
  SceneBox box;
  box.pose.translation() = Eigen::Vector3d(0.55, 0.18, 0.07);
  box.half_extents = {0.04, 0.06, 0.07};
  t.scene.boxes.push_back(box);
  t.scene.cylinders.push_back({{0.60, -0.12, 0.0}, {0, 0, 1}, 0.035, 0.23, {}});
  RoiExtractor ex(shippedParams());
  const RoiResult r = ex.extract(t.frame());
  ASSERT_EQ(r.rois.size(), 2u);
  const cv::Mat labels = t.labels();
  const int box_label = 2, cylinder_label = 3;  // planes 0-1, then boxes, then cylinders
  double box_iou = 0, cyl_iou = 0;
  for (const Roi& roi : r.rois) {
    box_iou = std::max(box_iou, iou(roi.indices, labels, box_label));
    cyl_iou = std::max(cyl_iou, iou(roi.indices, labels, cylinder_label));
  }
  EXPECT_GT(box_iou, 0.8);
  EXPECT_GT(cyl_iou, 0.8);
  // The cylinder's ROI measures its real size (gravity axis: the pose is known).
  for (const Roi& roi : r.rois)
    if (iou(roi.indices, labels, cylinder_label) > 0.5) {
      EXPECT_NEAR(roi.width_m, 0.07, 0.012);
      EXPECT_NEAR(roi.height_m, 0.23, 0.03);
      const Eigen::Vector3f up = *upInCamera(t.frame());
      EXPECT_GT(std::abs(roi.axis.dot(up)), 0.99f);
    }
}

TEST(Roi, ObjectFlushAgainstTheWallNeedsSecondDerivativeEdges) {
  // A box standing on the table, pushed against the wall: it meets the table
  // and the wall at creases, with no depth jump around most of it.
  TableScene t;
  t.scene.planes[1] = {{0.70, 0, 0}, {-1, 0, 0}, {}};
  t.pose = lookAt({0.0, 0.0, 0.45}, {0.65, 0.0, 0.10});
  SceneBox box;
  box.pose.translation() = Eigen::Vector3d(0.64, 0.0, 0.06);
  box.half_extents = {0.06, 0.06, 0.06};
  t.scene.boxes.push_back(box);
  const cv::Mat labels = t.labels();
  auto best = [&](const RoiParams& p) {
    RoiExtractor ex(p);
    double b = 0;
    for (const Roi& roi : ex.extract(t.frame()).rois) b = std::max(b, iou(roi.indices, labels, 2));
    return b;
  };
  RoiParams with = shippedParams();
  EXPECT_GT(best(with), 0.7);
  RoiParams without = with;
  without.edges.use_creases = false;
  EXPECT_LT(best(without), 0.5) << "without second-derivative edges the box should merge with table and wall";
}

TEST(Roi, NanHolesNeitherMakeEdgesNorMergeSuperpixels) {
  TableScene t;
  t.scene.cylinders.push_back({{0.55, 0.0, 0.0}, {0, 0, 1}, 0.04, 0.20, {}});
  RgbdFrame f = t.frame();
  cv::Mat labels = t.labels();
  // A hole across the cylinder's silhouette and the table behind it, and one inside the table.
  for (const cv::Rect& hole : {cv::Rect(280, 150, 120, 12), cv::Rect(60, 380, 40, 40)}) {
    f.depth(hole).setTo(NAN);
    labels(hole).setTo(-1);  // what is not seen is not ground truth either
  }
  RoiExtractor ex(shippedParams());
  const RoiResult r = ex.extract(f);
  // No edges at the border of the hole in the table.
  const cv::Rect ring(56, 376, 48, 48);
  EXPECT_EQ(cv::countNonZero(r.edges.contours(ring)), 0);
  // Missing pixels belong to no superpixel.
  for (int v = 150; v < 162; ++v)
    for (int u = 280; u < 400; ++u) ASSERT_EQ(r.superpixels.labels.at<int>(v, u), 0);
  // The cylinder stays apart from the table behind it, though the hole cuts
  // its silhouette: its ROI holds cylinder pixels only.
  ASSERT_EQ(r.rois.size(), 1u);
  int on_cylinder = 0;
  for (auto i : r.rois[0].indices) on_cylinder += labels.at<int>(int(i) / 640, int(i) % 640) == 2;
  EXPECT_GT(double(on_cylinder) / double(r.rois[0].indices.size()), 0.97);
  EXPECT_GT(iou(r.rois[0].indices, labels, 2), 0.5);
}

TEST(Roi, AllNanFrameGivesNoRoisAndUnorganisedIsAnError) {
  RoiExtractor ex(shippedParams());
  const RgbdFrame empty = makeEmptyFrame(defaultSyntheticIntrinsics());
  const RoiResult r = ex.extract(empty);
  EXPECT_EQ(r.rois.size(), 0u);
  EXPECT_EQ(r.superpixels.count, 0);
  auto flat = std::make_shared<Cloud>();
  flat->resize(1000);
  EXPECT_ERROR_MENTIONS(ex.extract(flat, std::nullopt), "organised");
}

TEST(Roi, TargetObjectSizeSelectsTheRightRegion) {
  TableScene t;
  t.scene.cylinders.push_back({{0.55, 0.12, 0.0}, {0, 0, 1}, 0.033, 0.122, {}});  // a can
  t.scene.cylinders.push_back({{0.60, -0.12, 0.0}, {0, 0, 1}, 0.035, 0.23, {}});  // a bottle
  const ObjectCatalog objects = loadObjectCatalog(kConfigs + "/objects.yaml");
  RoiExtractor ex(shippedParams());
  ex.setObject(objects.find("water_bottle"));
  const RoiResult r = ex.extract(t.frame());
  ASSERT_EQ(r.rois.size(), 1u);
  EXPECT_GT(iou(r.rois[0].indices, t.labels(), 3), 0.8);
  ex.setObject(objects.find("soda_can"));
  const RoiResult c = ex.extract(t.frame());
  ASSERT_EQ(c.rois.size(), 1u);
  EXPECT_GT(iou(c.rois[0].indices, t.labels(), 2), 0.8);
}

TEST(Roi, ConfigErrorsNameFileAndField) {
  vsgrasp::test::TempDir dir;
  std::ifstream in(kConfigs + "/perception.yaml");
  std::string text((std::istreambuf_iterator<char>(in)), {});
  auto write = [&](const std::string& from, const std::string& to) {
    std::string t2 = text;
    t2.replace(t2.find(from), from.size(), to);
    std::ofstream(dir / "perception.yaml") << t2;
    std::filesystem::copy_file(kConfigs + "/camera_profiles.yaml", dir / "camera_profiles.yaml",
                               std::filesystem::copy_options::overwrite_existing);
    return dir / "perception.yaml";
  };
  EXPECT_ERROR_MENTIONS(loadRoiParams(write("k1_px: 3 ", "k1_px: 0 ")), "perception.yaml", "roi.depth_edges.k1_px");
  EXPECT_ERROR_MENTIONS(loadRoiParams(write("contour_dilation_px: 3 ", "contour_dilation_px: 4 ")),
                        "contour_dilation_px", "odd");
  EXPECT_ERROR_MENTIONS(loadRoiParams(write("threshold_mode: noise_scaled", "threshold_mode: adaptive")),
                        "threshold_mode", "fixed");
  EXPECT_ERROR_MENTIONS(loadRoiParams(write("max_pixels: 60000", "max_pixels: 10")), "max_pixels", "min_pixels");
  EXPECT_ERROR_MENTIONS(loadRoiParams(write("jump_multiple: 8.0", "jump_multiple: 0")), "perception.yaml",
                        "roi.depth_edges.noise.jump_multiple");
  EXPECT_ERROR_MENTIONS(loadRoiParams(write("max_surface_slant_deg: 72", "max_surface_slant_deg: 90")),
                        "roi.depth_edges.noise.max_surface_slant_deg");
  EXPECT_ERROR_MENTIONS(loadRoiParams(write("noise_multiple: 4.0", "noise_multiple: -1")),
                        "roi.support_plane.noise_multiple");
  EXPECT_ERROR_MENTIONS(loadRoiParams(write("chord_noise_multiple: 3.0", "chord_noise_multiple: 0")),
                        "roi.part_merge.chord_noise_multiple");
  EXPECT_ERROR_MENTIONS(loadRoiParams(write("min_concave_angle_deg: 10 ", "min_concave_angle_deg: 95 ")),
                        "roi.junction_split.min_concave_angle_deg");
  EXPECT_ERROR_MENTIONS(loadRoiParams(write("probe_px: 4 ", "probe_px: 0 ")), "roi.region_support.probe_px");
  EXPECT_ERROR_MENTIONS(loadRoiParams(write("max_flat_tilt_deg: 45 ", "max_flat_tilt_deg: 91 ")),
                        "roi.region_support.max_flat_tilt_deg");
  EXPECT_ERROR_MENTIONS(loadRoiParams(write("require_support: true ", "require_support: maybe ")),
                        "roi.require_support");
  EXPECT_ERROR_MENTIONS(loadRoiParams(write("camera_profile: kinect_v1", "camera_profile: kinect_v9")), "kinect_v9",
                        "known camera profiles");
}

TEST(Roi, DebugFigureAndLabelImage) {
  TableScene t;
  t.scene.cylinders.push_back({{0.55, 0.0, 0.0}, {0, 0, 1}, 0.035, 0.23, {}});
  const RgbdFrame f = t.frame();
  RoiExtractor ex(shippedParams());
  const RoiResult r = ex.extract(f);
  ASSERT_EQ(r.rois.size(), 1u);
  const SegmentationFigure fig = renderSegmentationFigure(f.color, r);
  ASSERT_GE(fig.panels.size(), 6u);
  EXPECT_EQ(fig.panels[0].first, "1_depth_image");
  EXPECT_EQ(fig.panels[5].first, "6_detected_rois");
  for (const auto& [name, img] : fig.panels) EXPECT_EQ(img.size(), f.depth.size()) << name;
  // ROI pixels are tinted red in the last panel.
  const auto first = r.rois[0].indices[r.rois[0].indices.size() / 2];
  const cv::Vec3b px = fig.panels[5].second.at<cv::Vec3b>(int(first) / 640, int(first) % 640);
  EXPECT_GT(px[2], px[0]);
  const cv::Mat lab = roiLabelImage(r.rois, f.depth.size());
  EXPECT_EQ(lab.type(), CV_16UC1);
  EXPECT_EQ(cv::countNonZero(lab == 1), int(r.rois[0].indices.size()));
  const std::string csv = columnDerivativesCsv(r.depth_m, 320);
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 481);
  EXPECT_ERROR_MENTIONS(columnDerivativesCsv(r.depth_m, 640), "column 640");
}

TEST(SharedData, CloroxAndDetergentBottlesYieldRois) {
  VSGRASP_REQUIRE_SHARED(path, "pcl/milk_cartoon_all_small_clorox.pcd");
  const PcdContents pcd = readOrganizedPcd(path);
  RoiExtractor ex(shippedParams());
  const RoiResult r = ex.extract(pcd.cloud, std::nullopt);
  // Where the bottles stand in the image (read off the colour image by eye).
  auto found = [&](cv::Rect where) {
    for (const Roi& roi : r.rois) {
      const cv::Point c(roi.bbox.x + roi.bbox.width / 2, roi.bbox.y + roi.bbox.height / 2);
      if (where.contains(c) && roi.pixel_count > 5000) return true;
    }
    return false;
  };
  EXPECT_TRUE(found(cv::Rect(400, 70, 110, 200))) << "Clorox bottle";
  EXPECT_TRUE(found(cv::Rect(80, 130, 130, 180))) << "detergent bottle";
}

namespace {

// The best IoU of any ROI with each of `labels`, and how many ROIs overlap
// primitive `label` by more than half of the ROI.
double bestIou(const RoiResult& r, const cv::Mat& labels, int label) {
  double best = 0;
  for (const Roi& roi : r.rois) best = std::max(best, iou(roi.indices, labels, label));
  return best;
}

// Superpixels covering at least 5 % of primitive `label` (parts the edges cut it into).
int partsOf(const RoiResult& r, const cv::Mat& labels, int label) {
  const int total = cv::countNonZero(labels == label);
  std::map<int, int> per_sp;
  const int* L = r.superpixels.labels.ptr<int>(0);
  for (int i = 0; i < labels.rows * labels.cols; ++i)
    if (L[i] && labels.at<int>(i / labels.cols, i % labels.cols) == label) ++per_sp[L[i]];
  int parts = 0;
  for (const auto& [sp, n] : per_sp) parts += n >= total / 20;
  return parts;
}

using vsgrasp::test::withNoise;

}  // namespace

TEST(Roi, StackedCylindersStayTwoRois) {
  // A can on a wider tin, and a can on a can of the same radius standing on
  // a recessed base (a 1 cm groove between them; without any groove the two
  // would be one smooth cylinder to a depth sensor): concave connections,
  // two objects each.
  for (const bool same_radius : {false, true}) {
    TableScene t;
    const double lower_r = same_radius ? 0.033 : 0.050, lower_h = 0.12;
    t.scene.cylinders.push_back({{0.55, 0.0, 0.0}, {0, 0, 1}, lower_r, lower_h, {}});         // label 2
    t.scene.cylinders.push_back({{0.55, 0.0, lower_h + 0.012}, {0, 0, 1}, 0.033, 0.12, {}});  // label 3
    t.scene.cylinders.push_back({{0.55, 0.0, lower_h}, {0, 0, 1}, 0.023, 0.012, {}});         // the recess, label 4
    RoiExtractor ex(shippedParams());
    const RoiResult r = ex.extract(withNoise(t.frame(), 0.0015, 7));
    const cv::Mat labels = t.labels();
    EXPECT_GT(bestIou(r, labels, 2), 0.5) << (same_radius ? "same radius" : "wider tin") << ": lower object";
    EXPECT_GT(bestIou(r, labels, 3), 0.5) << (same_radius ? "same radius" : "wider tin") << ": upper object";
    // And without the convexity test, part merging joins them (what the test guards against).
    RoiParams size_only = shippedParams();
    size_only.merge.require_convex = false;
    size_only.merge.across_jumps = true;
    const RoiResult joined = RoiExtractor(size_only).extract(withNoise(t.frame(), 0.0015, 7));
    EXPECT_LT(std::min(bestIou(joined, labels, 2), bestIou(joined, labels, 3)), 0.5)
        << (same_radius ? "same radius" : "wider tin") << ": size-only merging should have joined them";
  }
}

TEST(Roi, BottleShoulderIsAConvexCreaseAndStaysOneRoi) {
  // A bottle with a sharp shoulder (35 -> 12 mm over 4 mm): the crease around
  // it cuts the bottle into body and shoulder, a convex connection. (Softer
  // shoulders give no crease at all at this distance: one superpixel.)
  TableScene t;
  SceneCylinder body{{0.55, 0.0, 0.0}, {0, 0, 1}, 0.035, 0.16, {}};        // label 2
  SceneCylinder shoulder{{0.55, 0.0, 0.16}, {0, 0, 1}, 0.035, 0.004, {}};  // label 3: 35 -> 12 mm over 4 mm
  shoulder.top_radius_m = 0.012;
  t.scene.cylinders.push_back(body);
  t.scene.cylinders.push_back(shoulder);
  RoiExtractor ex(shippedParams());
  const RoiResult r = ex.extract(withNoise(t.frame(), 0.0015, 11));
  cv::Mat labels = t.labels();
  labels.setTo(2, labels == 3);  // one bottle
  ASSERT_GE(partsOf(r, labels, 2), 2)
      << "the shoulder's crease should cut the bottle into parts (else this test is vacuous)";
  EXPECT_GT(bestIou(r, labels, 2), 0.8);
  int overlapping = 0;
  for (const Roi& roi : r.rois) overlapping += iou(roi.indices, labels, 2) > 0.05;
  EXPECT_EQ(overlapping, 1) << "one ROI for the bottle";
}

TEST(DepthNoise, EstimateOnANoisyPlaneIsWithin20PercentAtTwoDepths) {
  const DepthEdgeParams p = shippedParams().edges;
  for (const double z0 : {0.8, 1.6}) {
    // A plane slanted 30 deg about the image's x axis, centred at z0.
    SyntheticScene s;
    s.planes.push_back({{0, 0, z0}, Eigen::Vector3d(0, -std::sin(0.52), -std::cos(0.52)), {}});
    RgbdFrame f = withNoise(s.render(defaultSyntheticIntrinsics(), Eigen::Isometry3d::Identity()), 0.0020, 3);
    const DepthNoiseEstimate e = estimateDepthNoise(f.depth, p.k1_px, p.k2_px, 10.0, p.noise.estimation);
    ASSERT_TRUE(e.valid) << e.reason;
    EXPECT_NEAR(e.sigma_z_mm, 2.0, 0.4) << "at " << z0 << " m: white noise of 2.0 mm at 1 m";
    // Per depth bin, the unnormalised spread follows z^2.
    for (const DepthNoiseBin& b : e.bins)
      if (b.samples > 500)
        EXPECT_NEAR(b.sigma_d2_mm_px2 / (b.z_m * b.z_m), e.sigma_d2_mm_px2, 0.25 * e.sigma_d2_mm_px2) << b.z_m << " m";
  }
}

TEST(DepthNoise, NoisierSensorRaisesTheThresholds) {
  TableScene t;
  t.scene.cylinders.push_back({{0.55, 0.0, 0.0}, {0, 0, 1}, 0.035, 0.23, {}});
  RoiExtractor ex(shippedParams());
  const RoiResult quiet = ex.extract(withNoise(t.frame(), 0.0015, 5));
  const RoiResult noisy = ex.extract(withNoise(t.frame(), 0.0060, 5));
  ASSERT_FALSE(quiet.thresholds.from_profile);
  ASSERT_FALSE(noisy.thresholds.from_profile);
  EXPECT_NEAR(noisy.thresholds.sigma_d2_mm_px2 / quiet.thresholds.sigma_d2_mm_px2, 4.0, 0.8);
  EXPECT_GT(noisy.thresholds.resolved.concave_threshold_mm_px2,
            2.0 * quiet.thresholds.resolved.concave_threshold_mm_px2);
  // The object is still found on both.
  const cv::Mat labels = t.labels();
  EXPECT_GT(bestIou(quiet, labels, 2), 0.8);
  EXPECT_GT(bestIou(noisy, labels, 2), 0.6);
}

TEST(DepthNoise, NoSupportingPlaneFallsBackToTheProfileAndSaysSo) {
  // Only a small patch of the frame has depth: too few samples to measure.
  TableScene t;
  RgbdFrame f = withNoise(t.frame(), 0.0015, 9);
  cv::Mat keep = cv::Mat::zeros(f.depth.size(), CV_8UC1);
  keep(cv::Rect(300, 220, 30, 30)).setTo(255);
  f.depth.setTo(std::numeric_limits<float>::quiet_NaN(), keep == 0);
  RoiParams p = shippedParams();
  const RoiResult r = RoiExtractor(p).extract(f);
  EXPECT_TRUE(r.thresholds.from_profile);
  EXPECT_NE(r.thresholds.noise.reason.find("no supporting plane"), std::string::npos) << r.thresholds.noise.reason;
  EXPECT_NEAR(r.thresholds.sigma_d2_mm_px2,
              p.edges.noise.profile_sigma_z_mm * secondDerivativeNoiseGain(p.edges.k1_px, p.edges.k2_px), 1e-9);
  const std::string text = describe(r.thresholds, p.edges.mode);
  EXPECT_NE(text.find("camera profile kinect_v1"), std::string::npos) << text;
}

TEST(DepthNoise, CameraProfilesLoadAndUnknownNamesAreErrors) {
  const RoiParams d4 = loadRoiParams(kConfigs + "/perception.yaml", "realsense_d4xx");
  EXPECT_EQ(d4.camera_profile, "realsense_d4xx");
  EXPECT_EQ(d4.edges.noise.profile, "realsense_d4xx");
  const RoiParams kinect = loadRoiParams(kConfigs + "/perception.yaml");
  EXPECT_NE(d4.edges.noise.profile_sigma_z_mm, kinect.edges.noise.profile_sigma_z_mm);
  EXPECT_ERROR_MENTIONS(loadRoiParams(kConfigs + "/perception.yaml", "kinect_v9"), "kinect_v9", "realsense_d4xx");
  vsgrasp::test::TempDir dir;
  std::ofstream(dir / "camera_profiles.yaml") << "profiles:\n  - name: x\n    technology: sonar\n";
  EXPECT_ERROR_MENTIONS(loadCameraProfiles(dir / "camera_profiles.yaml"), "camera_profiles.yaml", "technology");
}
