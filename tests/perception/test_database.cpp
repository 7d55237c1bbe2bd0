#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>

#include <opencv2/imgproc.hpp>

#include "../test_util.h"
#include "vsgrasp/clouds/catalog.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/clouds/synthetic_scene.h"
#include "vsgrasp/perception/object_detector.h"
#include "vsgrasp/perception/position_filter.h"
#include "vsgrasp/perception/reference_database.h"
#include "vsgrasp/perception/surf.h"

using namespace vsgrasp;
using vsgrasp::test::TempDir;

namespace {

ObjectDetection det(double x, double y, double z, double q, double t) {
  ObjectDetection d;
  d.h = {x, y, z};
  d.q = q;
  d.t = t;
  return d;
}
}  // namespace

// ---- weights (§IV) ----

TEST(Weights, SumToOneAndStayInBoundsOverLongRandomSequences) {
  std::mt19937_64 rng(42);
  for (std::size_t n : {2u, 5u, 20u, 200u}) {
    DatabaseParams p;
    ReferenceWeights w(n, p);
    std::bernoulli_distribution hit(0.3);
    for (int step = 0; step < 3000; ++step) {
      const int K = 1 + int(rng() % 12);
      const std::vector<int> picked = w.pick(K, rng);
      std::vector<bool> matched;
      for (std::size_t i = 0; i < picked.size(); ++i) matched.push_back(hit(rng));
      w.update(picked, matched);
      double sum = 0;
      for (double x : w.weights()) {
        ASSERT_GE(x, w.minWeight() - 1e-12) << "n=" << n << " step " << step;
        ASSERT_LE(x, w.maxWeight() + 1e-12) << "n=" << n << " step " << step;
        sum += x;
      }
      ASSERT_NEAR(sum, 1.0, 1e-9) << "n=" << n << " step " << step;
    }
  }
}

TEST(Weights, SuccessRaisesFailureLowers) {
  DatabaseParams p;
  ReferenceWeights w(50, p);
  const double before = w.weights()[7];
  w.update({7}, {true});
  EXPECT_GT(w.weights()[7], before);
  // z = w + Gs (M - w), then the normalisation takes delta from everyone in proportion to w - m.
  const double z = before + p.gain_success * (w.maxWeight() - before);
  EXPECT_LT(w.weights()[7], z);
  const double mid = w.weights()[3];
  w.update({3}, {false});
  EXPECT_LT(w.weights()[3], mid);
  w.reset();
  for (double x : w.weights()) EXPECT_DOUBLE_EQ(x, 1.0 / 50);
}

TEST(Weights, PickProbabilityIsOneMinusOneMinusWToTheK) {
  DatabaseParams p;
  ReferenceWeights w(12, p);
  // Make the weights uneven: reference 2 matched a few times, 5 failed often.
  for (int i = 0; i < 3; ++i) w.update({2}, {true});
  for (int i = 0; i < 10; ++i) w.update({5}, {false});
  const int K = 5, N = 20000;
  std::mt19937_64 rng(7);
  std::vector<int> count(12, 0);
  for (int t = 0; t < N; ++t) {
    const std::vector<int> picked = w.pick(K, rng);
    ASSERT_LE(int(picked.size()), K);
    ASSERT_TRUE(std::is_sorted(picked.begin(), picked.end()));
    ASSERT_EQ(std::adjacent_find(picked.begin(), picked.end()), picked.end());
    for (int r : picked) ++count[r];
  }
  for (int r : {0, 2, 5}) {
    const double pr = 1 - std::pow(1 - w.weights()[r], K);
    const double sigma = std::sqrt(pr * (1 - pr) / N);
    EXPECT_NEAR(double(count[r]) / N, pr, 4 * sigma) << "reference " << r << " weight " << w.weights()[r];
  }
}

TEST(Weights, BadParametersAreErrors) {
  DatabaseParams p;
  EXPECT_ERROR_MENTIONS(ReferenceWeights(0, p), "empty");
  p.gain_success = 1.5;
  EXPECT_ERROR_MENTIONS(ReferenceWeights(10, p), "gain_success");
  p = {};
  p.subset_size = 0;
  EXPECT_ERROR_MENTIONS(ReferenceWeights(10, p), "subset_size");
}

// ---- database file ----

namespace {
ReferenceDatabase smallDatabase() {
  ReferenceDatabase db;
  db.object = "water_bottle";
  auto surf = Surf::create(300);
  for (unsigned s = 1; s <= 3; ++s) {
    Reference r;
    cv::Mat grey;
    cv::cvtColor(makeLabelTexture(s, 200, 120), grey, cv::COLOR_BGR2GRAY);
    surf->detectAndCompute(grey, cv::noArray(), r.features.keypoints, r.features.descriptors);
    r.features.region = cv::Rect(0, 0, 200, 120);
    r.roi_size_px = {200, 120};
    r.width_m = 0.07f;
    r.height_m = 0.2f;
    r.stamp_s = s;
    r.source = "texture " + std::to_string(s);
    db.references.push_back(r);
  }
  return db;
}
}  // namespace

