// The pcl::FilterIndices contract, checked the way PCL's own filter tests
// check pcl::CropBox and pcl::PassThrough, for the project's three filters:
// DepthEdgeFilter, CylinderSizeFilter and FingerSpaceFilter. Each runs on a
// small hand-made organised cloud whose "inside" set is known by
// construction, and expectContract() asserts, in both polarities:
//  - filter(indices) returns exactly the expected points, in input order, and
//    getRemovedIndices() exactly the rest of the input (disjoint, complete);
//  - setNegative(true) swaps them, except that non-finite points are removed
//    in both modes (as pcl::PassThrough);
//  - setIndices() restricts both lists to the given indices;
//  - setKeepOrganized(true) + filter(cloud) keeps the input's size, sets the
//    removed points' x, y, z to NaN or the user filter value (colour kept) and
//    leaves every other point as it was;
//  - filter(cloud) without it gives the kept points in order;
//  - Ptr / ConstPtr work, also through pcl::FilterIndices<PointT>::Ptr.
#include <gtest/gtest.h>
#include <pcl/common/point_tests.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <numeric>
#include <set>
#include <type_traits>

#include "../test_util.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/perception/cylinder_size_filter.h"
#include "vsgrasp/perception/depth_edge_filter.h"
#include "vsgrasp/perception/finger_space_filter.h"

using namespace vsgrasp;

namespace {

using PointT = pcl::PointXYZRGBA;
using Cloud = pcl::PointCloud<PointT>;
using IndexSet = std::set<pcl::index_t>;
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

static_assert(std::is_same_v<DepthEdgeFilter<PointT>::Ptr, std::shared_ptr<DepthEdgeFilter<PointT>>>);
static_assert(std::is_same_v<DepthEdgeFilter<PointT>::ConstPtr, std::shared_ptr<const DepthEdgeFilter<PointT>>>);
static_assert(std::is_same_v<CylinderSizeFilter<PointT>::Ptr, std::shared_ptr<CylinderSizeFilter<PointT>>>);
static_assert(std::is_same_v<CylinderSizeFilter<PointT>::ConstPtr, std::shared_ptr<const CylinderSizeFilter<PointT>>>);
static_assert(std::is_same_v<FingerSpaceFilter<PointT>::Ptr, std::shared_ptr<FingerSpaceFilter<PointT>>>);
static_assert(std::is_same_v<FingerSpaceFilter<PointT>::ConstPtr, std::shared_ptr<const FingerSpaceFilter<PointT>>>);

// A w x h organised cloud; `point(u, v)` fills each pixel.
Cloud::Ptr grid(int w, int h, const std::function<PointT(int, int)>& point) {
  auto c = std::make_shared<Cloud>(w, h);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) (*c)(u, v) = point(u, v);
  c->is_dense = false;
  return c;
}

PointT colouredPoint(float x, float y, float z, std::uint8_t grey) {
  PointT p;
  p.x = x, p.y = y, p.z = z;
  p.r = p.g = p.b = grey;
  p.a = 255;
  return p;
}

void makeMissing(Cloud& c, int u, int v) { c(u, v).x = c(u, v).y = c(u, v).z = kNaN; }

// Pixel index sets written as rectangles (inclusive bounds).
IndexSet rect(int w, int u0, int u1, int v0, int v1) {
  IndexSet s;
  for (int v = v0; v <= v1; ++v)
    for (int u = u0; u <= u1; ++u) s.insert(v * w + u);
  return s;
}

// Setindices in reverse order, so that "in input order" differs from sorted.
pcl::IndicesPtr reversed(const IndexSet& s) { return std::make_shared<pcl::Indices>(s.rbegin(), s.rend()); }

bool same(float a, float b) { return (std::isnan(a) && std::isnan(b)) || a == b; }

template <typename F>
using Maker = std::function<std::shared_ptr<F>(bool extract_removed_indices)>;  // F::Ptr

