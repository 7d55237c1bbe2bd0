#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "../test_util.h"
#include "test_texture.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/perception/feature_matcher.h"
#include "vsgrasp/perception/features.h"
#include "vsgrasp/perception/surf.h"

using namespace vsgrasp;

namespace {

cv::Mat sceneTexture(int w, int h, unsigned seed) { return vsgrasp::test::texture(w, h, seed, 300, 20); }

FeatureSet features(cv::Feature2D& f, const cv::Mat& img) {
  FeatureSet s;
  f.detectAndCompute(img, cv::noArray(), s.keypoints, s.descriptors);
  s.region = cv::Rect(0, 0, img.cols, img.rows);
  return s;
}

double cornerError(const cv::Matx33d& A, const cv::Matx33d& B, cv::Size size) {
  double worst = 0;
  for (cv::Point2d c : {cv::Point2d(0, 0), cv::Point2d(size.width, 0), cv::Point2d(size.width, size.height),
                        cv::Point2d(0, size.height)}) {
    const cv::Vec3d a = A * cv::Vec3d(c.x, c.y, 1), b = B * cv::Vec3d(c.x, c.y, 1);
    worst = std::max(worst, std::hypot(a[0] / a[2] - b[0] / b[2], a[1] / a[2] - b[1] / b[2]));
  }
  return worst;
}

}  // namespace

TEST(Matching, RecoversAKnownHomography) {
  const cv::Mat ref = sceneTexture(320, 240, 11);
  // A rotation of 20 degrees, scale 1.2 and a little perspective.
  const cv::Matx33d H(1.12, -0.41, 60, 0.41, 1.12, 10, 0.0002, 0.0001, 1);
  cv::Mat scene;
  cv::warpPerspective(ref, scene, cv::Mat(H), cv::Size(560, 460), cv::INTER_LINEAR, cv::BORDER_CONSTANT,
                      cv::Scalar(90));
  auto surf = Surf::create(300);
  MatchParams p;
  const IndexedFeatures reference(features(*surf, ref), p);
  const HomographyMatch m = matchFeatures(features(*surf, scene), reference, p);
  ASSERT_TRUE(m.valid(p)) << m.inlier_count << " inliers";
  EXPECT_GT(m.inlier_count, 40);
  EXPECT_LT(cornerError(m.H, H, ref.size()), 2.0);
  int inl = 0;
  for (char c : m.inliers) inl += c;
  EXPECT_EQ(inl, m.inlier_count);
}

TEST(Matching, UnrelatedImagesGiveNoDetection) {
  auto surf = Surf::create(300);
  MatchParams p;
  const IndexedFeatures reference(features(*surf, sceneTexture(320, 240, 1)), p);
  const HomographyMatch m = matchFeatures(features(*surf, sceneTexture(320, 240, 2)), reference, p);
  EXPECT_FALSE(m.valid(p)) << m.inlier_count << " inliers";
}

TEST(Matching, LaplacianSignCheckAndRatioTest) {
  auto surf = Surf::create(300);
  const cv::Mat img = sceneTexture(320, 240, 5);
  FeatureSet q = features(*surf, img);
  MatchParams p;
  const IndexedFeatures reference(q, p);
  for (const auto& d : reference.ratioMatches(q))
    EXPECT_EQ(q.keypoints[d.queryIdx].class_id, reference.features().keypoints[d.trainIdx].class_id);
  // Flip every query sign: with the check no match survives, without it they all do.
  for (auto& k : q.keypoints) k.class_id = -k.class_id;
  EXPECT_TRUE(reference.ratioMatches(q).empty());
  MatchParams off = p;
  off.check_laplacian = false;
  const IndexedFeatures unchecked(reference.features(), off);
  EXPECT_GT(unchecked.ratioMatches(q).size(), q.keypoints.size() / 2);
  // A stricter ratio keeps fewer matches.
  MatchParams strict = off;
  strict.ratio = 0.3;
  const cv::Mat other = sceneTexture(320, 240, 6);
  const IndexedFeatures a(features(*surf, other), off), b(features(*surf, other), strict);
  EXPECT_LE(b.ratioMatches(q).size(), a.ratioMatches(q).size());
}

TEST(Matching, HomographySanity) {
  MatchParams p;
  EXPECT_TRUE(homographyIsSane(cv::Matx33d::eye(), {100, 100}, p));
  EXPECT_FALSE(homographyIsSane(cv::Matx33d(-1, 0, 200, 0, 1, 0, 0, 0, 1), {100, 100}, p));  // mirrored
  EXPECT_FALSE(homographyIsSane(cv::Matx33d(10, 0, 0, 0, 10, 0, 0, 0, 1), {100, 100}, p));   // too large
  EXPECT_FALSE(homographyIsSane(cv::Matx33d(4, 0, 0, 0, 0.5, 0, 0, 0, 1), {100, 100}, p));   // sheared flat
  EXPECT_FALSE(homographyIsSane(cv::Matx33d(1, 0, 0, 0, 1, 0, 0, 0, 0), {100, 100}, p));     // degenerate
}