TEST(Database, SaveLoadRoundTrip) {
  TempDir dir;
  const ReferenceDatabase db = smallDatabase();
  db.save(dir / "db.vsgdb");
  const ReferenceDatabase back = ReferenceDatabase::load(dir / "db.vsgdb");
  EXPECT_EQ(back.object, "water_bottle");
  EXPECT_EQ(back.feature_params.detector, "surf");
  ASSERT_EQ(back.references.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    const Reference &a = db.references[i], &b = back.references[i];
    ASSERT_EQ(a.features.keypoints.size(), b.features.keypoints.size());
    EXPECT_EQ(cv::norm(a.features.descriptors, b.features.descriptors, cv::NORM_INF), 0.0);
    EXPECT_EQ(a.features.keypoints[0].pt, b.features.keypoints[0].pt);
    EXPECT_EQ(a.features.keypoints[0].class_id, b.features.keypoints[0].class_id);
    EXPECT_EQ(a.source, b.source);
    EXPECT_EQ(a.features.region, b.features.region);
  }
}

TEST(Database, TruncatedCorruptAndOtherVersionFilesAreErrors) {
  TempDir dir;
  smallDatabase().save(dir / "db.vsgdb");
  std::ifstream in(dir / "db.vsgdb", std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), {});
  auto write = [&](const std::string& name, const std::string& b) {
    std::ofstream(dir / name, std::ios::binary) << b;
    return dir / name;
  };
  EXPECT_ERROR_MENTIONS(ReferenceDatabase::load(write("cut.vsgdb", bytes.substr(0, bytes.size() / 2))), "cut.vsgdb");
  std::string flipped = bytes;
  flipped[bytes.size() / 2] ^= 0x5a;
  EXPECT_ERROR_MENTIONS(ReferenceDatabase::load(write("flip.vsgdb", flipped)), "flip.vsgdb", "checksum");
  std::string v4 = bytes;
  v4[8] = 4;
  EXPECT_ERROR_MENTIONS(ReferenceDatabase::load(write("v4.vsgdb", v4)), "version 4", "versions 1 to 3");
  EXPECT_ERROR_MENTIONS(ReferenceDatabase::load(write("junk.vsgdb", "hello")), "bad magic");
  EXPECT_ERROR_MENTIONS(ReferenceDatabase::load(dir / "none.vsgdb"), "none.vsgdb");
}

// Seen while writing tests/fuzz/fuzz_refdb.cpp (issue 18): a descriptor matrix of
// rows x 2^31 columns (8 GB) was allocated before its bytes were looked for, and
// feature parameters out of range were taken as they came.
TEST(Database, DescriptorSizesAndFeatureParametersFromTheFileAreChecked) {
  TempDir dir;
  ReferenceDatabase db;
  db.object = "mug";
  Reference ref;
  ref.features.keypoints.emplace_back(cv::Point2f(1, 2), 8.f);
  ref.features.descriptors = cv::Mat(1, 64, CV_32F, cv::Scalar(0.5));
  db.references.push_back(ref);
  db.save(dir / "good.vsgdb");
  std::ifstream in(dir / "good.vsgdb", std::ios::binary);
  const std::string good((std::istreambuf_iterator<char>(in)), {});
  // Rewrites a payload field at `at` (from the end of the payload) and fixes the checksum.
  auto patched = [&](const std::string& name, std::size_t from_end, std::int32_t value) {
    std::string b = good;
    std::memcpy(&b[b.size() - 8 - from_end], &value, 4);
    std::uint64_t h = 1469598103934665603ull;
    for (std::size_t i = 12; i < b.size() - 8; ++i) h = (h ^ static_cast<unsigned char>(b[i])) * 1099511628211ull;
    std::memcpy(&b[b.size() - 8], &h, 8);
    std::ofstream(dir / name, std::ios::binary) << b;
    return dir / name;
  };
  // The last reference ends type, rows, cols, then 64 floats.
  EXPECT_ERROR_MENTIONS(ReferenceDatabase::load(patched("cols.vsgdb", 256 + 4, 2000000000)), "cols.vsgdb",
                        "reference 0", "1 x 2000000000 descriptors", "does not hold");
  EXPECT_ERROR_MENTIONS(ReferenceDatabase::load(patched("cols0.vsgdb", 256 + 4, 0)), "1 x 0 descriptors");
  EXPECT_NO_THROW(ReferenceDatabase::load(patched("same.vsgdb", 256 + 4, 64)));
  // octaves: after object and detector strings and the hessian threshold.
  std::string b = good;
  const std::size_t octaves_at = 12 + 4 + db.object.size() + 4 + db.feature_params.detector.size() + 8;
  std::int32_t octaves = 1000;
  std::memcpy(&b[octaves_at], &octaves, 4);
  std::uint64_t h = 1469598103934665603ull;
  for (std::size_t i = 12; i < b.size() - 8; ++i) h = (h ^ static_cast<unsigned char>(b[i])) * 1099511628211ull;
  std::memcpy(&b[b.size() - 8], &h, 8);
  std::ofstream(dir / "octaves.vsgdb", std::ios::binary) << b;
  EXPECT_ERROR_MENTIONS(ReferenceDatabase::load(dir / "octaves.vsgdb"), "octaves.vsgdb", "feature parameters",
                        "octaves must be in [1, 8], got 1000");
}