// The whole contract for one filter: `make` returns it configured, input cloud
// set; `subset` (null: the whole cloud) goes to setIndices(); `inside` is the
// expected positive result (finite points only).
template <typename F>
void expectContract(const std::function<std::shared_ptr<F>(bool)>& make, const Cloud& cloud,
                    const pcl::IndicesPtr& subset, const IndexSet& inside) {
  pcl::Indices input(cloud.size());
  std::iota(input.begin(), input.end(), 0);
  if (subset) input = *subset;
  // The expectation, in input order.
  pcl::Indices in, out, neg_in, neg_out;
  for (const auto i : input) {
    ASSERT_TRUE(!inside.count(i) || pcl::isFinite(cloud[i])) << "test bug: non-finite point " << i << " inside";
    (inside.count(i) ? in : out).push_back(i);
    (!inside.count(i) && pcl::isFinite(cloud[i]) ? neg_in : neg_out).push_back(i);
  }
  ASSERT_FALSE(in.empty());
  ASSERT_FALSE(neg_in.empty());
  for (const bool negative : {false, true}) {
    SCOPED_TRACE(negative ? "negative" : "positive");
    const pcl::Indices& kept = negative ? neg_in : in;
    const pcl::Indices& removed = negative ? neg_out : out;
    auto configure = [&](bool extract) {
      typename F::Ptr f = make(extract);
      if (subset) f->setIndices(subset);
      f->setNegative(negative);
      return f;
    };

    // Indices and removed indices: a partition of the input.
    typename F::Ptr f = configure(true);
    pcl::Indices got;
    f->filter(got);
    EXPECT_EQ(got, kept);
    EXPECT_EQ(*f->getRemovedIndices(), removed);
    EXPECT_EQ(got.size() + f->getRemovedIndices()->size(), input.size());
    f->filter(got);  // a second run replaces, never appends
    EXPECT_EQ(got, kept);
    EXPECT_EQ(*f->getRemovedIndices(), removed);
    pcl::PointIndices pi;
    f->getRemovedIndices(pi);
    EXPECT_EQ(pi.indices, removed);
    // Without extract_removed_indices the same points (the filters' fast paths).
    pcl::Indices plain;
    configure(false)->filter(plain);
    EXPECT_EQ(plain, kept);

    // Through the PCL base class and the const alias.
    typename pcl::FilterIndices<PointT>::Ptr base = configure(true);
    pcl::Indices via_base;
    base->filter(via_base);
    EXPECT_EQ(via_base, kept);
    const typename F::ConstPtr c = std::static_pointer_cast<F>(base);
    EXPECT_EQ(*c->getRemovedIndices(), removed);
    EXPECT_EQ(c->getNegative(), negative);

    // Organised output, default NaN and a user value; the first built without
    // extract_removed_indices, which PCL then switches on itself (with a warning).
    for (const float value : {kNaN, -7.0f}) {
      SCOPED_TRACE("user filter value " + std::to_string(value));
      typename F::Ptr g = configure(!std::isnan(value));
      g->setKeepOrganized(true);
      if (!std::isnan(value)) g->setUserFilterValue(value);
      Cloud organised;
      g->filter(organised);
      ASSERT_EQ(organised.width, cloud.width);
      ASSERT_EQ(organised.height, cloud.height);
      ASSERT_EQ(organised.size(), cloud.size());
      EXPECT_EQ(*g->getRemovedIndices(), removed);
      std::vector<char> is_removed(cloud.size(), 0);
      for (const auto i : removed) is_removed[i] = 1;
      int wrong = 0;
      for (std::size_t i = 0; i < cloud.size(); ++i) {
        const PointT &o = organised[i], &p = cloud[i];
        const bool ok = is_removed[i] ? same(o.x, value) && same(o.y, value) && same(o.z, value)
                                      : same(o.x, p.x) && same(o.y, p.y) && same(o.z, p.z);
        if (!ok || o.rgba != p.rgba) ++wrong;
      }
      EXPECT_EQ(wrong, 0);
      if (std::isnan(value)) {
        EXPECT_FALSE(organised.is_dense);
      }
    }

    // Unorganised output: the kept points, in order.
    Cloud flat;
    f->filter(flat);
    ASSERT_EQ(flat.size(), kept.size());
    for (std::size_t k = 0; k < kept.size(); ++k) {
      EXPECT_EQ(flat[k].getVector3fMap(), cloud[kept[k]].getVector3fMap());
      EXPECT_EQ(flat[k].rgba, cloud[kept[k]].rgba);
    }
  }
}

// --- DepthEdgeFilter: a depth step of 0.3 m between columns 11 and 12 -------------------------------------------

