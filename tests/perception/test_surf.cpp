#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <functional>
#include <optional>
#include <random>

#include "../test_util.h"
#include "test_texture.h"
#include "vsgrasp/clouds/config.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/perception/features.h"
#include "vsgrasp/perception/surf.h"

using namespace vsgrasp;

namespace {

using vsgrasp::test::texture;

// Brute-force box-filter second derivatives: an explicit weight per pixel.
surf::HessianResponse bruteHessian(const cv::Mat& img, int x, int y, int L) {
  const int l = L / 3, c = L / 2, band0 = l - ((l + 1) / 2 - 1);
  double xx = 0, yy = 0, xy = 0;
  for (int j = 0; j < L; ++j)
    for (int i = 0; i < L; ++i) {
      const double p = img.at<uchar>(y - c + j, x - c + i);
      const bool in_band_y = j >= band0 && j < band0 + 2 * l - 1, in_band_x = i >= band0 && i < band0 + 2 * l - 1;
      if (in_band_y) xx += p * (i / l == 1 ? -2 : 1);
      if (in_band_x) yy += p * (j / l == 1 ? -2 : 1);
      const bool left = i >= c - l && i<c, right = i> c && i <= c + l;
      const bool top = j >= c - l && j<c, bottom = j> c && j <= c + l;
      if ((left || right) && (top || bottom)) xy += p * ((left == top) ? 1 : -1);
    }
  const double lobe = l * (2 * l - 1), sq = l * l;
  return {float(xx / lobe), float(yy / lobe), float(xy / sq)};
}

struct Repeat {
  double repeated = 0, matched = 0, chance = 0;
};

// Keypoints of `a` that reappear in `b` where `map` sends them (within
// tol_px, size ratio within 1.4 of `scale`), and how many of those find their
// counterpart as nearest descriptor neighbour.
Repeat repeatability(const std::vector<cv::KeyPoint>& ka, const cv::Mat& da, const std::vector<cv::KeyPoint>& kb,
                     const cv::Mat& db, const std::function<cv::Point2f(cv::Point2f)>& map, double scale,
                     cv::Size size_b, double tol_px) {
  int considered = 0, repeated = 0, matched = 0;
  cv::BFMatcher bf(cv::NORM_L2);
  std::vector<cv::DMatch> nn;
  bf.match(da, db, nn);
  for (std::size_t i = 0; i < ka.size(); ++i) {
    const cv::Point2f m = map(ka[i].pt);
    if (m.x < 20 || m.y < 20 || m.x >= size_b.width - 20 || m.y >= size_b.height - 20) continue;
    ++considered;
    int found = -1;
    for (std::size_t j = 0; j < kb.size() && found < 0; ++j) {
      const double ratio = kb[j].size / (ka[i].size * scale);
      if (cv::norm(kb[j].pt - m) <= tol_px && ratio < 1.4 && ratio > 1 / 1.4) found = int(j);
    }
    if (found < 0) continue;
    ++repeated;
    if (cv::norm(kb[nn[i].trainIdx].pt - m) <= tol_px) ++matched;
  }
  Repeat r;
  r.repeated = considered ? double(repeated) / considered : 0;
  r.matched = repeated ? double(matched) / repeated : 0;
  // A point repeats by chance when some keypoint of b happens to lie within tol_px of it.
  r.chance = double(kb.size()) * CV_PI * tol_px * tol_px / double(size_b.area());
  return r;
}

}  // namespace

TEST(Surf, IntegralImageAndBoxSumsAreExact) {
  const cv::Mat img = texture(97, 61);
  const cv::Mat I = surf::integralImage(img);
  ASSERT_EQ(I.type(), CV_32SC1);
  std::mt19937 rng(3);
  for (int t = 0; t < 300; ++t) {
    const int x = int(rng() % 120) - 10, y = int(rng() % 80) - 10, w = int(rng() % 40), h = int(rng() % 40);
    long brute = 0;
    for (int v = std::max(y, 0); v < std::min(y + h, img.rows); ++v)
      for (int u = std::max(x, 0); u < std::min(x + w, img.cols); ++u) brute += img.at<uchar>(v, u);
    ASSERT_EQ(surf::boxSum(I, x, y, w, h), brute) << x << "," << y << " " << w << "x" << h;
  }
}