// Features made on the doubled image only match features made the same way: the
// setting travels with the database (version 3), older files read as what they
// were (not upsampled), and nothing writes or mixes it away.
TEST(Database, UpsampleSettingIsStoredAndNeverMixed) {
  TempDir dir;
  ReferenceDatabase up = smallDatabase();
  up.feature_params.upsample = true;
  up.save(dir / "up.vsgdb");
  EXPECT_TRUE(ReferenceDatabase::load(dir / "up.vsgdb").feature_params.upsample);
  smallDatabase().save(dir / "plain.vsgdb");
  EXPECT_FALSE(ReferenceDatabase::load(dir / "plain.vsgdb").feature_params.upsample);
  // Version 2 has no field for it: written without upsampling, refused with it.
  smallDatabase().save(dir / "v2.vsgdb", 2);
  EXPECT_FALSE(ReferenceDatabase::load(dir / "v2.vsgdb").feature_params.upsample);
  EXPECT_ERROR_MENTIONS(up.save(dir / "up_v2.vsgdb", 2), "up_v2.vsgdb", "version 2", "upsample");
  EXPECT_FALSE(std::filesystem::exists(dir / "up_v2.vsgdb"));
  ReferenceDatabase plain = smallDatabase();
  plain.object = "mug";
  EXPECT_ERROR_MENTIONS(up.add(plain), "'mug'", "feature parameters");
  // A byte other than 0 or 1 is corruption, named.
  std::ifstream in(dir / "up.vsgdb", std::ios::binary);
  std::string b((std::istreambuf_iterator<char>(in)), {});
  const std::size_t upsample_at = 12 + 4 + up.object.size() + 4 + up.feature_params.detector.size() + 8 + 4 + 4 + 1 + 1;
  ASSERT_EQ(b[upsample_at], 1);
  b[upsample_at] = 7;
  std::uint64_t h = 1469598103934665603ull;
  for (std::size_t i = 12; i < b.size() - 8; ++i) h = (h ^ static_cast<unsigned char>(b[i])) * 1099511628211ull;
  std::memcpy(&b[b.size() - 8], &h, 8);
  std::ofstream(dir / "seven.vsgdb", std::ios::binary) << b;
  EXPECT_ERROR_MENTIONS(ReferenceDatabase::load(dir / "seven.vsgdb"), "seven.vsgdb", "'upsample'", "7");
}

// ---- position filter (§V) ----

TEST(PositionFilter, IdenticalEntriesGiveThatEntry) {
  PositionFilterParams p;
  PositionFilter f(p);
  for (int i = 0; i < 8; ++i) f.add(det(0.5, -0.1, 0.2, 30, i / 30.0));
  const auto e = f.estimate(8 / 30.0);
  ASSERT_TRUE(e);
  EXPECT_NEAR((e->position - Eigen::Vector3d(0.5, -0.1, 0.2)).norm(), 0.0, 1e-12);
  EXPECT_NEAR(e->q, 0.0, 1e-12);
  EXPECT_TRUE(e->reliable);
}

TEST(PositionFilter, OneOutlierIsRemovedWithJEqualsOne) {
  PositionFilterParams p;
  p.rejected = 1;
  PositionFilter f(p);
  std::mt19937 rng(1);
  std::normal_distribution<double> noise(0, 0.003);
  for (int i = 0; i < 9; ++i) f.add(det(0.5 + noise(rng), 0.0 + noise(rng), 0.2 + noise(rng), 25, i / 30.0));
  f.add(det(0.8, 0.3, 0.2, 25, 4.5 / 30.0));  // a confusion with another object
  const auto e = f.estimate(10 / 30.0);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->entries, 9);
  EXPECT_LT((e->position - Eigen::Vector3d(0.5, 0.0, 0.2)).norm(), 0.005);
  // Without rejection the outlier drags the estimate away and Q grows.
  PositionFilterParams keep = p;
  keep.rejected = 0;
  keep.min_entries = 1;
  PositionFilter g(keep);
  for (int i = 0; i < 9; ++i) g.add(det(0.5, 0.0, 0.2, 25, i / 30.0));
  g.add(det(0.8, 0.3, 0.2, 25, 4.5 / 30.0));
  EXPECT_GT((g.estimate(10 / 30.0)->position - Eigen::Vector3d(0.5, 0.0, 0.2)).norm(), 0.02);
  EXPECT_GT(g.estimate(10 / 30.0)->q, e->q);
}

