// The named stages of computeDepthEdges, mergeParts and splitSupportPlanes,
// each on a small synthetic input whose answer is known exactly.
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <opencv2/imgproc.hpp>
#include <random>

#include "../test_util.h"
#include "depth_edge_stages.h"
#include "part_merge_stages.h"
#include "support_plane_stages.h"
#include "vsgrasp/perception/part_merge.h"
#include "vsgrasp/perception/support_plane.h"

using namespace vsgrasp;

namespace {

constexpr float kStageNaN = std::numeric_limits<float>::quiet_NaN();

// The columns (or rows) of a CV_8UC1 image's line `index` that are set.
std::vector<int> setColumnsOfRow(const cv::Mat& m, int row) {
  std::vector<int> out;
  for (int u = 0; u < m.cols; ++u)
    if (m.at<uchar>(row, u)) out.push_back(u);
  return out;
}
std::vector<int> range(int first, int last) {
  std::vector<int> r(last - first + 1);
  std::iota(r.begin(), r.end(), first);
  return r;
}

// An organised cloud seen by a pinhole camera (f px, centre of the image)
// from a depth image in metres (NaN: missing).
Cloud stageCloud(const cv::Mat& depth_m, float f = 50.0f) {
  Cloud c;
  c.width = depth_m.cols, c.height = depth_m.rows;
  c.points.resize(std::size_t(depth_m.total()));
  c.is_dense = false;
  const float cx = 0.5f * float(depth_m.cols - 1), cy = 0.5f * float(depth_m.rows - 1);
  for (int v = 0; v < depth_m.rows; ++v)
    for (int u = 0; u < depth_m.cols; ++u) {
      PointT& p = c.points[std::size_t(v * depth_m.cols + u)];
      const float z = depth_m.at<float>(v, u);
      p.x = std::isfinite(z) ? (float(u) - cx) / f * z : kStageNaN;
      p.y = std::isfinite(z) ? (float(v) - cy) / f * z : kStageNaN;
      p.z = z;
      p.r = p.g = p.b = 128;
    }
  return c;
}

// Superpixels from a label image (0 = none), with their pixel counts.
Superpixels stageSuperpixels(const cv::Mat& labels) {
  Superpixels sp;
  sp.labels = labels.clone();
  double hi = 0;
  cv::minMaxLoc(labels, nullptr, &hi);
  sp.count = int(hi);
  sp.pixel_count.assign(sp.count + 1, 0);
  for (int i = 0; i < int(labels.total()); ++i) ++sp.pixel_count[labels.ptr<int>(0)[i]];
  sp.pixel_count[0] = 0;
  return sp;
}

}  // namespace

// ---- depth edges -----------------------------------------------------------

TEST(DepthEdgeStages, JumpEdgesLieExactlyWhereTheK1TapsStraddleTheStep) {
  // z = 1.0 m left of column 20, 1.1 m from it: D1_h = 100 mm / (2 k1) where
  // u - k1 < 20 <= u + k1, i.e. columns 17..22 for k1 = 3; zero elsewhere.
  cv::Mat depth(20, 40, CV_32FC1, cv::Scalar(1.0f));
  depth.colRange(20, 40).setTo(1.1f);
  DepthEdgeImages e;
  depth_edge_stages::firstDerivativesAndJumps(depth, 3, {0.0f, 6.0f}, e);  // fixed 6 mm/px
  for (int v : {0, 3, 10, 19}) EXPECT_EQ(setColumnsOfRow(e.jump_h, v), range(17, 22)) << "row " << v;
  EXPECT_EQ(cv::countNonZero(e.jump_v), 0);
  EXPECT_EQ(cv::countNonZero(e.jump_edges != e.jump_h), 0);
  EXPECT_EQ(cv::countNonZero(e.valid), 20 * 40);
  EXPECT_NEAR(e.d1_h.at<float>(10, 20), 100.0f / 6.0f, 1e-3);
  EXPECT_NEAR(e.d1_h.at<float>(10, 10), 0.0f, 1e-4);
  EXPECT_TRUE(std::isnan(e.d1_h.at<float>(10, 2)));  // a tap outside the image
  EXPECT_TRUE(std::isnan(e.d1_h.at<float>(10, 37)));
  EXPECT_TRUE(std::isnan(e.d1_v.at<float>(2, 10)));
  EXPECT_NEAR(e.d1_v.at<float>(10, 10), 0.0f, 1e-4);
}

