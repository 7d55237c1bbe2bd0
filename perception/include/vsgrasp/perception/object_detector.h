#pragma once
// Object detection (paper §IV): each frame, ROIs of the object's size are
// extracted, features computed on each ROI's 2D projection, and matched
// against the references picked from the probabilistic database. A valid
// match (enough RANSAC inliers, sane homography) is a detection (h, q, t, a).
//
// Position h of a cylinder: the centroid of the ROI's visible points lies in
// front of the axis. For a visible half-cylinder seen from distance d >> r,
// pixels are uniform across its width, so the mean depth offset of the
// surface from the axis is r * E[cos t] with density cos t on [-pi/2, pi/2],
// i.e. r * pi / 4. When edges trimmed the sides (a visible width w < 2r: fixed
// crease thresholds cut a cylinder's slanted flanks off its ROI), the side seen
// spans |x| <= a only (a = w / (2 x 0.96): w is the 2nd-98th percentile extent of
// pixels uniform in x) and the offset is the mean of sqrt(r^2 - x^2) there,
// (a sqrt(r^2 - a^2) + r^2 asin(a / r)) / (2 a), up to r. Seen from above
// (elevation e of the line of sight over the horizontal), the flat top is visible too: its points are centred on the
// axis and take a share s = pi r sin e / (pi r sin e + 2 h cos e) of the pixels (the top's projected area pi r^2 sin e
// against the side's 2 r h cos e, h the visible height, the ROI's extent along the axis). h is the centroid moved back
// by (1 - s) (pi / 4) r along the horizontal line of sight (along the line of sight, s = 0, when gravity is unknown).
// Without the top's share a camera 40 degrees above the objects placed the axis 5 mm too far (measured on the simulated
// bottle). The axis a is the ROI's axis (gravity or PCA). h and a are in the robot base frame when the frame's camera
// pose is known, else the camera frame.
#include <random>
#include <vector>

#include "vsgrasp/clouds/catalog.h"
#include "vsgrasp/perception/position_filter.h"
#include "vsgrasp/perception/reference_database.h"
#include "vsgrasp/perception/roi_extractor.h"

namespace vsgrasp {

struct DetectorParams {
  RoiParams roi;
  FeatureParams features;
  MatchParams matching;
  DatabaseParams database;
  int roi_margin_px = 16;  // context around each ROI's box for the filters' support
};
// Reads the roi, features, matching and database sections of perception.yaml, or of
// its loaded config (e.g. with a method profile's overrides, ConfigNode::withOverrides).
DetectorParams loadDetectorParams(const std::string& perception_yaml);
DetectorParams loadDetectorParams(const ConfigNode& perception_yaml);
PositionFilterParams loadPositionFilterParams(const std::string& perception_yaml);
PositionFilterParams loadPositionFilterParams(const ConfigNode& perception_yaml);

struct FrameDetections {
  std::vector<ObjectDetection> detections;  // valid matches, best first
  std::vector<int> detection_roi;           // per detection: its ROI, an index into `regions`
  std::vector<int> detection_reference;     // per detection: the reference it matched (index in the database)
  std::vector<Roi> regions;                 // this frame's ROIs of the object's size
  std::vector<int> picked;                  // references matched this frame (indices in the database)
  int rejected_as_other = 0;  // ROIs that matched another object at least as well (their detections dropped)
  int rois = 0;
  double roi_ms = 0, features_ms = 0, matching_ms = 0, total_ms = 0;
};

class ObjectDetector {
 public:
  // The database may hold several objects' references (the paper: five); `object`
  // names the target: only its references are picked and weighted, the others
  // compete for the ROIs (database.compete_other_objects). Throws vsgrasp::Error
  // when the database holds no reference of `object` (naming those it holds).
  ObjectDetector(const DetectorParams& p, const ObjectSpec& object, ReferenceDatabase db, std::uint64_t seed = 1);
  void reset();  // weights back to uniform: a new task
  FrameDetections detect(const RgbdFrame& frame);
  const ReferenceWeights& weights() const { return weights_; }
  const ReferenceDatabase& database() const { return db_; }

 private:
  // Drops the detections of ROIs that one reference of each other object (drawn at
  // random) matches with at least the ROI's best target inliers; returns how many ROIs.
  int dropOtherObjects(const std::vector<FeatureSet>& roi_features, std::vector<ObjectDetection>& d,
                       std::vector<int>& roi_of, std::vector<int>& ref_of);
  DetectorParams p_;
  ObjectSpec object_;
  ReferenceDatabase db_;
  std::vector<IndexedFeatures> refs_;     // every reference's, database order
  std::vector<int> target_;               // the target's references (database indices); weights_ follow this order
  std::vector<std::vector<int>> others_;  // per other object, its references
  ReferenceWeights weights_;
  RoiExtractor rois_;
  cv::Ptr<cv::Feature2D> features_;
  std::mt19937_64 rng_;
};

// The cylinder axis position from an ROI, in the camera frame (see above).
Eigen::Vector3d cylinderAxisPoint(const Roi& roi, double radius_m, const std::optional<Eigen::Vector3f>& up);

// Builds a reference from one frame: the ROI that best fits the object's size
// (or, when `label_mask` is given, the region it marks). nullopt when the
// frame has no such ROI.
std::optional<Reference> makeReference(const RgbdFrame& frame, const ObjectSpec& object, RoiExtractor& rois,
                                       cv::Feature2D& detector, int margin_px, const cv::Mat& label_mask = {});

}  // namespace vsgrasp