TEST(PositionFilter, NewerEntriesOutweighOlderOnes) {
  const std::vector<ObjectDetection> F = {det(0, 0, 0, 20, 0.0), det(1, 0, 0, 20, 0.9)};
  const Eigen::Vector3d e = PositionFilter::E(F, 1.0, 1e-3);
  EXPECT_GT(e.x(), 0.5);  // b = q / age: the entry 0.1 s old weighs 10 times the one 1 s old
  EXPECT_NEAR(e.x(), (1.0 * 20 / 0.1) / (20 / 1.0 + 20 / 0.1), 1e-12);
  // Quality matters the same way: q doubles the weight.
  const Eigen::Vector3d e2 = PositionFilter::E({det(0, 0, 0, 40, 0.5), det(1, 0, 0, 20, 0.5)}, 1.0, 1e-3);
  EXPECT_NEAR(e2.x(), 1.0 / 3.0, 1e-12);
}

TEST(PositionFilter, QFollowsThePaperAndTheSameInstantIsGuarded) {
  // Two entries 2 cm apart, equal weights: E halfway, mean distance 1 cm.
  const std::vector<ObjectDetection> F = {det(0, 0, 0, 10, 0.5), det(0.02, 0, 0, 10, 0.5)};
  const double alpha = 100, T = 1.0;
  EXPECT_NEAR(PositionFilter::Q(F, T, alpha, 1e-3), 0.01 * (2 / 0.5) / alpha, 1e-12);
  // T = t: the age is floored, weights stay finite.
  const double q = PositionFilter::Q(F, 0.5, alpha, 1.0 / 30);
  EXPECT_TRUE(std::isfinite(q));
  EXPECT_NEAR(q, 0.01 * (2 * 30.0) / alpha, 1e-9);
  PositionFilterParams bad;
  bad.rejected = 10;
  EXPECT_ERROR_MENTIONS(PositionFilter{bad}, "rejected");
}

// ---- detection ----

namespace {
// A labelled bottle on a table, seen from the paper's viewpoint.
RgbdFrame bottleFrame(const Eigen::Vector3d& base, double yaw, const cv::Mat& label, double stamp) {
  SyntheticScene s;
  s.planes.push_back({{0, 0, 0}, {0, 0, 1}, {{170, 180, 190}}});
  s.planes.push_back({{1.5, 0, 0}, {-1, 0, 0}, {{210, 210, 215}}});
  SceneCylinder c{base, {0, 0, 1}, 0.035, 0.23, {}};
  c.material.texture = label;
  c.material.texture_size_m = {2 * M_PI * 0.035, 0.23};
  // Rotating the bottle about its axis shifts the label around it.
  const int shift = int(yaw / (2 * M_PI) * label.cols) % label.cols;
  if (shift > 0) {
    cv::Mat rolled;  // a new buffer: the material's texture shares the label's
    cv::hconcat(label.colRange(shift, label.cols), label.colRange(0, shift), rolled);
    c.material.texture = rolled;
  }
  s.cylinders.push_back(c);
  RgbdFrame f = s.render(defaultSyntheticIntrinsics(), lookAt({-0.10, 0.0, 0.60}, {0.50, 0.0, 0.05}));
  f.stamp_s = stamp;
  return f;
}
}  // namespace