TEST(DepthEdgeStages, AVerticalStepGivesVerticalJumpsAndDepthScalingRaisesTheThreshold) {
  cv::Mat depth(30, 48, CV_32FC1, cv::Scalar(1.0f));
  depth.rowRange(15, 30).setTo(1.1f);
  DepthEdgeImages e;
  depth_edge_stages::firstDerivativesAndJumps(depth, 2, {6.0f, 0.0f}, e);  // 6 mm/px x z^2
  EXPECT_EQ(cv::countNonZero(e.jump_h), 0);
  for (int v = 0; v < 30; ++v) EXPECT_EQ(cv::countNonZero(e.jump_v.row(v)), (v >= 13 && v <= 16) ? 48 : 0) << v;
  // The same 10 cm step at 2 m: 25 mm/px against 6 x 2^2 = 24: still a jump;
  // at 2.2 m the threshold is 29 mm/px and it is not.
  depth.setTo(2.0f);
  depth.rowRange(15, 30).setTo(2.1f);
  depth_edge_stages::firstDerivativesAndJumps(depth, 2, {6.0f, 0.0f}, e);
  EXPECT_EQ(cv::countNonZero(e.jump_v), 4 * 48);
  depth.setTo(2.2f);
  depth.rowRange(15, 30).setTo(2.3f);
  depth_edge_stages::firstDerivativesAndJumps(depth, 2, {6.0f, 0.0f}, e);
  EXPECT_EQ(cv::countNonZero(e.jump_v), 0);
}

TEST(DepthEdgeStages, MissingDepthIsNeitherValidNorAnEdge) {
  cv::Mat depth(20, 40, CV_32FC1, cv::Scalar(1.0f));
  depth.colRange(18, 22).setTo(kStageNaN);
  DepthEdgeImages e;
  depth_edge_stages::firstDerivativesAndJumps(depth, 3, {0.0f, 6.0f}, e);
  EXPECT_EQ(cv::countNonZero(e.valid), 20 * 36);
  EXPECT_EQ(cv::countNonZero(e.jump_edges), 0);
}

TEST(DepthEdgeStages, SecondDerivativeOfALinearFirstDerivativeIsItsSlope) {
  // D1 = 0.1 u mm/px along rows, 0.2 v along columns: D2 = 0.1 and 0.2 mm/px^2.
  cv::Mat d1_h(12, 30, CV_32FC1), d1_v(12, 30, CV_32FC1);
  for (int v = 0; v < 12; ++v)
    for (int u = 0; u < 30; ++u) d1_h.at<float>(v, u) = 0.1f * float(u), d1_v.at<float>(v, u) = 0.2f * float(v);
  cv::Mat d2_h, d2_v;
  depth_edge_stages::secondDerivatives(d1_h, d1_v, 2, d2_h, d2_v);
  EXPECT_NEAR(d2_h.at<float>(6, 15), 0.1f, 1e-5);
  EXPECT_NEAR(d2_v.at<float>(6, 15), 0.2f, 1e-5);
  EXPECT_TRUE(std::isnan(d2_h.at<float>(6, 1)));
  EXPECT_TRUE(std::isnan(d2_h.at<float>(6, 28)));
  EXPECT_TRUE(std::isnan(d2_v.at<float>(1, 15)));
  EXPECT_FALSE(std::isnan(d2_h.at<float>(0, 2)));  // rows do not limit a horizontal derivative
}

TEST(DepthEdgeStages, JumpMasksReachAlongTheirOwnDirectionOnly) {
  cv::Mat jump_h = cv::Mat::zeros(20, 40, CV_8UC1), jump_v = cv::Mat::zeros(20, 40, CV_8UC1);
  jump_h.at<uchar>(10, 20) = 255;
  jump_v.at<uchar>(8, 5) = 255;
  cv::Mat mask_h, mask_v;
  depth_edge_stages::jumpMasks(jump_h, jump_v, 4, mask_h, mask_v);
  EXPECT_EQ(setColumnsOfRow(mask_h, 10), range(16, 24));
  EXPECT_EQ(cv::countNonZero(mask_h), 9);
  EXPECT_EQ(cv::countNonZero(mask_v), 9);
  for (int v = 4; v <= 12; ++v) EXPECT_EQ(mask_v.at<uchar>(v, 5), 255) << v;
}

TEST(DepthEdgeStages, MaskedCreasesKeepBothSignsOutsideTheMaskOnly) {
  // 37 columns: two 16-pixel blocks and a 5-pixel tail.
  cv::Mat depth(4, 37, CV_32FC1, cv::Scalar(1.0f));
  cv::Mat d2_h(4, 37, CV_32FC1, cv::Scalar(0.0f)), d2_v(4, 37, CV_32FC1, cv::Scalar(0.0f));
  d2_h.col(5).setTo(0.3f);     // convex, above 0.2
  d2_h.col(12).setTo(-0.15f);  // concave, beyond -0.1
  d2_h.col(20).setTo(0.15f);   // convex but below 0.2
  d2_h.col(26).setTo(0.3f);    // convex, masked
  d2_h.col(34).setTo(-0.3f);   // concave, in the scalar tail
  d2_v.col(8).setTo(kStageNaN);
  cv::Mat crease_h = cv::Mat::zeros(4, 37, CV_8UC1), crease_v = cv::Mat::zeros(4, 37, CV_8UC1);
  crease_h.col(26).setTo(255);
  depth_edge_stages::maskedCreases(depth, d2_h, d2_v, {0.2f, 0.1f, false}, crease_h, crease_v);
  for (int v = 0; v < 4; ++v) EXPECT_EQ(setColumnsOfRow(crease_h, v), (std::vector<int>{5, 12, 34})) << v;
  EXPECT_EQ(cv::countNonZero(crease_v), 0);
  // Depth-scaled at 2 m the thresholds are 0.8 and 0.4: nothing passes.
  depth.setTo(2.0f);
  crease_h.setTo(0);
  depth_edge_stages::maskedCreases(depth, d2_h, d2_v, {0.2f, 0.1f, true}, crease_h, crease_v);
  EXPECT_EQ(cv::countNonZero(crease_h), 0);
}