TEST(Surf, BoxFilterResponsesMatchBruteForce) {
  const cv::Mat img = texture(200, 200);
  const cv::Mat I = surf::integralImage(img);
  for (int L : {9, 15, 21, 27, 39, 51})
    for (int k = 0; k < 20; ++k) {
      const int x = 30 + 7 * k, y = 40 + 5 * k;
      const surf::HessianResponse a = surf::hessian(I, x, y, L), b = bruteHessian(img, x, y, L);
      ASSERT_NEAR(a.dxx, b.dxx, 1e-3 * (1 + std::abs(b.dxx))) << "L=" << L;
      ASSERT_NEAR(a.dyy, b.dyy, 1e-3 * (1 + std::abs(b.dyy))) << "L=" << L;
      ASSERT_NEAR(a.dxy, b.dxy, 1e-3 * (1 + std::abs(b.dxy))) << "L=" << L;
    }
}

TEST(Surf, FilterSizesFollowThePaper) {
  EXPECT_EQ(surf::filterSizes(0, 4), (std::vector<int>{9, 15, 21, 27}));
  EXPECT_EQ(surf::filterSizes(1, 4), (std::vector<int>{15, 27, 39, 51}));
  EXPECT_EQ(surf::filterSizes(2, 4), (std::vector<int>{27, 51, 75, 99}));
  EXPECT_EQ(surf::filterSizes(3, 4), (std::vector<int>{51, 99, 147, 195}));
}

TEST(Surf, KeypointsAndDescriptorsFollowOpenCvConventions) {
  auto surf = Surf::create(300);
  std::vector<cv::KeyPoint> kps;
  cv::Mat desc;
  surf->detectAndCompute(texture(), cv::noArray(), kps, desc);
  ASSERT_GT(kps.size(), 50u);
  ASSERT_EQ(desc.rows, int(kps.size()));
  EXPECT_EQ(desc.cols, 64);
  EXPECT_EQ(desc.type(), CV_32F);
  for (int i = 0; i < desc.rows; ++i) ASSERT_NEAR(cv::norm(desc.row(i)), 1.0, 1e-4);
  for (const auto& k : kps) {
    ASSERT_GE(k.size, 9.f);
    ASSERT_GE(k.angle, 0.f);
    ASSERT_LT(k.angle, 360.f);
    ASSERT_TRUE(k.class_id == 1 || k.class_id == -1);
    ASSERT_GT(k.response, 300.f);
  }
  auto ext = Surf::create(300, 4, 2, true);
  ext->detectAndCompute(texture(), cv::noArray(), kps, desc);
  EXPECT_EQ(desc.cols, 128);
  EXPECT_EQ(ext->descriptorSize(), 128);
  for (int i = 0; i < desc.rows; ++i) ASSERT_NEAR(cv::norm(desc.row(i)), 1.0, 1e-4);
  // Usable as any cv::Feature2D: OpenCV's matcher and drawing take it unchanged.
  cv::Ptr<cv::Feature2D> f = Surf::create(300, 4, 2, false, true);
  std::vector<cv::KeyPoint> k2;
  cv::Mat d2;
  f->detectAndCompute(texture(), cv::noArray(), k2, d2);
  for (const auto& k : k2) ASSERT_EQ(k.angle, 0.f);  // upright
  cv::FlannBasedMatcher flann;
  std::vector<cv::DMatch> m;
  flann.match(d2, d2, m);
  int self = 0;
  for (const auto& x : m) self += x.queryIdx == x.trainIdx;
  EXPECT_GT(self, int(0.95 * m.size()));
  cv::Mat drawn;
  cv::drawKeypoints(texture(), k2, drawn, cv::Scalar::all(-1), cv::DrawMatchesFlags::DRAW_RICH_KEYPOINTS);
  EXPECT_EQ(drawn.size(), texture().size());
}

TEST(Surf, Deterministic) {
  auto surf = Surf::create(300);
  std::vector<cv::KeyPoint> a, b;
  cv::Mat da, db;
  surf->detectAndCompute(texture(), cv::noArray(), a, da);
  surf->detectAndCompute(texture(), cv::noArray(), b, db);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i].pt, b[i].pt);
    ASSERT_EQ(a[i].angle, b[i].angle);
  }
  EXPECT_EQ(cv::norm(da, db, cv::NORM_INF), 0.0);
}