constexpr int kEdgeW = 24, kEdgeH = 16;

Cloud::Ptr stepCloud() {
  auto c = grid(kEdgeW, kEdgeH, [](int u, int v) {
    return colouredPoint((u - 12) * 0.002f, (v - 8) * 0.002f, u < 12 ? 1.0f : 1.3f, std::uint8_t(10 * u));
  });
  makeMissing(*c, 3, 8);   // off the step
  makeMissing(*c, 13, 5);  // beside it: (12, 5) loses its derivative tap
  return c;
}

DepthEdgeFilter<PointT>::Ptr edgeFilter(const Cloud::ConstPtr& cloud, bool extract) {
  auto f = std::make_shared<DepthEdgeFilter<PointT>>(extract);
  DepthEdgeParams p;
  p.k1_px = 1;  // D1(u) = (z(u+1) - z(u-1)) / 2: columns 11 and 12 see the step
  p.mode = DepthEdgeParams::Mode::Fixed;
  p.jump_threshold_mm_px = 6.0;  // the step gives 150 mm/px
  p.use_creases = false;
  p.contour_dilation_px = 1;
  f->setParams(p);
  f->setInputCloud(cloud);
  return f;
}

// --- CylinderSizeFilter: five rectangular clusters on a plane 1 m away, 1 cm pitch ---------------------------------

constexpr int kSizeW = 20, kSizeH = 10;

Cloud::Ptr planeCloud() {
  auto c = grid(kSizeW, kSizeH, [](int u, int v) {
    return colouredPoint((u - 10) * 0.01f, (v - 5) * 0.01f, 1.0f, std::uint8_t(100 + v));
  });
  makeMissing(*c, 2, 2);  // in cluster A
  return c;
}

std::vector<pcl::PointIndices> planeClusters() {
  auto cluster = [](const IndexSet& s) {
    pcl::PointIndices pi;
    pi.indices.assign(s.begin(), s.end());
    return pi;
  };
  return {
      cluster(rect(kSizeW, 1, 4, 1, 3)),    // A: 12 points (one missing), 3 cm wide: accepted
      cluster(rect(kSizeW, 1, 2, 6, 7)),    // B: 4 points: too few
      cluster(rect(kSizeW, 8, 13, 1, 5)),   // C: 30 points: too many
      cluster(rect(kSizeW, 15, 19, 6, 8)),  // D: 15 points, 4 cm wide: accepted
      cluster(rect(kSizeW, 5, 12, 8, 9)),   // E: 16 points, 7 cm wide: too wide
  };
}

SizeBounds planeBounds() {
  SizeBounds b;
  b.min_pixels = 10, b.max_pixels = 20;
  b.max_width_m = 0.05;
  return b;
}

// --- FingerSpaceFilter: a dark patch 0.55 m away, partly inside E_2 ------------------------------------------------

constexpr int kFingerW = 40, kFingerH = 30;

PinholeIntrinsics fingerIntrinsics() {
  PinholeIntrinsics k;
  k.width = kFingerW, k.height = kFingerH;
  k.fx = k.fy = 100.0;
  k.cx = 10.0, k.cy = 15.0;
  return k;
}

// E_2 = x [0.07, 0.13], y [-0.03, 0.03], z [-0.11, 0.01] in G; G is the camera frame moved 0.6 m forward, so
// on the patch (z = 0.55 m, x = (u - 10) 5.5 mm, y = (v - 15) 5.5 mm) it holds for u 23..33, v 10..20.
FingerGeometry fingerGeometry() {
  FingerGeometry g;
  g.gripper_width_m = 0.2, g.finger_width_m = 0.04, g.finger_thickness_m = 0.04, g.finger_length_m = 0.1;
  g.max_error_m = 0.01;
  return g;
}

Cloud::Ptr fingerCloud() {
  const PinholeIntrinsics k = fingerIntrinsics();
  auto c = grid(kFingerW, kFingerH, [&](int u, int v) {
    const bool patch = u >= 18 && u <= 36 && v >= 8 && v <= 22;
    const double z = patch ? 0.55 : 0.9;
    const Eigen::Vector3d p = k.backproject(u, v, z);
    // Dark: the patch but rows 12-13, and the background left and right (outside E_2 in depth).
    const bool dark = patch ? (v != 12 && v != 13) : (u < 6 || u > 33);
    return colouredPoint(float(p.x()), float(p.y()), float(p.z()), dark ? 20 : 200);
  });
  makeMissing(*c, 28, 15);  // dark and in E_2's pixels, but no depth
  return c;
}