// matching.homography_sanity false (the paper): a homography RANSAC finds is a detection
// whatever its scale; ours rejects a view 5x larger than the reference (max_scale_ratio 4).
TEST(Matching, HomographySanityCanBeSwitchedOff) {
  auto surf = Surf::create(300);
  const cv::Mat ref = sceneTexture(160, 120, 4);
  cv::Mat scene;
  const cv::Matx33d H(5, 0, 10, 0, 5, 10, 0, 0, 1);
  cv::warpPerspective(ref, scene, cv::Mat(H), cv::Size(840, 640));
  MatchParams p;
  const IndexedFeatures reference(features(*surf, ref), p);
  const FeatureSet query = features(*surf, scene);
  const HomographyMatch checked = matchFeatures(query, reference, p);
  ASSERT_TRUE(checked.homography_found);
  ASSERT_GE(checked.inlier_count, p.min_inliers);
  EXPECT_FALSE(checked.valid(p)) << "scale 5 > max_scale_ratio " << p.max_scale_ratio;
  MatchParams paper = p;
  paper.homography_sanity = false;
  EXPECT_TRUE(matchFeatures(query, IndexedFeatures(reference.features(), paper), paper).valid(paper));
}

// matching.hough_precheck false (the paper): RANSAC runs on every reference with enough
// ratio-test matches. Ours skips it when no rotation and scale are shared by min_inliers of
// the matches: here the keypoints' angles and sizes are scattered (positions and descriptors
// as they were), so the pre-check skips a view RANSAC would have found.
TEST(Matching, HoughPrecheckCanBeSwitchedOff) {
  auto surf = Surf::create(300);
  const cv::Mat ref = sceneTexture(200, 150, 4);
  cv::Mat scene;
  const cv::Matx33d H(0.95, -0.17, 30, 0.17, 0.95, 15, 0, 0, 1);
  cv::warpPerspective(ref, scene, cv::Mat(H), cv::Size(300, 240));
  MatchParams p;
  FeatureSet ref_features = features(*surf, ref);
  for (cv::KeyPoint& k : ref_features.keypoints) k.angle = 0;  // upright SURF has none: one to turn from
  const IndexedFeatures reference(ref_features, p);
  FeatureSet query = features(*surf, scene);
  ASSERT_TRUE(matchFeatures(query, reference, p).valid(p)) << "as seen, the pre-check passes";
  for (std::size_t i = 0; i < query.keypoints.size(); ++i) {
    cv::KeyPoint& k = query.keypoints[i];
    k.angle = float((i % 12) * 30 + 15);                          // 12 rotations, 30 deg apart
    k.size *= float(std::pow(2.0, double((i / 12) % 10) - 4.5));  // 10 scales, an octave apart
  }
  const HomographyMatch skipped = matchFeatures(query, reference, p);
  ASSERT_GE(int(skipped.matches.size()), p.min_inliers) << "enough matches for RANSAC";
  // Spread over 12 x 10 bins of rotation and scale: a 2 x 2 window gets matches / 30 on average.
  EXPECT_LT(int(skipped.matches.size()), 30 * p.min_inliers) << "so few that no window gathers min_inliers";
  EXPECT_FALSE(skipped.homography_found) << skipped.matches.size() << " matches, RANSAC skipped";
  MatchParams paper = p;
  paper.hough_precheck = false;
  const HomographyMatch found = matchFeatures(query, IndexedFeatures(reference.features(), paper), paper);
  EXPECT_TRUE(found.valid(paper)) << found.inlier_count << " inliers";
}

TEST(Matching, BinaryDescriptorsUseLsh) {
  FeatureParams fp;
  fp.detector = "orb";
  auto orb = makeFeatureDetector(fp);
  const cv::Mat ref = sceneTexture(320, 240, 8);
  cv::Mat scene;
  const cv::Matx33d H(0.95, -0.17, 40, 0.17, 0.95, 20, 0, 0, 1);
  cv::warpPerspective(ref, scene, cv::Mat(H), cv::Size(420, 340));
  MatchParams p;
  p.check_laplacian = false;
  const IndexedFeatures reference(features(*orb, ref), p);
  const HomographyMatch m = matchFeatures(features(*orb, scene), reference, p);
  ASSERT_TRUE(m.valid(p));
  EXPECT_LT(cornerError(m.H, H, ref.size()), 3.0);
  // Mixing descriptor kinds is refused.
  auto surf = Surf::create(300);
  EXPECT_ERROR_MENTIONS(reference.ratioMatches(features(*surf, scene)), "differ");
}

