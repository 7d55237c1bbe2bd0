#pragma once
// Matching one set of features against a reference (paper §IV): a FLANN index
// over the reference descriptors (kd-trees for float descriptors, LSH for
// binary ones), k = 2 nearest neighbours with Lowe's ratio test, optionally
// the SURF Laplacian-sign check, then a RANSAC homography whose inlier count
// is the detection's quality index q.
#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/flann.hpp>

#include <memory>
#include <vector>

#include "vsgrasp/clouds/param_range.h"
#include "vsgrasp/perception/roi.h"

namespace vsgrasp {

class ConfigNode;

struct FeatureSet {
  std::vector<cv::KeyPoint> keypoints;  // in full-image pixel coordinates
  cv::Mat descriptors;                  // one row per keypoint
  cv::Rect region;                      // where they were computed (the ROI's box + margin)
  bool empty() const { return keypoints.empty(); }
};

struct MatchParams {
  double ratio = 0.7;           // Lowe's ratio test
  bool check_laplacian = true;  // SURF: only match keypoints of equal Laplacian sign (class_id)
  double ransac_reprojection_px = 3.0;
  int min_inliers = 8;            // a detection needs at least this many RANSAC inliers
  int kd_trees = 1, checks = 32;  // FLANN kd-tree parameters
  double max_scale_ratio = 4.0;   // homography sanity: local scale within [1/r, r]
  double max_anisotropy = 3.0;    // homography sanity: ratio of singular values of its linear part
  bool homography_sanity = true;  // false (the paper): any homography RANSAC finds counts, the two above unused
  bool hough_precheck = true;     // false (the paper): RANSAC on every reference with enough ratio-test matches
  void validate() const;
  // The ranges validate() and the loader (perception.yaml matching) check.
  static constexpr ParamRange kRatio{0.01, 1}, kRansacReprojectionPx{0.1, 50}, kMinInliers{4, 10000}, kKdTrees{1, 64},
      kChecks{1, 100000}, kMaxScaleRatio{1, 100}, kMaxAnisotropy{1, 100};
};
MatchParams parseMatchParams(const ConfigNode& section);

struct HomographyMatch {
  std::vector<cv::DMatch> matches;     // query -> reference pairs that passed the ratio (and sign) test
  std::vector<char> inliers;           // per match: RANSAC inlier
  cv::Matx33d H = cv::Matx33d::eye();  // maps reference pixels to query pixels
  int inlier_count = 0;                // the quality index q
  bool homography_found = false;
  bool sane = false;  // not degenerate, plausible scale and shear
  bool valid(const MatchParams& p) const { return homography_found && sane && inlier_count >= p.min_inliers; }
};

// A reference with its FLANN index built once.
class IndexedFeatures {
 public:
  IndexedFeatures(FeatureSet features, const MatchParams& params);
  const FeatureSet& features() const { return set_; }
  // The k = 2 neighbours of each query descriptor, filtered by the ratio test.
  std::vector<cv::DMatch> ratioMatches(const FeatureSet& query) const;

 private:
  FeatureSet set_;
  MatchParams params_;
  std::shared_ptr<cv::flann::Index> index_;
  bool binary_ = false;
};

HomographyMatch matchFeatures(const FeatureSet& query, const IndexedFeatures& reference, const MatchParams& p);

// Homography sanity: finite, orientation-preserving, local scale within
// [1/max_scale, max_scale] and singular-value ratio below max_anisotropy
// at the reference region's centre.
bool homographyIsSane(const cv::Matx33d& H, cv::Point2d at, const MatchParams& p);

// Features of an ROI's 2D projection: the ROI's bounding box grown by
// margin_px (clipped to the image) is cropped, the ROI's mask restricts the
// keypoints, and the keypoints come back in full-image coordinates.
FeatureSet computeRoiFeatures(cv::Feature2D& detector, const cv::Mat& image, const Roi& roi, int margin_px);

}  // namespace vsgrasp