TEST(DepthEdgeStages, ErosionThinsTheBandAndDropsSpecksWithoutCuttingTheLine) {
  cv::Mat crease_h = cv::Mat::zeros(15, 30, CV_8UC1), crease_v = cv::Mat::zeros(15, 30, CV_8UC1);
  crease_h.colRange(10, 13).setTo(255);  // a 3-px band across the rows...
  crease_h.at<uchar>(7, 10) = 0;         // ...one row of it narrower
  crease_h.at<uchar>(3, 25) = 255;       // a speck
  crease_v.rowRange(4, 7).setTo(255);
  depth_edge_stages::erodeCreases(3, crease_h, crease_v);
  for (int v = 0; v < 15; ++v)
    EXPECT_EQ(setColumnsOfRow(crease_h, v), v == 7 ? std::vector<int>{} : std::vector<int>{11}) << v;
  EXPECT_EQ(cv::countNonZero(crease_v), 30);
  EXPECT_EQ(cv::countNonZero(crease_v.row(5)), 30);
}

// The masks and the erosion are line morphology of their own; on 0/255
// images they must equal OpenCV's, borders included (outside counts for
// nothing), for every reach and size the parameters allow.
TEST(DepthEdgeStages, LineMorphologyEqualsOpenCvOnSparseMasks) {
  std::mt19937 rng(3);
  std::bernoulli_distribution set(0.08);
  cv::Mat a(37, 53, CV_8UC1), b(37, 53, CV_8UC1);  // odd sizes: vector blocks and tails
  for (int v = 0; v < a.rows; ++v)
    for (int u = 0; u < a.cols; ++u) a.at<uchar>(v, u) = set(rng) ? 255 : 0, b.at<uchar>(v, u) = set(rng) ? 0 : 255;
  for (const int reach : {0, 1, 4, 7, 30, 82}) {
    cv::Mat mask_h, mask_v, want_h, want_v;
    depth_edge_stages::jumpMasks(a, b, reach, mask_h, mask_v);
    cv::dilate(a, want_h, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * reach + 1, 1)));
    cv::dilate(b, want_v, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(1, 2 * reach + 1)));
    EXPECT_EQ(cv::countNonZero(mask_h != want_h), 0) << "reach " << reach;
    EXPECT_EQ(cv::countNonZero(mask_v != want_v), 0) << "reach " << reach;
  }
  for (const int size : {3, 5, 9, 63}) {
    cv::Mat crease_h = b.clone(), crease_v = b.clone(), want_h, want_v;
    depth_edge_stages::erodeCreases(size, crease_h, crease_v);
    cv::erode(b, want_h, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(size, 1)));
    cv::erode(b, want_v, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(1, size)));
    EXPECT_EQ(cv::countNonZero(crease_h != want_h), 0) << "size " << size;
    EXPECT_EQ(cv::countNonZero(crease_v != want_v), 0) << "size " << size;
  }
}

TEST(DepthEdgeStages, ContoursAreJumpsOrCreasesDilatedByASquare) {
  cv::Mat jump = cv::Mat::zeros(20, 20, CV_8UC1), crease = cv::Mat::zeros(20, 20, CV_8UC1);
  jump.at<uchar>(5, 5) = 255;
  crease.at<uchar>(12, 14) = 255;
  cv::Mat contours, dilated;
  depth_edge_stages::contoursAndDilation(jump, crease, 3, contours, dilated);
  EXPECT_EQ(cv::countNonZero(contours), 2);
  EXPECT_EQ(cv::countNonZero(dilated), 18);
  EXPECT_EQ(dilated.at<uchar>(4, 4), 255);
  EXPECT_EQ(dilated.at<uchar>(13, 15), 255);
  depth_edge_stages::contoursAndDilation(jump, crease, 1, contours, dilated);
  EXPECT_EQ(cv::countNonZero(dilated != contours), 0);
}