TEST(Matching, RoiFeaturesStayInsideTheRoiAndUseImageCoordinates) {
  const cv::Mat img = sceneTexture(400, 300, 9);
  Roi roi;
  roi.bbox = cv::Rect(120, 80, 150, 120);
  roi.mask = cv::Mat(roi.bbox.size(), CV_8UC1, cv::Scalar(0));
  cv::circle(roi.mask, {75, 60}, 55, cv::Scalar(255), cv::FILLED);
  for (bool upsample : {false, true}) {
    SCOPED_TRACE(upsample ? "upsampled" : "input resolution");
    auto surf = Surf::create(200, 4, 2, false, false, upsample);
    const FeatureSet fs = computeRoiFeatures(*surf, img, roi, 20);
    ASSERT_GT(fs.keypoints.size(), 5u);
    EXPECT_EQ(fs.region, cv::Rect(100, 60, 190, 160));
    for (const auto& k : fs.keypoints) {
      const cv::Point p(cvRound(k.pt.x) - roi.bbox.x, cvRound(k.pt.y) - roi.bbox.y);
      ASSERT_TRUE(cv::Rect(0, 0, roi.mask.cols, roi.mask.rows).contains(p));
      ASSERT_TRUE(roi.mask.at<uchar>(p)) << k.pt;
    }
    // The same keypoints as on the full image, where the ROI is.
    std::vector<cv::KeyPoint> full;
    surf->detect(img, full);
    int same = 0;
    for (const auto& k : fs.keypoints)
      for (const auto& f : full) same += cv::norm(k.pt - f.pt) < 0.01 && std::abs(k.size - f.size) < 0.01;
    EXPECT_GT(same, int(fs.keypoints.size() * 0.8));
    // An ROI smaller than the smallest filter gives nothing, and no crash.
    Roi tiny;
    tiny.bbox = cv::Rect(10, 10, 4, 4);
    tiny.mask = cv::Mat(4, 4, CV_8UC1, cv::Scalar(255));
    EXPECT_TRUE(computeRoiFeatures(*surf, img, tiny, 0).empty());
  }
}

// A distant object's ROI: fine print too small for the 9x9 filter at the
// input's resolution. Upsampled, SURF still matches a copy rotated by 25 degrees
// and shrunk to 0.8, and finds the true homography.
TEST(Matching, UpsampledSurfMatchesASmallRotatedScaledCopy) {
  const cv::Mat ref = vsgrasp::test::texture(90, 110, 21, 90, 6);
  const double a = 25 * CV_PI / 180, s = 0.8;
  const cv::Matx33d H(s * std::cos(a), -s * std::sin(a), 50, s * std::sin(a), s * std::cos(a), 10, 0, 0, 1);
  cv::Mat scene;
  cv::warpPerspective(ref, scene, cv::Mat(H), cv::Size(150, 130), cv::INTER_LINEAR, cv::BORDER_CONSTANT,
                      cv::Scalar(128));
  MatchParams p;
  int inliers[2] = {};
  for (bool upsample : {false, true}) {
    auto surf = Surf::create(400, 4, 2, false, false, upsample);
    const HomographyMatch m = matchFeatures(features(*surf, scene), IndexedFeatures(features(*surf, ref), p), p);
    inliers[upsample] = m.valid(p) ? m.inlier_count : 0;
    std::printf("%s: %d keypoints in the reference, %d inliers\n", upsample ? "upsampled" : "input resolution",
                features(*surf, ref).descriptors.rows, m.inlier_count);
    if (upsample) {
      ASSERT_TRUE(m.valid(p)) << m.inlier_count << " inliers";
      EXPECT_LT(cornerError(m.H, H, ref.size()), 2.0);
    }
  }
  EXPECT_GE(inliers[1], 2 * std::max(inliers[0], 4));
}

TEST(SharedData, BoxIntoBoxInSceneWithOurMatcher) {
  VSGRASP_REQUIRE_SHARED(box_path, "opencv/box.png");
  VSGRASP_REQUIRE_SHARED(scene_path, "opencv/box_in_scene.png");
  const cv::Mat box = cv::imread(box_path, cv::IMREAD_GRAYSCALE), scene = cv::imread(scene_path, cv::IMREAD_GRAYSCALE);
  auto surf = Surf::create(400);
  MatchParams p;
  const IndexedFeatures reference(features(*surf, box), p);
  const HomographyMatch m = matchFeatures(features(*surf, scene), reference, p);
  ASSERT_TRUE(m.valid(p));
  // Independent estimate: OpenCV's SIFT with brute-force matching and RANSAC
  // (another detector, descriptor and matcher).
  auto sift = cv::SIFT::create();
  FeatureSet a = features(*sift, box), b = features(*sift, scene);
  cv::BFMatcher bf(cv::NORM_L2);
  std::vector<std::vector<cv::DMatch>> knn;
  bf.knnMatch(a.descriptors, b.descriptors, knn, 2);
  std::vector<cv::Point2f> src, dst;
  for (const auto& k : knn)
    if (k.size() == 2 && k[0].distance < 0.75f * k[1].distance)
      src.push_back(a.keypoints[k[0].queryIdx].pt), dst.push_back(b.keypoints[k[0].trainIdx].pt);
  const cv::Mat Hs = cv::findHomography(src, dst, cv::RANSAC, 3.0);
  ASSERT_FALSE(Hs.empty());
  EXPECT_LT(cornerError(m.H, cv::Matx33d(Hs), box.size()), 5.0);
  EXPECT_GT(m.inlier_count, 20);
}