TEST(Surf, InvariantToRotationScaleAndBrightness) {
  const cv::Mat img = texture(480, 360);
  auto surf = Surf::create(300);
  std::vector<cv::KeyPoint> k0;
  cv::Mat d0;
  surf->detectAndCompute(img, cv::noArray(), k0, d0);
  ASSERT_GT(k0.size(), 80u);
  auto check = [&](const cv::Mat& other, const std::function<cv::Point2f(cv::Point2f)>& map, double scale, double tol,
                   const char* what) {
    std::vector<cv::KeyPoint> k1;
    cv::Mat d1;
    surf->detectAndCompute(other, cv::noArray(), k1, d1);
    const Repeat r = repeatability(k0, d0, k1, d1, map, scale, other.size(), tol);
    std::printf("%s: repeated %.2f (chance %.3f), descriptor matched %.2f\n", what, r.repeated, r.chance, r.matched);
    // Meaningful: far above what random positions would give, and most repeated points match.
    EXPECT_GT(r.repeated, std::max(0.4, 10 * r.chance)) << what << ": chance " << r.chance;
    EXPECT_GT(r.matched, 0.6) << what;
    return r;
  };
  cv::Mat rot;
  cv::rotate(img, rot, cv::ROTATE_90_CLOCKWISE);  // (x, y) -> (h - 1 - y, x)
  check(
      rot, [&](cv::Point2f p) { return cv::Point2f(float(img.rows - 1) - p.y, p.x); }, 1.0, 2.0, "rotation 90");
  cv::Mat big;
  cv::resize(img, big, cv::Size(), 2.0, 2.0, cv::INTER_LINEAR);  // pixel centres: x' = 2x + 0.5
  check(
      big, [](cv::Point2f p) { return cv::Point2f(2 * p.x + 0.5f, 2 * p.y + 0.5f); }, 2.0, 4.0, "scale 2");
  cv::Mat bright;
  img.convertTo(bright, -1, 1.3, 0);
  check(
      bright, [](cv::Point2f p) { return p; }, 1.0, 1.0, "brightness +30 %");
}

TEST(Surf, DegenerateInputsGiveNoKeypoints) {
  auto surf = Surf::create(100);
  std::vector<cv::KeyPoint> k;
  cv::Mat d;
  surf->detectAndCompute(cv::Mat(), cv::noArray(), k, d);
  EXPECT_TRUE(k.empty());
  surf->detectAndCompute(cv::Mat(1, 1, CV_8UC1, cv::Scalar(9)), cv::noArray(), k, d);
  EXPECT_TRUE(k.empty());
  surf->detectAndCompute(texture(14, 14), cv::noArray(), k, d);  // smaller than the first filter's support
  EXPECT_TRUE(k.empty());
  EXPECT_EQ(d.rows, 0);
  // A mask keeps keypoints inside it only.
  cv::Mat mask(360, 480, CV_8UC1, cv::Scalar(0));
  mask(cv::Rect(0, 0, 240, 360)).setTo(255);
  surf->detectAndCompute(texture(), mask, k, d);
  ASSERT_FALSE(k.empty());
  for (const auto& kp : k) ASSERT_LT(kp.pt.x, 240.5f);
}

TEST(Surf, WrongInputsAreClearErrors) {
  auto surf = Surf::create(100);
  std::vector<cv::KeyPoint> k;
  cv::Mat d;
  EXPECT_ERROR_MENTIONS(surf->detectAndCompute(cv::Mat(50, 50, CV_32FC1, cv::Scalar(0.5)), cv::noArray(), k, d),
                        "8-bit");
  EXPECT_ERROR_MENTIONS(surf->detectAndCompute(cv::Mat(50, 50, CV_16UC1), cv::noArray(), k, d), "8-bit");
  EXPECT_ERROR_MENTIONS(surf->detectAndCompute(texture(), cv::Mat(10, 10, CV_8UC1), k, d), "mask");
  EXPECT_ERROR_MENTIONS(Surf::create(-1), "hessianThreshold");
  EXPECT_ERROR_MENTIONS(Surf::create(100, 0), "nOctaves");
  FeatureParams p;
  p.detector = "brisk";
  EXPECT_ERROR_MENTIONS(makeFeatureDetector(p), "brisk", "surf, sift, orb, akaze");
}

// ---- upsampling: octave -1 on the doubled image ----

namespace {
// One bright Gaussian blob of std sigma_px centred at `c` (pixel centres at integers).
cv::Mat gaussianBlob(cv::Size size, cv::Point2f c, double sigma_px) {
  cv::Mat img(size, CV_8UC1);
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x) {
      const double r2 = (x - c.x) * (x - c.x) + (y - c.y) * (y - c.y);
      img.at<uchar>(y, x) = cv::saturate_cast<uchar>(90 + 140 * std::exp(-r2 / (2 * sigma_px * sigma_px)));
    }
  return img;
}
// The strongest keypoint (nullopt when there is none).
std::optional<cv::KeyPoint> strongestKeypoint(const std::vector<cv::KeyPoint>& k) {
  if (k.empty()) return std::nullopt;
  return *std::max_element(k.begin(), k.end(),
                           [](const cv::KeyPoint& a, const cv::KeyPoint& b) { return a.response < b.response; });
}
}  // namespace