TEST(ObjectDetector, FindsTheBottleAndTheFilterBecomesReliable) {
  const ObjectCatalog objects = loadObjectCatalog(kConfigs + "/objects.yaml");
  const ObjectSpec bottle = objects.find("water_bottle");
  const DetectorParams p = loadDetectorParams(kConfigs + "/perception.yaml");
  const cv::Mat label = makeLabelTexture(3);
  // References: the bottle at a few places and turns (the paper moves it around the grasping area).
  ReferenceDatabase db;
  db.object = bottle.name;
  db.feature_params = p.features;
  RoiExtractor rois(p.roi);
  auto detector = makeFeatureDetector(p.features);
  for (int i = 0; i < 6; ++i) {
    const RgbdFrame f = bottleFrame({0.50 + 0.03 * (i % 3), -0.08 + 0.05 * i, 0}, 0.4 * i, label, i);
    auto ref = makeReference(f, bottle, rois, *detector, p.roi_margin_px);
    ASSERT_TRUE(ref) << "frame " << i;
    EXPECT_GT(ref->features.keypoints.size(), 10u);
    db.references.push_back(*ref);
  }
  ObjectDetector od(p, bottle, db, 5);
  PositionFilter filter(loadPositionFilterParams(kConfigs + "/perception.yaml"));
  const Eigen::Vector3d truth(0.53, 0.02, 0.115);  // axis point at mid height, base frame
  int frames_with_detection = 0;
  const int frames = 40;  // K = 5 of 6 references a frame: the weights must learn which ones match
  int late = 0;
  for (int k = 0; k < frames; ++k) {
    const RgbdFrame f = bottleFrame({0.53, 0.02, 0}, 0.9, label, 10 + k / 30.0);
    const FrameDetections d = od.detect(f);
    EXPECT_EQ(d.rois, 1);
    if (!d.detections.empty()) ++frames_with_detection, late += k >= frames / 2;
    // Each detection names its ROI and reference; the ROIs come with the frame.
    ASSERT_EQ(d.regions.size(), std::size_t(d.rois));
    ASSERT_EQ(d.detection_roi.size(), d.detections.size());
    ASSERT_EQ(d.detection_reference.size(), d.detections.size());
    for (std::size_t i = 0; i < d.detections.size(); ++i) {
      ASSERT_GE(d.detection_roi[i], 0);
      ASSERT_LT(d.detection_roi[i], d.rois);
      EXPECT_NE(std::find(d.picked.begin(), d.picked.end(), d.detection_reference[i]), d.picked.end());
      const Eigen::Vector3d h_cam =
          cylinderAxisPoint(d.regions[std::size_t(d.detection_roi[i])], bottle.diameter_m / 2, upInCamera(f));
      EXPECT_LT((f.T_base_camera * h_cam - d.detections[i].h).norm(), 1e-9) << "h is its ROI's axis point";
      if (i > 0) EXPECT_GE(d.detections[i - 1].q, d.detections[i].q) << "best first";
    }
    for (const auto& x : d.detections) {
      EXPECT_LT((x.h.head<2>() - truth.head<2>()).norm(), 0.012) << "detected at " << x.h.transpose();
      EXPECT_GT(std::abs(x.a.z()), 0.99);
      filter.add(x);
    }
  }
  EXPECT_GT(frames_with_detection, frames / 4);
  EXPECT_GE(late, frames_with_detection - late) << "detections should not become rarer as the weights learn";
  const auto e = filter.estimate(10 + frames / 30.0);
  ASSERT_TRUE(e);
  EXPECT_TRUE(e->reliable) << "Q = " << e->q;
  EXPECT_LT((e->position.head<2>() - truth.head<2>()).norm(), 0.01);
  // Successful references gained weight.
  double max_w = 0;
  for (double w : od.weights().weights()) max_w = std::max(max_w, w);
  EXPECT_GT(max_w, 1.5 / db.references.size());
}