TEST(DepthEdgeStages, ComputeDepthEdgesIsTheStagesInOrder) {
  // A box edge (a crease) and a step (a jump): the composed stages give the same images.
  cv::Mat depth(40, 64, CV_32FC1);
  for (int v = 0; v < 40; ++v)
    for (int u = 0; u < 64; ++u)
      depth.at<float>(v, u) = u < 32 ? 1.0f - 0.004f * float(u) : 0.872f + 0.004f * float(u - 32);
  depth.rowRange(30, 40).setTo(1.2f);
  DepthEdgeParams p;
  p.mode = DepthEdgeParams::Mode::Fixed;
  DepthEdgeImages whole, staged;
  computeDepthEdges(depth, p, whole);
  namespace s = depth_edge_stages;
  s::firstDerivativesAndJumps(depth, p.k1_px, {0.0f, float(p.jump_threshold_mm_px)}, staged);
  s::secondDerivatives(staged.d1_h, staged.d1_v, p.k2_px, staged.d2_h, staged.d2_v);
  s::jumpMasks(staged.jump_h, staged.jump_v, p.k2_px + p.jump_mask_margin_px, staged.crease_h, staged.crease_v);
  s::maskedCreases(depth, staged.d2_h, staged.d2_v,
                   {float(p.convex_threshold_mm_px2), float(p.concave_threshold_mm_px2), false}, staged.crease_h,
                   staged.crease_v);
  s::erodeCreases(p.crease_erosion_px, staged.crease_h, staged.crease_v);
  cv::bitwise_or(staged.crease_h, staged.crease_v, staged.crease_edges);
  s::contoursAndDilation(staged.jump_edges, staged.crease_edges, p.contour_dilation_px, staged.contours,
                         staged.dilated_contours);
  EXPECT_GT(cv::countNonZero(whole.crease_edges), 0);  // the ridge at column 32
  EXPECT_GT(cv::countNonZero(whole.jump_edges), 0);    // the step at row 30
  using MatPair = std::pair<const cv::Mat*, const cv::Mat*>;
  for (const auto& [a, b] :
       {MatPair{&whole.jump_edges, &staged.jump_edges}, MatPair{&whole.crease_edges, &staged.crease_edges},
        MatPair{&whole.dilated_contours, &staged.dilated_contours}})
    EXPECT_EQ(cv::countNonZero(*a != *b), 0);
}

// ---- part merge --------------------------------------------------------------

namespace {

// Two parts side by side on rows [0, h): label 1 on columns [0, split), label 2
// on [split + gap, w); depth from `z(u)`.
struct TwoParts {
  cv::Mat depth, labels;
  Cloud cloud;
  Superpixels sp;
  template <typename DepthOfColumn>
  TwoParts(int w, int h, int split, int gap, DepthOfColumn z) : depth(h, w, CV_32FC1), labels(h, w, CV_32SC1) {
    for (int v = 0; v < h; ++v)
      for (int u = 0; u < w; ++u) {
        depth.at<float>(v, u) = z(u);
        labels.at<int>(v, u) = u < split ? 1 : (u >= split + gap ? 2 : 0);
      }
    cloud = stageCloud(depth);
    sp = stageSuperpixels(labels);
  }
  part_merge_stages::PartImage image() const {
    return {cloud, depth.ptr<float>(0), sp.labels.ptr<int>(0), depth.cols, depth.rows};
  }
};

SizeBounds looseBounds() {
  SizeBounds b;
  b.min_pixels = 1, b.max_pixels = 100000, b.max_width_m = 10.0, b.max_height_m = 10.0;
  return b;
}

}  // namespace

TEST(PartMergeStages, CandidatesLeaveOutTheLargeSuperpixels) {
  cv::Mat labels(10, 20, CV_32SC1, cv::Scalar(2));
  labels.colRange(0, 2).setTo(1);    // 20 px
  labels.colRange(18, 20).setTo(3);  // 20 px
  const Superpixels sp = stageSuperpixels(labels);
  const auto c = part_merge_stages::selectCandidates(sp, 50);
  EXPECT_EQ(c.label_of, (std::vector<int>{1, 3}));
  EXPECT_EQ(c.index_of, (std::vector<int>{-1, 0, -1, 1}));
  ASSERT_EQ(c.points.size(), 2u);
  EXPECT_EQ(c.points[0].indices.size(), 20u);
  EXPECT_EQ(c.points[1].indices.front(), 18);
  EXPECT_TRUE(std::is_sorted(c.points[1].indices.begin(), c.points[1].indices.end()));
}