TEST(Surf, UpsamplingFindsMoreKeypointsOnASmallImage) {
  const cv::Mat small = texture(80, 100, 5, 80, 6);  // fine print, a distant object's ROI
  auto plain = Surf::create(400), doubled = Surf::create(400, 4, 2, false, false, true);
  EXPECT_FALSE(plain->getUpsample());
  EXPECT_TRUE(doubled->getUpsample());
  std::vector<cv::KeyPoint> k0, k1;
  cv::Mat d0, d1;
  plain->detectAndCompute(small, cv::noArray(), k0, d0);
  doubled->detectAndCompute(small, cv::noArray(), k1, d1);
  std::printf("80x100 px: %zu keypoints, %zu upsampled\n", k0.size(), k1.size());
  EXPECT_GE(2 * k1.size(), 3 * std::max<std::size_t>(k0.size(), 5));
  ASSERT_EQ(d1.rows, int(k1.size()));
  int below_first_octave = 0;
  for (const auto& k : k1) {
    // In the input's pixels, and at the scales of octave -1 (9 / 2 at least) and up.
    ASSERT_TRUE(k.pt.x >= 0 && k.pt.y >= 0 && k.pt.x <= small.cols - 1 && k.pt.y <= small.rows - 1) << k.pt;
    ASSERT_GE(k.size, 4.5f);
    ASSERT_GE(k.octave, -1);
    below_first_octave += k.octave == -1;
    if (k.octave == -1) {
      ASSERT_LE(k.size, 27.f / 2);  // octave -1's filters: 9 .. 27 on the doubled image
    }
  }
  EXPECT_GE(below_first_octave, 10);
  for (int i = 0; i < d1.rows; ++i) ASSERT_NEAR(cv::norm(d1.row(i)), 1.0, 1e-4);
  // Switching back gives the input resolution's keypoints exactly.
  doubled->setUpsample(false);
  std::vector<cv::KeyPoint> k2;
  doubled->detect(small, k2);
  ASSERT_EQ(k2.size(), k0.size());
  for (std::size_t i = 0; i < k0.size(); ++i) ASSERT_EQ(k2[i].pt, k0[i].pt);
}

// Position and scale come back in the input's pixels: a blob of known centre and
// size is found where it is, at the same scale either way. Doubling without the
// half-pixel shift of the pixel centres would put it 0.25 px up and left.
TEST(Surf, UpsampledKeypointsHaveTheInputsPositionAndScale) {
  const cv::Point2f centre(31.3f, 28.6f);
  double size_per_sigma = 0;  // of the input resolution's keypoint on the largest blob
  for (double sigma : {4.0, 3.0, 2.0}) {
    const cv::Mat img = gaussianBlob({64, 60}, centre, sigma);
    std::optional<cv::KeyPoint> kp[2];
    for (bool upsample : {false, true}) {
      std::vector<cv::KeyPoint> k;
      Surf::create(100, 4, 2, false, false, upsample)->detect(img, k);
      kp[upsample] = strongestKeypoint(k);
    }
    ASSERT_TRUE(kp[1]) << "sigma " << sigma;
    std::printf("blob sigma %.0f px: upsampled at (%.3f, %.3f), size %.2f", sigma, kp[1]->pt.x, kp[1]->pt.y,
                kp[1]->size);
    if (kp[0]) std::printf("; input resolution at (%.3f, %.3f), size %.2f", kp[0]->pt.x, kp[0]->pt.y, kp[0]->size);
    std::printf("\n");
    EXPECT_LT(cv::norm(kp[1]->pt - centre), 0.1) << "sigma " << sigma;
    if (sigma >= 3) {  // big enough for the input resolution's first filters
      ASSERT_TRUE(kp[0]);
      EXPECT_LT(cv::norm(kp[0]->pt - centre), 0.1);
      EXPECT_NEAR(kp[1]->size / kp[0]->size, 1.0, 0.05) << "sigma " << sigma;
      if (size_per_sigma == 0) size_per_sigma = kp[0]->size / sigma;
    }
    // The scale follows the blob's, on the same scale either way (also where only
    // the doubled image resolves it).
    EXPECT_NEAR(kp[1]->size / sigma, size_per_sigma, 0.1 * size_per_sigma) << "sigma " << sigma;
  }
}