// A capped cylinder ray-cast from a pinhole camera at several elevations: the axis
// point from the visible points' centroid is within 1.5 mm of the true axis
// horizontally. The flat top's share matters from above: ignoring it (the side's
// offset alone) misses by several millimetres at 40 degrees.
TEST(ObjectDetector, CylinderAxisPointAccountsForTheVisibleTop) {
  const double r = 0.035, h = 0.23, range = 0.9;
  for (double elevation_deg : {0.0, 20.0, 40.0, 60.0}) {
    SCOPED_TRACE("elevation " + std::to_string(elevation_deg) + " deg");
    const double e = elevation_deg * M_PI / 180;
    // World: z up, the axis on z through the origin, base at z = 0. The camera looks
    // along -x towards the axis point at mid-height, from `elevation` above it.
    const Eigen::Vector3d eye(range * std::cos(e), 0, h / 2 + range * std::sin(e));
    const Eigen::Vector3d fwd = (Eigen::Vector3d(0, 0, h / 2) - eye).normalized();
    const Eigen::Vector3d right = fwd.cross(Eigen::Vector3d::UnitZ()).normalized(), down = fwd.cross(right);
    std::vector<Eigen::Vector3f> in_camera;  // x right, y down, z forward
    const double f_px = 525;
    for (int v = -240; v < 240; ++v)
      for (int u = -320; u < 320; ++u) {
        const Eigen::Vector3d d = (fwd + right * (u / f_px) + down * (v / f_px)).normalized();
        double best = 1e9;
        // Side: |(eye + t d)_xy| = r, z in [0, h].
        const double a = d.head<2>().squaredNorm(), b = 2 * eye.head<2>().dot(d.head<2>()),
                     c = eye.head<2>().squaredNorm() - r * r, disc = b * b - 4 * a * c;
        if (a > 1e-12 && disc >= 0) {
          const double t = (-b - std::sqrt(disc)) / (2 * a);
          const double z = eye.z() + t * d.z();
          if (t > 0 && z >= 0 && z <= h) best = t;
        }
        if (std::abs(d.z()) > 1e-12) {  // top: z = h, inside the radius
          const double t = (h - eye.z()) / d.z();
          if (t > 0 && t < best && (eye + t * d).head<2>().norm() <= r) best = t;
        }
        if (best == 1e9) continue;
        const Eigen::Vector3d p = eye + best * d - eye;
        in_camera.emplace_back(float(p.dot(right)), float(p.dot(down)), float(p.dot(fwd)));
      }
    ASSERT_GT(in_camera.size(), 1000u);
    const Eigen::Vector3f up_cam(float(right.z()), float(down.z()), float(fwd.z()));  // world z in the camera frame
    const auto axisError = [&](const std::vector<Eigen::Vector3f>& pts) {
      const RegionShape shape = measureShape(pts, up_cam);
      Roi roi;
      roi.centroid = shape.centroid, roi.axis = shape.axis, roi.height_m = shape.height_m;
      roi.width_m = shape.width_m;
      const Eigen::Vector3d axis_cam = cylinderAxisPoint(roi, r, up_cam);
      // Back to the world: the horizontal distance from the true axis.
      const Eigen::Vector3d w = eye + right * axis_cam.x() + down * axis_cam.y() + fwd * axis_cam.z();
      return w.head<2>().norm();
    };
    EXPECT_LT(axisError(in_camera), 0.0015);
    // The flanks cut off (|x| > 0.6 r, as fixed crease thresholds do): the narrower
    // side seen lies nearer the camera, and the offset grows with it.
    std::vector<Eigen::Vector3f> front;
    for (const Eigen::Vector3f& p : in_camera)
      if (std::abs(p.x()) <= 0.6 * r) front.push_back(p);
    // (From high above the top dominates, and is trimmed too: a little more error there.)
    EXPECT_LT(axisError(front), elevation_deg < 50 ? 0.0015 : 0.0025) << "trimmed to the front 60 %";
    if (elevation_deg == 0) {  // with the whole half's r pi / 4 it would be 5 mm off
      const RegionShape sf = measureShape(front, up_cam);
      const Eigen::Vector3d c = sf.centroid.cast<double>();
      const Eigen::Vector3d old = c + c.normalized() * (M_PI / 4) * r;
      EXPECT_GT((eye + right * old.x() + down * old.y() + fwd * old.z()).head<2>().norm(), 0.004);
    }
    const RegionShape shape = measureShape(in_camera, up_cam);
    if (elevation_deg >= 40) {  // the side's offset alone is not enough from above
      const Eigen::Vector3d c = shape.centroid.cast<double>();
      Eigen::Vector3d sight = c - c.dot(up_cam.cast<double>()) * up_cam.cast<double>();
      const Eigen::Vector3d side_only = c + sight.normalized() * (M_PI / 4) * r;
      const Eigen::Vector3d ws = eye + right * side_only.x() + down * side_only.y() + fwd * side_only.z();
      EXPECT_GT(ws.head<2>().norm(), 0.003) << "the top's share should matter here";
    }
  }
}

TEST(ObjectDetector, EmptyOrForeignDatabaseIsAnError) {
  const ObjectCatalog objects = loadObjectCatalog(kConfigs + "/objects.yaml");
  const DetectorParams p = loadDetectorParams(kConfigs + "/perception.yaml");
  ReferenceDatabase empty;
  empty.object = "water_bottle";
  EXPECT_ERROR_MENTIONS(ObjectDetector(p, objects.find("water_bottle"), empty), "empty");
  ReferenceDatabase other = smallDatabase();
  EXPECT_ERROR_MENTIONS(ObjectDetector(p, objects.find("soda_can"), other), "no reference of 'soda_can'",
                        "'water_bottle'");
}

// The paper's database holds several objects (version 2 labels each reference);
// version 1 files (one object) still load, and a mix cannot be written as one.
TEST(Database, SeveralObjectsRoundTripAndVersionOneStillReads) {
  TempDir dir;
  ReferenceDatabase all = smallDatabase();  // water_bottle
  ReferenceDatabase can = smallDatabase();
  can.object = "soda_can";
  can.references.pop_back();
  all.add(can);
  EXPECT_EQ(all.objects(), (std::vector<std::string>{"water_bottle", "soda_can"}));
  EXPECT_EQ(all.count("water_bottle"), 3u);
  EXPECT_EQ(all.count("soda_can"), 2u);
  all.save(dir / "all.vsgdb");
  const ReferenceDatabase back = ReferenceDatabase::load(dir / "all.vsgdb");
  ASSERT_EQ(back.references.size(), 5u);
  EXPECT_EQ(back.objectOf(back.references[0]), "water_bottle");
  EXPECT_EQ(back.objectOf(back.references[4]), "soda_can");
  EXPECT_ERROR_MENTIONS(all.save(dir / "v1.vsgdb", 1), "version 1", "soda_can");
  const ReferenceDatabase one = smallDatabase();
  one.save(dir / "v1.vsgdb", 1);
  const ReferenceDatabase v1 = ReferenceDatabase::load(dir / "v1.vsgdb");
  EXPECT_EQ(v1.objects(), (std::vector<std::string>{"water_bottle"}));
  EXPECT_EQ(v1.references.size(), 3u);
  EXPECT_EQ(v1.references[1].object, "water_bottle");
  // References computed with other feature parameters do not mix.
  ReferenceDatabase odd = smallDatabase();
  odd.object = "mug";
  odd.feature_params.hessian_threshold *= 2;
  EXPECT_ERROR_MENTIONS(all.add(odd), "'mug'", "feature parameters");
}