FingerSpaceFilter<PointT>::Ptr fingerFilter(const Cloud::ConstPtr& cloud, bool extract) {
  auto f = std::make_shared<FingerSpaceFilter<PointT>>(extract);
  f->setInputCloud(cloud);
  f->setIntrinsics(fingerIntrinsics());
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(0, 0, 0.6);
  f->setGripperPose(T);
  f->setSpace(fingerGeometry(), 2);
  f->setMaxIntensity(60);
  return f;
}

}  // namespace

TEST(FilterContract, DepthEdgeFilterInsideIsTheValidPointsOnContours) {
  const Cloud::Ptr cloud = stepCloud();
  IndexSet inside = rect(kEdgeW, 11, 12, 0, kEdgeH - 1);
  inside.erase(5 * kEdgeW + 12);  // its right tap has no depth: never an edge
  const Maker<DepthEdgeFilter<PointT>> make = [&](bool extract) { return edgeFilter(cloud, extract); };
  {
    SCOPED_TRACE("whole cloud");
    expectContract(make, *cloud, nullptr, inside);
  }
  {
    SCOPED_TRACE("setIndices: columns 9-14, rows 2-12");
    // Outside points count as missing depth; the step stays inside the subset.
    IndexSet sub_inside = rect(kEdgeW, 11, 12, 2, 12);
    sub_inside.erase(5 * kEdgeW + 12);
    expectContract(make, *cloud, reversed(rect(kEdgeW, 9, 14, 2, 12)), sub_inside);
  }
  {
    SCOPED_TRACE("setIndices: columns 12-14 (the step's left side missing)");
    // Column 12's left tap is outside: no edge remains, so the filter keeps nothing.
    auto f = edgeFilter(cloud, true);
    f->setIndices(reversed(rect(kEdgeW, 12, 14, 0, kEdgeH - 1)));
    pcl::Indices got;
    f->filter(got);
    EXPECT_TRUE(got.empty());
    EXPECT_EQ(f->getRemovedIndices()->size(), 3u * kEdgeH);
  }
  // The edge images the ROI pipeline reads agree with the indices.
  auto f = edgeFilter(cloud, false);
  ASSERT_TRUE(f->computeEdges());
  EXPECT_EQ(cv::countNonZero(f->getEdgeImages().dilated_contours), int(inside.size()));
}

TEST(FilterContract, CylinderSizeFilterInsideIsThePointsOfAcceptedClusters) {
  const Cloud::Ptr cloud = planeCloud();
  const std::vector<pcl::PointIndices> clusters = planeClusters();
  const Maker<CylinderSizeFilter<PointT>> make = [&](bool extract) {
    auto f = std::make_shared<CylinderSizeFilter<PointT>>(extract);
    f->setInputCloud(cloud);
    f->setClusters(clusters);
    f->setBounds(planeBounds());
    f->setUpVector(Eigen::Vector3f::UnitY());
    return f;
  };
  using V = RegionVerdict;
  {
    SCOPED_TRACE("whole cloud");
    IndexSet inside = rect(kSizeW, 1, 4, 1, 3);                        // A
    inside.erase(2 * kSizeW + 2);                                      // its missing point
    for (const auto i : rect(kSizeW, 15, 19, 6, 8)) inside.insert(i);  // D
    expectContract(make, *cloud, nullptr, inside);
    auto f = make(false);
    std::vector<Roi> rois;
    f->filter(rois);
    EXPECT_EQ(f->getVerdicts(),
              (std::vector<V>{V::Accepted, V::TooFewPixels, V::TooManyPixels, V::Accepted, V::WrongWidth}));
    ASSERT_EQ(rois.size(), 2u);
    EXPECT_EQ(rois[0].cluster, 0);
    EXPECT_EQ(rois[0].pixel_count, 12);  // regions keep their missing points
    EXPECT_EQ(rois[0].bbox, cv::Rect(1, 1, 4, 3));
    EXPECT_EQ(rois[1].cluster, 3);
    EXPECT_EQ(rois[1].indices, clusters[3].indices);
  }
  {
    SCOPED_TRACE("setIndices: columns 0-9");
    // Cluster points outside do not exist: C shrinks to 10 points (accepted), E to 5 cm x 2 rows (accepted),
    // D to nothing.
    const IndexSet sub = rect(kSizeW, 0, 9, 0, kSizeH - 1);
    IndexSet inside = rect(kSizeW, 1, 4, 1, 3);
    inside.erase(2 * kSizeW + 2);
    for (const auto i : rect(kSizeW, 8, 9, 1, 5)) inside.insert(i);
    for (const auto i : rect(kSizeW, 5, 9, 8, 9)) inside.insert(i);
    expectContract(make, *cloud, reversed(sub), inside);
    auto f = make(false);
    f->setIndices(reversed(sub));
    std::vector<Roi> rois;
    f->filter(rois);
    EXPECT_EQ(f->getVerdicts(),
              (std::vector<V>{V::Accepted, V::TooFewPixels, V::Accepted, V::TooFewPixels, V::Accepted}));
    ASSERT_EQ(rois.size(), 3u);
    EXPECT_EQ(rois[1].pixel_count, 10);
    EXPECT_EQ(rois[1].bbox, cv::Rect(8, 1, 2, 5));
    EXPECT_EQ(rois[2].bbox, cv::Rect(5, 8, 5, 2));
  }
  // A cluster index outside the cloud is a clear error.
  std::vector<pcl::PointIndices> bad = clusters;
  bad[1].indices.push_back(kSizeW * kSizeH);
  auto f = make(false);
  f->setClusters(bad);
  pcl::Indices got;
  EXPECT_ERROR_MENTIONS(f->filter(got), "cluster 1", "outside the cloud");
}