TEST(PartMergeStages, ContactsFollowTheSharedBoundaryAndTheContourBand) {
  const DepthEdgeParams ep;  // band = 2 k1 + dilation = 9 px
  const PartMergeParams p;
  auto contactsOf = [&](const TwoParts& t) {
    const auto c = part_merge_stages::selectCandidates(t.sp, 100000);
    std::vector<part_merge_stages::Contact> contacts;
    part_merge_stages::findContacts(t.image(), c, ep, p, contacts);
    return contacts;
  };
  const auto flat = [](int) { return 1.0f; };
  const auto touching = contactsOf(TwoParts(40, 10, 15, 0, flat));
  ASSERT_EQ(touching.size(), 10u);  // one per row
  for (const auto& ct : touching) {
    EXPECT_EQ(ct.key, std::uint64_t(1));  // candidates 0 and 1
    EXPECT_EQ(ct.j - ct.i, 1);
    EXPECT_EQ(ct.i % 40, 14);
    EXPECT_FALSE(ct.jump);
  }
  const auto across_band = contactsOf(TwoParts(40, 10, 15, 8, flat));
  ASSERT_EQ(across_band.size(), 10u);
  EXPECT_EQ(across_band[0].j - across_band[0].i, 9);
  EXPECT_TRUE(contactsOf(TwoParts(40, 10, 15, 10, flat)).empty());  // farther apart than the band
  // A 20 cm step between them is a jump: no contact unless across_jumps allows the gap.
  const auto step = [](int u) { return u < 15 ? 1.0f : 1.2f; };
  EXPECT_TRUE(contactsOf(TwoParts(40, 10, 15, 0, step)).empty());
  PartMergeParams across = p;
  across.across_jumps = true;
  across.max_gap_m = 0.3;
  const TwoParts t(40, 10, 15, 0, step);
  const auto c = part_merge_stages::selectCandidates(t.sp, 100000);
  std::vector<part_merge_stages::Contact> contacts;
  part_merge_stages::findContacts(t.image(), c, ep, across, contacts);
  ASSERT_EQ(contacts.size(), 10u);
  EXPECT_TRUE(contacts[0].jump);
}

TEST(PartMergeStages, ChordProfileSeesABulgeAGrooveAndAFlatLine) {
  auto signOf = [](float middle) {
    std::vector<float> z(11, 1.0f);
    z[5] = middle;
    return part_merge_stages::chordProfileSign(z.data(), 0, 10, 1, 0.005f);
  };
  EXPECT_EQ(signOf(0.98f), 1);   // 2 cm in front of the chord
  EXPECT_EQ(signOf(1.02f), -1);  // 2 cm behind it
  EXPECT_EQ(signOf(1.003f), 0);  // within the 5 mm tolerance
  std::vector<float> z(11, 1.0f);
  z[0] = kStageNaN;
  z[5] = 0.9f;
  EXPECT_EQ(part_merge_stages::chordProfileSign(z.data(), 0, 10, 1, 0.005f), 0);  // an end without depth
}

TEST(PartMergeStages, ChordProfileCallsAStepBetweenTwoSurfacesAGrooveNotARidge) {
  // A nearer surface (1.00 m) ends and a farther one (1.04 m) goes on behind it:
  // in front of the chord on the near half, behind it on the far half.
  std::vector<float> z(11, 1.0f);
  for (int k = 6; k <= 10; ++k) z[k] = 1.04f;
  EXPECT_EQ(part_merge_stages::chordProfileSign(z.data(), 0, 10, 1, 0.005f), -1);
  // A ridge with noise under the tolerance behind the chord stays a ridge.
  std::vector<float> ridge = {1.0f, 0.99f, 0.98f, 0.97f, 0.96f, 0.95f, 0.96f, 0.97f, 0.98f, 1.003f, 1.0f};
  EXPECT_EQ(part_merge_stages::chordProfileSign(ridge.data(), 0, 10, 1, 0.005f), 1);
}

TEST(PartMergeStages, OutwardNormalFacesTheCameraAndNeedsAllTapsInTheLabel) {
  const TwoParts t(40, 20, 20, 0, [](int) { return 1.0f; });
  Eigen::Vector3f n;
  ASSERT_TRUE(part_merge_stages::outwardNormal(t.image(), 10 * 40 + 10, 1, 6, n));
  EXPECT_NEAR(n.z(), -1.0f, 1e-5);
  EXPECT_FALSE(part_merge_stages::outwardNormal(t.image(), 10 * 40 + 16, 1, 6, n));  // a tap in label 2
  EXPECT_FALSE(part_merge_stages::outwardNormal(t.image(), 3 * 40 + 10, 1, 6, n));   // a tap outside the image
}

TEST(PartMergeStages, ARidgeIsAConvexConnectionAndAValleyIsNot) {
  const DepthEdgeParams ep;
  const PartMergeParams p;
  auto convex = [&](float slope) {  // depth 1 m at the shared edge, +slope per px away from it
    const TwoParts t(60, 30, 30, 0, [slope](int u) { return 1.0f + slope * std::abs(float(u) - 29.5f); });
    const auto c = part_merge_stages::selectCandidates(t.sp, 100000);
    std::vector<part_merge_stages::Contact> contacts;
    part_merge_stages::findContacts(t.image(), c, ep, p, contacts);
    EXPECT_EQ(contacts.size(), 30u);
    return part_merge_stages::isConvexConnection(t.image(), c, contacts.data(), contacts.data() + contacts.size(), p,
                                                 0.002f);
  };
  EXPECT_TRUE(convex(0.004f));    // the edge nearest the camera: a box's edge
  EXPECT_FALSE(convex(-0.004f));  // the edge farthest: where an object stands on the table
  EXPECT_TRUE(convex(0.0f));      // one flat surface with a spurious crease
}