// Another object's references compete for the ROIs: an ROI that one of them matches
// as well as the target is that object and gives no detection.
TEST(ObjectDetector, AnRoiThatIsAnotherObjectGivesNoDetection) {
  const ObjectCatalog objects = loadObjectCatalog(kConfigs + "/objects.yaml");
  const ObjectSpec bottle = objects.find("water_bottle");
  DetectorParams p = loadDetectorParams(kConfigs + "/perception.yaml");
  p.database.mode = DatabaseParams::Mode::All;
  RoiExtractor rois(p.roi);
  auto features = makeFeatureDetector(p.features);
  const auto refs = [&](unsigned texture, const std::string& name) {
    ReferenceDatabase db;
    db.object = name;
    db.feature_params = p.features;
    // One reference, from the pose the object is then seen at: a sure match.
    const RgbdFrame f = bottleFrame({0.53, 0.02, 0}, 0.9, makeLabelTexture(texture), 1);
    auto ref = makeReference(f, bottle, rois, *features, p.roi_margin_px);
    if (ref) db.references.push_back(*ref);
    return db;
  };
  const ReferenceDatabase target = refs(3, "water_bottle");
  ASSERT_EQ(target.references.size(), 1u);
  // The scene shows an object that looks exactly like the references of "detergent_bottle".
  ReferenceDatabase lookalike = target;
  lookalike.object = "detergent_bottle";
  ReferenceDatabase with_lookalike = target, with_other = target;
  with_lookalike.add(lookalike);
  with_other.add(refs(7, "detergent_bottle"));  // a different label
  const auto detections = [&](const ReferenceDatabase& db, bool compete, int* rejected) {
    DetectorParams q = p;
    q.database.compete_other_objects = compete;
    ObjectDetector od(q, bottle, db, 5);
    int n = 0;
    *rejected = 0;
    for (int k = 0; k < 6; ++k) {
      const FrameDetections d = od.detect(bottleFrame({0.53, 0.02, 0}, 0.9, makeLabelTexture(3), 10 + k / 30.0));
      n += int(d.detections.size()), *rejected += d.rejected_as_other;
      for (int ref : d.detection_reference) EXPECT_EQ(db.objectOf(db.references[std::size_t(ref)]), "water_bottle");
    }
    return n;
  };
  int rejected = 0;
  const int alone = detections(target, true, &rejected);
  ASSERT_GT(alone, 0);
  EXPECT_EQ(rejected, 0);
  EXPECT_EQ(detections(with_other, true, &rejected), alone) << "another label does not steal the bottle's ROI";
  EXPECT_EQ(detections(with_lookalike, true, &rejected), 0) << "the ROI is as much the look-alike as the target";
  EXPECT_GT(rejected, 0);
  EXPECT_EQ(detections(with_lookalike, false, &rejected), alone) << "without competition the target's matches stand";
}

// database.detections_per_roi: an ROI that two references match gives two position-filter
// entries (ours, every_reference) or one, the better match (the paper, best_reference).
TEST(ObjectDetector, BestReferenceGivesOneDetectionPerRoi) {
  const ObjectSpec bottle = loadObjectCatalog(kConfigs + "/objects.yaml").find("water_bottle");
  DetectorParams p = loadDetectorParams(kConfigs + "/perception.yaml");
  p.database.mode = DatabaseParams::Mode::All;
  EXPECT_EQ(p.database.detections_per_roi, DatabaseParams::PerRoi::EveryReference) << "perception.yaml: ours";
  RoiExtractor rois(p.roi);
  auto features = makeFeatureDetector(p.features);
  ReferenceDatabase db;
  db.object = "water_bottle";
  db.feature_params = p.features;
  for (const double x : {0.53, 0.54}) {  // two views of the bottle, both matching the scene's
    auto ref =
        makeReference(bottleFrame({x, 0.02, 0}, 0.9, makeLabelTexture(3), 1), bottle, rois, *features, p.roi_margin_px);
    ASSERT_TRUE(ref);
    db.references.push_back(*ref);
  }
  const RgbdFrame frame = bottleFrame({0.53, 0.02, 0}, 0.9, makeLabelTexture(3), 2);
  ObjectDetector every(p, bottle, db, 5);
  const FrameDetections all = every.detect(frame);
  ASSERT_EQ(all.detections.size(), 2u) << "both references match the one ROI";
  ASSERT_EQ(all.detection_roi[0], all.detection_roi[1]);
  p.database.detections_per_roi = DatabaseParams::PerRoi::BestReference;
  ObjectDetector best(p, bottle, db, 5);
  const FrameDetections one = best.detect(frame);
  ASSERT_EQ(one.detections.size(), 1u);
  EXPECT_EQ(one.detections[0].q, std::max(all.detections[0].q, all.detections[1].q)) << "the match with most inliers";
  EXPECT_EQ(one.detection_reference.size(), 1u);
  EXPECT_EQ(one.picked.size(), 2u) << "both references still count as matched for their weights";
}