TEST(FilterContract, FingerSpaceFilterInsideIsTheDarkPointsInTheFingerSpace) {
  const Cloud::Ptr cloud = fingerCloud();
  const Maker<FingerSpaceFilter<PointT>> make = [&](bool extract) { return fingerFilter(cloud, extract); };
  auto insideRows = [](int v0, int v1) {
    IndexSet s = rect(kFingerW, 23, 33, v0, v1);
    for (int u = 23; u <= 33; ++u) s.erase(12 * kFingerW + u), s.erase(13 * kFingerW + u);  // bright rows
    s.erase(15 * kFingerW + 28);                                                            // no depth
    return s;
  };
  {
    SCOPED_TRACE("whole cloud");
    const IndexSet inside = insideRows(10, 20);
    ASSERT_EQ(inside.size(), 98u);
    expectContract(make, *cloud, nullptr, inside);
  }
  {
    SCOPED_TRACE("setIndices: rows 14-22");
    expectContract(make, *cloud, reversed(rect(kFingerW, 0, kFingerW - 1, 14, 22)), insideRows(14, 20));
  }
  // The debug images only show the subset.
  auto f = make(false);
  f->setIndices(reversed(rect(kFingerW, 0, kFingerW - 1, 14, 22)));
  FingerSpaceDebug debug;
  f->setDebug(&debug);
  pcl::Indices got;
  f->filter(got);
  EXPECT_EQ(cv::countNonZero(debug.filtered), int(got.size()));
  EXPECT_EQ(cv::countNonZero(debug.in_projection.rowRange(0, 14)), 0);
}

TEST(FilterContract, IndicesOutsideTheCloudAreAClearError) {
  auto bad = std::make_shared<pcl::Indices>(pcl::Indices{0, 5, 100000});
  pcl::Indices got;
  auto e = edgeFilter(stepCloud(), false);
  e->setIndices(bad);
  EXPECT_ERROR_MENTIONS(e->filter(got), "DepthEdgeFilter", "100000", "outside the cloud");
  auto f = fingerFilter(fingerCloud(), false);
  f->setIndices(bad);
  EXPECT_ERROR_MENTIONS(f->filter(got), "FingerSpaceFilter", "100000", "outside the cloud");
  const std::vector<pcl::PointIndices> clusters = planeClusters();
  CylinderSizeFilter<PointT> s;
  s.setInputCloud(planeCloud());
  s.setClusters(clusters);
  s.setIndices(bad);
  EXPECT_ERROR_MENTIONS(s.filter(got), "CylinderSizeFilter", "100000", "outside the cloud");
}