TEST(Surf, UpsampledDescriptorsOfProvidedKeypoints) {
  const cv::Mat img = texture(160, 120, 3, 120, 8);
  auto surf = Surf::create(300, 4, 2, false, false, true);
  std::vector<cv::KeyPoint> found;
  cv::Mat d_found;
  surf->detectAndCompute(img, cv::noArray(), found, d_found);
  ASSERT_GT(found.size(), 20u);
  std::vector<cv::KeyPoint> given = found;
  for (auto& k : given) k.angle = -1;
  cv::Mat d_given;
  surf->compute(img, given, d_given);
  ASSERT_EQ(given.size(), found.size());
  int same = 0;
  for (std::size_t i = 0; i < found.size(); ++i) {
    ASSERT_EQ(given[i].pt, found[i].pt);  // kept in the input's pixels
    ASSERT_EQ(given[i].size, found[i].size);
    same += cv::norm(d_given.row(int(i)), d_found.row(int(i)), cv::NORM_INF) < 1e-3;
  }
  EXPECT_GT(same, int(found.size() * 0.95));
}

TEST(Surf, UpsampleIsAConfigFlag) {
  const auto section = [](const std::string& upsample) {
    std::string yaml =
        "features:\n  detector: surf\n  hessian_threshold: 400\n  octaves: 4\n  octave_layers: 2\n"
        "  extended: false\n  upright: false\n  max_features: 1000\n";
    if (!upsample.empty()) yaml += "  upsample: " + upsample + "\n";
    return ConfigNode::parse(yaml, "perception.yaml");
  };
  EXPECT_TRUE(parseFeatureParams(section("true").child("features")).upsample);
  EXPECT_FALSE(parseFeatureParams(section("false").child("features")).upsample);
  EXPECT_ERROR_MENTIONS(parseFeatureParams(section("2").child("features")), "perception.yaml", "features.upsample",
                        "true or false");
  EXPECT_ERROR_MENTIONS(parseFeatureParams(section("[true]").child("features")), "features.upsample");
  EXPECT_ERROR_MENTIONS(parseFeatureParams(section("").child("features")), "features.upsample", "missing");
  // The shipped config sets it, and the detector it makes follows it.
  const FeatureParams shipped =
      parseFeatureParams(ConfigNode::loadFile(kConfigs + "/perception.yaml").child("features"));
  FeatureParams on = shipped;
  on.upsample = true;
  const cv::Ptr<cv::Feature2D> made = makeFeatureDetector(on);
  ASSERT_TRUE(dynamic_cast<Surf*>(made.get()));
  EXPECT_TRUE(dynamic_cast<Surf*>(made.get())->getUpsample());
}

TEST(SharedData, BoxInSceneHomographyAgreesWithIndependentSift) {
  VSGRASP_REQUIRE_SHARED(box_path, "opencv/box.png");
  VSGRASP_REQUIRE_SHARED(scene_path, "opencv/box_in_scene.png");
  const cv::Mat box = cv::imread(box_path, cv::IMREAD_GRAYSCALE), scene = cv::imread(scene_path, cv::IMREAD_GRAYSCALE);
  // Homography from a detector: nearest-neighbour ratio test + RANSAC.
  auto homography = [&](cv::Feature2D& f) {
    std::vector<cv::KeyPoint> kb, ks;
    cv::Mat db, ds;
    f.detectAndCompute(box, cv::noArray(), kb, db);
    f.detectAndCompute(scene, cv::noArray(), ks, ds);
    cv::FlannBasedMatcher m;
    std::vector<std::vector<cv::DMatch>> knn;
    m.knnMatch(db, ds, knn, 2);
    std::vector<cv::Point2f> a, b;
    for (const auto& x : knn)
      if (x.size() == 2 && x[0].distance < 0.75f * x[1].distance)
        a.push_back(kb[x[0].queryIdx].pt), b.push_back(ks[x[0].trainIdx].pt);
    return cv::findHomography(a, b, cv::RANSAC, 3.0);
  };
  // The independent estimate: SIFT, another detector and descriptor. Two
  // unrelated feature pipelines agreeing on the box's corners within a few
  // pixels is only likely when both are right.
  auto sift = cv::SIFT::create();
  const cv::Mat Hs = homography(*sift);
  auto surf = Surf::create(400);
  const cv::Mat Hu = homography(*surf);
  ASSERT_FALSE(Hs.empty());
  ASSERT_FALSE(Hu.empty());
  std::vector<cv::Point2f> corners = {
      {0, 0}, {float(box.cols), 0}, {float(box.cols), float(box.rows)}, {0, float(box.rows)}};
  std::vector<cv::Point2f> cs, cu;
  cv::perspectiveTransform(corners, cs, Hs);
  cv::perspectiveTransform(corners, cu, Hu);
  for (int i = 0; i < 4; ++i) EXPECT_LT(cv::norm(cs[i] - cu[i]), 5.0) << "corner " << i;
}