TEST(PartMergeStages, ContactPairsComeByDecreasingCountAboveTheMinimum) {
  std::vector<part_merge_stages::Contact> contacts;
  auto add = [&](int a, int c, int n) {
    for (int k = 0; k < n; ++k) contacts.push_back({std::uint64_t(a) << 32 | std::uint64_t(c), k, k + 1, 1, false});
  };
  add(0, 1, 3);
  add(0, 2, 10);
  add(1, 2, 1);
  const auto pairs = part_merge_stages::contactPairs(contacts, 2);
  ASSERT_EQ(pairs.size(), 2u);
  EXPECT_EQ(pairs[0].count, 10);
  EXPECT_EQ(pairs[0].a, 0);
  EXPECT_EQ(pairs[0].c, 2);
  EXPECT_EQ(pairs[0].begin, 3u);
  EXPECT_EQ(pairs[0].end, 13u);
  EXPECT_EQ(pairs[1].count, 3);
  EXPECT_EQ(pairs[1].c, 1);
}

TEST(PartMergeStages, TouchingPartsMergeWithinTheBoundsAndClustersArePixelOrdered) {
  const DepthEdgeParams ep;
  const PartMergeParams p;
  const TwoParts t(40, 20, 20, 0, [](int) { return 1.0f; });
  auto c = part_merge_stages::selectCandidates(t.sp, 100000);
  std::vector<part_merge_stages::Contact> contacts;
  part_merge_stages::findContacts(t.image(), c, ep, p, contacts);
  const auto pairs = part_merge_stages::contactPairs(contacts, p.min_contact_px);
  SizeBounds b = looseBounds();
  b.max_pixels = 799;  // one pixel short of the union
  std::vector<int> parent = part_merge_stages::mergeTouchingParts(t.image(), c, contacts, pairs, p, b, {}, 2.0);
  EXPECT_EQ(parent, (std::vector<int>{0, 1}));
  b.max_width_m = b.max_height_m = 0.5;  // the union is 0.8 m wide, each part 0.4 m
  b.max_pixels = 800;
  EXPECT_EQ(part_merge_stages::mergeTouchingParts(t.image(), c, contacts, pairs, p, b, {}, 2.0),
            (std::vector<int>{0, 1}));
  parent = part_merge_stages::mergeTouchingParts(t.image(), c, contacts, pairs, p, looseBounds(), {}, 2.0);
  EXPECT_EQ(parent, (std::vector<int>{0, 0}));
  std::vector<std::vector<int>> groups;
  const auto clusters = part_merge_stages::clustersOfGroups(parent, c, &groups);
  ASSERT_EQ(clusters.size(), 1u);
  EXPECT_EQ(clusters[0].indices.size(), 800u);
  EXPECT_TRUE(std::is_sorted(clusters[0].indices.begin(), clusters[0].indices.end()));
  EXPECT_EQ(groups, (std::vector<std::vector<int>>{{1, 2}}));
}

TEST(PartMergeStages, AThinPartBetweenTwoIsJudgedOnTheDepthBeyondIt) {
  // Parts 1 and 2 with a 3 px part between them (columns 28-30), too thin for
  // its normals: a speckle fragment along an occluding step, or the rounded
  // edge of a box between two faces. Its contacts are judged on the depth
  // profile from part 1 to part 2.
  const DepthEdgeParams ep;
  const PartMergeParams p;
  auto joined = [&](auto z) {
    cv::Mat depth(30, 60, CV_32FC1), labels(30, 60, CV_32SC1);
    for (int v = 0; v < 30; ++v)
      for (int u = 0; u < 60; ++u) depth.at<float>(v, u) = z(u), labels.at<int>(v, u) = u < 28 ? 1 : u <= 30 ? 3 : 2;
    const Cloud cloud = stageCloud(depth);
    const Superpixels sp = stageSuperpixels(labels);
    for (const auto& c : mergeParts(cloud, depth, sp, ep, p, looseBounds(), std::nullopt, 1.0)) {
      const bool has1 = std::count(c.indices.begin(), c.indices.end(), 0) > 0;
      const bool has2 = std::count(c.indices.begin(), c.indices.end(), 59) > 0;
      if (has1 || has2) return has1 && has2;
    }
    return false;
  };
  // A step: a near surface at 1 m, ramping over the thin part (5.5 mm per px,
  // under a jump) to a surface 2.2 cm behind.
  EXPECT_FALSE(joined([](int u) { return 1.0f + 0.0055f * float(std::clamp(u - 27, 0, 4)); }));
  // A ridge with the thin part at its crest: one object.
  EXPECT_TRUE(joined([](int u) { return 1.0f + 0.004f * std::abs(float(u) - 29.0f); }));
}

