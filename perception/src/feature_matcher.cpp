#include "vsgrasp/perception/feature_matcher.h"

#include <opencv2/calib3d.hpp>

#include <cmath>

#include "vsgrasp/clouds/config.h"
#include "vsgrasp/clouds/error.h"

namespace vsgrasp {

void MatchParams::validate() const {
  const std::string what = "matching";
  requireInRange(what, "ratio", ratio, kRatio);
  requireInRange(what, "ransac_reprojection_px", ransac_reprojection_px, kRansacReprojectionPx);
  requireInRange(what, "min_inliers", min_inliers, kMinInliers);  // a homography needs 4
  requireInRange(what, "kd_trees", kd_trees, kKdTrees);
  requireInRange(what, "checks", checks, kChecks);
  requireInRange(what, "max_scale_ratio", max_scale_ratio, kMaxScaleRatio);
  requireInRange(what, "max_anisotropy", max_anisotropy, kMaxAnisotropy);
}

MatchParams parseMatchParams(const ConfigNode& m) {
  MatchParams p;
  p.ratio = m.number("ratio", MatchParams::kRatio);
  p.check_laplacian = m.flag("check_laplacian");
  p.ransac_reprojection_px = m.number("ransac_reprojection_px", MatchParams::kRansacReprojectionPx);
  p.min_inliers = m.integer("min_inliers", MatchParams::kMinInliers);
  p.kd_trees = m.integer("kd_trees", MatchParams::kKdTrees);
  p.checks = m.integer("checks", MatchParams::kChecks);
  p.max_scale_ratio = m.number("max_scale_ratio", MatchParams::kMaxScaleRatio);
  p.max_anisotropy = m.number("max_anisotropy", MatchParams::kMaxAnisotropy);
  p.homography_sanity = m.flag("homography_sanity");
  p.hough_precheck = m.flag("hough_precheck");
  m.rejectUnknownKeys();
  return p;
}

IndexedFeatures::IndexedFeatures(FeatureSet features, const MatchParams& params)
    : set_(std::move(features)), params_(params) {
  params_.validate();
  if (set_.descriptors.rows != int(set_.keypoints.size()))
    throw Error("matching: reference has " + std::to_string(set_.keypoints.size()) + " keypoints but " +
                std::to_string(set_.descriptors.rows) + " descriptors");
  if (set_.descriptors.empty()) return;
  binary_ = set_.descriptors.type() == CV_8U;
  if (!binary_ && set_.descriptors.type() != CV_32F)
    throw Error("matching: descriptors must be CV_32F (SURF, SIFT) or CV_8U (ORB, AKAZE)");
  if (binary_)
    index_ = std::make_shared<cv::flann::Index>(set_.descriptors, cv::flann::LshIndexParams(12, 20, 2),
                                                cvflann::FLANN_DIST_HAMMING);
  else
    index_ = std::make_shared<cv::flann::Index>(set_.descriptors, cv::flann::KDTreeIndexParams(params_.kd_trees));
}

std::vector<cv::DMatch> IndexedFeatures::ratioMatches(const FeatureSet& query) const {
  std::vector<cv::DMatch> out;
  if (!index_ || query.descriptors.empty() || set_.keypoints.size() < 2) return out;
  if (query.descriptors.type() != set_.descriptors.type() || query.descriptors.cols != set_.descriptors.cols)
    throw Error("matching: query and reference descriptors differ in type or length (different detectors?)");
  cv::Mat idx, dist;
  index_->knnSearch(query.descriptors, idx, dist, 2, cv::flann::SearchParams(params_.checks));
  for (int i = 0; i < idx.rows; ++i) {
    const int a = idx.at<int>(i, 0), b = idx.at<int>(i, 1);
    if (a < 0 || b < 0) continue;
    // FLANN reports squared L2 for kd-trees and Hamming counts for LSH.
    const float d0 = binary_ ? float(dist.at<int>(i, 0)) : std::sqrt(dist.at<float>(i, 0));
    const float d1 = binary_ ? float(dist.at<int>(i, 1)) : std::sqrt(dist.at<float>(i, 1));
    if (!(d0 < params_.ratio * d1)) continue;
    if (params_.check_laplacian && query.keypoints[i].class_id != set_.keypoints[a].class_id) continue;
    out.emplace_back(i, a, d0);
  }
  return out;
}

bool homographyIsSane(const cv::Matx33d& H, cv::Point2d at, const MatchParams& p) {
  for (double v : H.val)
    if (!std::isfinite(v)) return false;
  const cv::Vec3d q = H * cv::Vec3d(at.x, at.y, 1.0);
  if (!(q[2] > 1e-9)) return false;  // the point must stay in front
  // Jacobian of the projective map at `at`.
  const double w = q[2];
  const double u = q[0] / w, v = q[1] / w;
  const cv::Matx22d J((H(0, 0) - u * H(2, 0)) / w, (H(0, 1) - u * H(2, 1)) / w, (H(1, 0) - v * H(2, 0)) / w,
                      (H(1, 1) - v * H(2, 1)) / w);
  const double det = cv::determinant(J);
  if (!(det > 0)) return false;  // a mirror image is not the object seen again
  cv::Matx21d sv;
  cv::SVD::compute(J, sv, cv::SVD::NO_UV);
  const double scale = std::sqrt(det);
  if (scale > p.max_scale_ratio || scale < 1.0 / p.max_scale_ratio) return false;
  return sv(0) / std::max(sv(1), 1e-12) <= p.max_anisotropy;
}

namespace {
// Lowe's Hough pre-check: matches of a true view agree on the rotation and
// scale between the keypoints. Votes in 30-degree x 1-octave bins; when no
// 2x2 block of bins holds min_inliers votes, RANSAC could not find that many
// inliers either, and is skipped (it is the costly part on unrelated references).
bool consistentEnough(const std::vector<cv::DMatch>& matches, const FeatureSet& q, const FeatureSet& r, int needed) {
  constexpr int kA = 12, kS = 10;
  int votes[kA][kS] = {};
  for (const auto& m : matches) {
    const cv::KeyPoint &a = q.keypoints[m.queryIdx], &b = r.keypoints[m.trainIdx];
    double da = (a.angle < 0 || b.angle < 0) ? 0.0 : a.angle - b.angle;
    da -= 360.0 * std::floor(da / 360.0);
    const int ia = std::min(kA - 1, int(da / 30.0));
    const int is =
        std::clamp(int(std::floor(std::log2(std::max(a.size, 1e-3f) / std::max(b.size, 1e-3f)))) + kS / 2, 0, kS - 1);
    ++votes[ia][is];
  }
  for (int ia = 0; ia < kA; ++ia)
    for (int is = 0; is + 1 < kS; ++is) {
      const int ib = (ia + 1) % kA;  // angles wrap around
      if (votes[ia][is] + votes[ia][is + 1] + votes[ib][is] + votes[ib][is + 1] >= needed) return true;
    }
  return false;
}
}  // namespace

HomographyMatch matchFeatures(const FeatureSet& query, const IndexedFeatures& ref, const MatchParams& p) {
  HomographyMatch m;
  m.matches = ref.ratioMatches(query);
  // RANSAC cannot find more inliers than there are matches: skip it when the
  // detection is impossible anyway (most references, most frames).
  if (int(m.matches.size()) < std::max(4, p.min_inliers)) return m;
  if (p.hough_precheck && !consistentEnough(m.matches, query, ref.features(), p.min_inliers)) return m;
  std::vector<cv::Point2f> src, dst;
  for (const auto& d : m.matches) {
    src.push_back(ref.features().keypoints[d.trainIdx].pt);
    dst.push_back(query.keypoints[d.queryIdx].pt);
  }
  std::vector<uchar> mask;
  const cv::Mat H = cv::findHomography(src, dst, cv::RANSAC, p.ransac_reprojection_px, mask, 500, 0.995);
  if (H.empty()) return m;
  m.homography_found = true;
  m.H = cv::Matx33d(H);
  m.inliers.assign(mask.begin(), mask.end());
  for (uchar c : mask) m.inlier_count += c != 0;
  const cv::Rect r = ref.features().region;
  const cv::Point2d centre =
      r.area() > 0 ? cv::Point2d(r.x + r.width / 2.0, r.y + r.height / 2.0) : cv::Point2d(src[0]);
  m.sane = !p.homography_sanity || homographyIsSane(m.H, centre, p);
  return m;
}

FeatureSet computeRoiFeatures(cv::Feature2D& detector, const cv::Mat& image, const Roi& roi, int margin_px) {
  FeatureSet fs;
  if (image.empty() || roi.bbox.area() <= 0) return fs;
  const cv::Rect img_rect(0, 0, image.cols, image.rows);
  const cv::Rect box = roi.bbox & img_rect;
  if (box.area() <= 0 || roi.mask.size() != roi.bbox.size())
    throw Error("ROI features: the ROI's box and mask do not fit the image");
  fs.region =
      cv::Rect(box.x - margin_px, box.y - margin_px, box.width + 2 * margin_px, box.height + 2 * margin_px) & img_rect;
  // The mask covers the ROI itself; the margin only gives the filters their support.
  cv::Mat mask(fs.region.size(), CV_8UC1, cv::Scalar(0));
  roi.mask(cv::Rect(box.x - roi.bbox.x, box.y - roi.bbox.y, box.width, box.height))
      .copyTo(mask(cv::Rect(box.x - fs.region.x, box.y - fs.region.y, box.width, box.height)));
  detector.detectAndCompute(image(fs.region), mask, fs.keypoints, fs.descriptors);
  for (auto& k : fs.keypoints) k.pt += cv::Point2f(float(fs.region.x), float(fs.region.y));
  return fs;
}

}  // namespace vsgrasp