// A frame's features are made with the database's parameters, not the config's:
// references made upsampled are queried upsampled whatever `features.upsample` says.
TEST(ObjectDetector, QueriesWithTheDatabasesUpsampleSetting) {
  const ObjectCatalog objects = loadObjectCatalog(kConfigs + "/objects.yaml");
  const ObjectSpec bottle = objects.find("water_bottle");
  DetectorParams p = loadDetectorParams(kConfigs + "/perception.yaml");
  p.database.mode = DatabaseParams::Mode::All;
  p.features.upsample = true;
  RoiExtractor rois(p.roi);
  ReferenceDatabase db;
  db.object = "water_bottle";
  db.feature_params = p.features;
  auto features = makeFeatureDetector(p.features);
  auto ref = makeReference(bottleFrame({0.53, 0.02, 0}, 0.9, makeLabelTexture(3), 1), bottle, rois, *features,
                           p.roi_margin_px);
  ASSERT_TRUE(ref);
  db.references.push_back(*ref);
  const RgbdFrame frame = bottleFrame({0.53, 0.02, 0}, 0.9, makeLabelTexture(3), 2);
  std::vector<double> q[2];
  for (bool config_upsample : {false, true}) {
    DetectorParams c = p;
    c.features.upsample = config_upsample;
    ObjectDetector od(c, bottle, db, 5);
    for (const ObjectDetection& d : od.detect(frame).detections) q[config_upsample].push_back(d.q);
  }
  ASSERT_FALSE(q[1].empty());
  EXPECT_EQ(q[0], q[1]);
}

// perception.yaml database.compete_other_objects: read as written, a bad value named.
TEST(Database, CompeteOtherObjectsIsReadAndABadValueNamed) {
  EXPECT_TRUE(loadDetectorParams(kConfigs + "/perception.yaml").database.compete_other_objects);
  std::ifstream in(kConfigs + "/perception.yaml");
  std::string yaml((std::istreambuf_iterator<char>(in)), {});
  const std::string from = "compete_other_objects: true";
  ASSERT_NE(yaml.find(from), std::string::npos);
  for (const char* to : {"compete_other_objects: false", "compete_other_objects: often"}) {
    TempDir dir;
    std::string t = yaml;
    t.replace(t.find(from), from.size(), to);
    std::ofstream(dir / "perception.yaml") << t;
    std::filesystem::copy_file(kConfigs + "/camera_profiles.yaml", dir / "camera_profiles.yaml");
    if (std::string(to).find("false") != std::string::npos)
      EXPECT_FALSE(loadDetectorParams(dir / "perception.yaml").database.compete_other_objects);
    else
      EXPECT_ERROR_MENTIONS(loadDetectorParams(dir / "perception.yaml"), "perception.yaml",
                            "database.compete_other_objects");
  }
}

// The paper's switches in perception.yaml (issue 33): a bad value is named with its file and field.
TEST(Database, ThePapersMatchingAndDatabaseSwitchesNameABadValue) {
  std::ifstream in(kConfigs + "/perception.yaml");
  const std::string yaml((std::istreambuf_iterator<char>(in)), {});
  const std::pair<const char*, const char*> cases[] = {
      {"homography_sanity: true", "matching.homography_sanity"},
      {"hough_precheck: true", "matching.hough_precheck"},
      {"detections_per_roi: every_reference", "database.detections_per_roi"}};
  for (const auto& [from, field] : cases) {
    TempDir dir;
    std::string t = yaml;
    ASSERT_NE(t.find(from), std::string::npos) << from;
    const std::string key(from, std::string(from).find(':'));
    t.replace(t.find(from), std::strlen(from), key + ": sometimes");
    std::ofstream(dir / "perception.yaml") << t;
    std::filesystem::copy_file(kConfigs + "/camera_profiles.yaml", dir / "camera_profiles.yaml");
    EXPECT_ERROR_MENTIONS(loadDetectorParams(dir / "perception.yaml"), "perception.yaml", field);
  }
}