TEST(PartMergeStages, MergePartsJoinsTouchingPartsAndLeavesSeparatedOnesApart) {
  const DepthEdgeParams ep;
  const PartMergeParams p;
  auto clustersOf = [&](int gap, float slope) {
    const TwoParts t(60, 30, 30, gap, [slope](int u) { return 1.0f + slope * std::abs(float(u) - 29.5f); });
    return mergeParts(t.cloud, t.depth, t.sp, ep, p, looseBounds(), std::nullopt, 2.0).size();
  };
  EXPECT_EQ(clustersOf(0, 0.0f), 1u);     // touching, one flat surface
  EXPECT_EQ(clustersOf(0, 0.004f), 1u);   // touching at a convex edge
  EXPECT_EQ(clustersOf(0, -0.004f), 2u);  // touching at a concave edge
  EXPECT_EQ(clustersOf(12, 0.0f), 2u);    // separated by more than the contour band
}

// ---- support planes --------------------------------------------------------------

namespace {

// A w x h frame seen with f = 300 px: the plane z = z0 + slope y (m), label 1
// everywhere, with boxes (pixel rectangles at a depth) standing in front of it.
struct TableFrame {
  cv::Mat depth;
  Cloud cloud;
  Superpixels sp;
  TableFrame(int w, int h, float z0, float slope, const std::vector<std::pair<cv::Rect, float>>& boxes = {})
      : depth(h, w, CV_32FC1) {
    const float f = 300.0f, cy = 0.5f * float(h - 1);
    for (int v = 0; v < h; ++v) depth.row(v).setTo(z0 / (1.0f - slope * (float(v) - cy) / f));
    for (const auto& [rect, z] : boxes) depth(rect).setTo(z);
    cloud = stageCloud(depth, f);
    sp = stageSuperpixels(cv::Mat(h, w, CV_32SC1, cv::Scalar(1)));
  }
};

}  // namespace

TEST(SupportPlaneStages, LargeRegionsAreTheSuperpixelsAboveTheBound) {
  cv::Mat labels(10, 30, CV_32SC1, cv::Scalar(1));
  labels.colRange(10, 30).setTo(2);
  labels.colRange(25, 30).setTo(3);
  const Superpixels sp = stageSuperpixels(labels);  // 100, 150, 50 px
  std::vector<support_plane_stages::Region> members;
  EXPECT_EQ(support_plane_stages::largeRegions(sp, 60, members), (std::vector<int>{1, 2}));
  EXPECT_EQ(support_plane_stages::pixelCount(members[0]), 100u);
  EXPECT_EQ(support_plane_stages::pixelCount(members[1]), 150u);
  ASSERT_EQ(members[1].size(), 10u);  // one run a row
  EXPECT_EQ(members[1].front().row, 0);
  EXPECT_EQ(members[1].front().begin, 10);
  EXPECT_EQ(members[1].front().end, 25);
  EXPECT_TRUE(support_plane_stages::largeRegions(sp, 150, members).empty());
}

TEST(SupportPlaneStages, SampleRegionTakesAnEvenSubsampleOfTheValidPixels) {
  cv::Mat depth(50, 100, CV_32FC1, cv::Scalar(1.0f));
  depth.at<float>(0, 0) = kStageNaN;
  const Cloud cloud = stageCloud(depth);
  support_plane_stages::Region region;  // the whole image, 5000 px
  for (int v = 0; v < 50; ++v) region.push_back({v, 0, 100});
  std::vector<Eigen::Vector3f> pts;
  std::vector<int> pixels;
  support_plane_stages::sampleRegion(cloud, region, pts, pixels);
  ASSERT_EQ(pts.size(), 2499u);  // every 2nd of 5000, the first has no depth
  EXPECT_EQ(pixels.front(), 2);
  EXPECT_EQ(pixels.back(), 4998);
  EXPECT_EQ(pts.size(), pixels.size());
}

TEST(SupportPlaneStages, FitSupportPlaneFindsTheTableAmongOutliers) {
  // 400 points on z = 1 + 0.2 y, 100 points 5-10 cm in front of it.
  std::vector<Eigen::Vector3f> pts;
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> xy(-0.3f, 0.3f), off(0.05f, 0.10f);
  for (int k = 0; k < 500; ++k) {
    const float x = xy(rng), y = xy(rng);
    pts.emplace_back(x, y, 1.0f + 0.2f * y - (k % 5 == 4 ? off(rng) : 0.0f));
  }
  std::size_t inliers = 0;
  const support_plane_stages::Plane plane = support_plane_stages::fitSupportPlane(pts, {0.008f, 0.0f}, 100, inliers);
  EXPECT_EQ(inliers, 400u);
  const Eigen::Vector3f expected = Eigen::Vector3f(0.0f, 0.2f, -1.0f).normalized();  // towards the camera
  EXPECT_GT(plane.n.dot(expected), 0.9999f);
  EXPECT_NEAR(plane.d, 1.0f / Eigen::Vector3f(0.0f, 0.2f, -1.0f).norm(), 1e-4);
  EXPECT_GT(plane.d, 0.0f);  // the camera on the positive side
}

TEST(SupportPlaneStages, MarkInFrontCutsWhatStandsOnThePlaneOnly) {
  const TableFrame t(80, 60, 1.0f, 0.5f, {{cv::Rect(10, 10, 20, 20), 0.85f}});
  std::vector<support_plane_stages::Region> members;
  const auto labels = support_plane_stages::largeRegions(t.sp, 1000, members);
  ASSERT_EQ(labels.size(), 1u);
  std::vector<Eigen::Vector3f> pts;
  std::vector<int> pixels;
  support_plane_stages::sampleRegion(t.cloud, members[0], pts, pixels);
  std::size_t inliers = 0;
  const support_plane_stages::Tolerance tol{0.008f, 0.008f};
  const auto plane = support_plane_stages::fitSupportPlane(pts, tol, 100, inliers);
  cv::Mat L = t.sp.labels.clone();
  support_plane_stages::markInFront(t.cloud, t.depth, members[0], pts, pixels, plane, tol, -1, L.ptr<int>(0));
  EXPECT_EQ(cv::countNonZero(L == -1), 400);
  EXPECT_EQ(cv::countNonZero(L(cv::Rect(10, 10, 20, 20)) == -1), 400);
}

TEST(SupportPlaneStages, CutComponentsSplitAtDepthJumpsAndSmallOnesStayWithThePlane) {
  const TableFrame t(80, 60, 1.0f, 0.0f);
  cv::Mat depth = t.depth.clone();
  depth(cv::Rect(10, 10, 20, 20)).setTo(0.9f);
  depth(cv::Rect(30, 10, 20, 20)).setTo(0.8f);  // touching the first in the image, 10 cm nearer
  depth(cv::Rect(60, 40, 5, 5)).setTo(0.9f);    // 25 px
  Superpixels sp = t.sp;
  sp.labels = t.sp.labels.clone();
  for (const cv::Rect& r : {cv::Rect(10, 10, 40, 20), cv::Rect(60, 40, 5, 5)}) sp.labels(r).setTo(-1);
  support_plane_stages::Region region;  // the whole image
  for (int v = 0; v < 60; ++v) region.push_back({v, 0, 80});
  const int kept = support_plane_stages::splitCutComponents(depth, region, -1, 1, 300, DepthEdgeParams{}, sp);
  EXPECT_EQ(kept, 2);
  EXPECT_EQ(sp.count, 3);
  EXPECT_EQ(sp.pixel_count, (std::vector<int>{0, 80 * 60 - 800, 400, 400}));
  EXPECT_EQ(cv::countNonZero(sp.labels(cv::Rect(10, 10, 20, 20)) == 2), 400);
  EXPECT_EQ(cv::countNonZero(sp.labels(cv::Rect(30, 10, 20, 20)) == 3), 400);
  EXPECT_EQ(cv::countNonZero(sp.labels(cv::Rect(60, 40, 5, 5)) == 1), 25);  // too small: back to the plane
}

TEST(SupportPlaneStages, TwoPlanesGiveTwoSupportsAndTheBoxOnOneIsCutOut) {
  // Left half a table at 1.0 m with a box at 0.9 m on it, right half a wall
  // at 1.5 m: two superpixels too large to be candidates, both planar.
  TableFrame t(80, 60, 1.0f, 0.0f, {{cv::Rect(10, 20, 20, 20), 0.9f}});
  t.depth.colRange(40, 80).setTo(1.5f);
  t.cloud = stageCloud(t.depth, 300.0f);
  cv::Mat labels(60, 80, CV_32SC1, cv::Scalar(1));
  labels.colRange(40, 80).setTo(2);
  t.sp = stageSuperpixels(labels);
  const SupportPlaneParams p;
  const SupportPlaneReport r = splitSupportPlanes(t.cloud, t.depth, 1000, 2.0, DepthEdgeParams{}, p, t.sp);
  EXPECT_EQ(r.planes, 2);
  EXPECT_EQ(r.cut_regions, 1);
  EXPECT_EQ(t.sp.count, 3);
  EXPECT_EQ(t.sp.pixel_count, (std::vector<int>{0, 2400 - 400, 2400, 400}));
  EXPECT_EQ(cv::countNonZero(t.sp.labels(cv::Rect(10, 20, 20, 20)) == 3), 400);
}
