#include "vsgrasp/perception/object_detector.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <set>
#include <utility>

#include "vsgrasp/clouds/config.h"
#include "vsgrasp/clouds/error.h"
#include "vsgrasp/clouds/stopwatch.h"

namespace vsgrasp {

DetectorParams loadDetectorParams(const std::string& path) { return loadDetectorParams(ConfigNode::loadFile(path)); }

DetectorParams loadDetectorParams(const ConfigNode& root) {
  DetectorParams p;
  p.roi = parseRoiParams(root.child("roi"));
  applyCameraProfile(p.roi, root.file());
  p.features = parseFeatureParams(root.child("features"));
  p.matching = parseMatchParams(root.child("matching"));
  const ConfigNode db = root.child("database");
  db.allow("roi_margin_px");
  p.roi_margin_px = db.integer("roi_margin_px", 0, 512);
  p.database = parseDatabaseParams(db);
  root.allow("position_filter");
  root.allow("gripper");
  root.rejectUnknownKeys();
  return p;
}

PositionFilterParams loadPositionFilterParams(const std::string& path) {
  return loadPositionFilterParams(ConfigNode::loadFile(path));
}

PositionFilterParams loadPositionFilterParams(const ConfigNode& root) {
  return parsePositionFilterParams(root.child("position_filter"));
}

Eigen::Vector3d cylinderAxisPoint(const Roi& roi, double radius_m, const std::optional<Eigen::Vector3f>& up) {
  const Eigen::Vector3d c = roi.centroid.cast<double>();
  Eigen::Vector3d sight = c;
  double top_share = 0;  // of the ROI's points on the flat top (see the header)
  if (up) {
    const Eigen::Vector3d u = up->cast<double>().normalized();
    sight -= sight.dot(u) * u;                                           // horizontal
    const double down = c.norm() > 1e-9 ? -c.normalized().dot(u) : 0.0;  // sin of the elevation
    if (down > 0) {
      const double top = M_PI * radius_m * down;
      const double side = 2.0 * std::max(0.0, double(roi.height_m)) * std::sqrt(std::max(0.0, 1 - down * down));
      top_share = top / (top + side);
    }
  }
  if (sight.norm() < 1e-9) return c;
  // The side seen across |x| <= a of the axis (a = r: the whole visible half; less when
  // edges trimmed its sides): the mean of sqrt(r^2 - x^2) over it, r pi / 4 at a = r.
  // width_m spans the pixels (uniform in x) between two percentiles (measureShape):
  // that share of 2a.
  const double spanned = 1.0 - 2.0 * double(kExtentTailPercent) / 100.0;
  const double r = radius_m, a = std::clamp(double(roi.width_m) / (2 * spanned), 0.05 * r, r);
  const double side_offset = (a * std::sqrt(std::max(0.0, r * r - a * a)) + r * r * std::asin(a / r)) / (2 * a);
  return c + sight.normalized() * (1 - top_share) * side_offset;
}

ObjectDetector::ObjectDetector(const DetectorParams& p, const ObjectSpec& object, ReferenceDatabase db,
                               std::uint64_t seed)
    : p_(p),
      object_(object),
      db_(std::move(db)),
      weights_(std::max<std::size_t>(db_.count(object.name), 1), p.database),
      rois_(p.roi),
      features_(makeFeatureDetector(db_.feature_params)),
      rng_(seed) {
  if (db_.references.empty()) throw Error("object detector: the reference database of '" + object.name + "' is empty");
  const std::vector<std::string> names = db_.objects();
  if (db_.count(object.name) == 0) {
    std::string list;
    for (const auto& n : names) list += (list.empty() ? "'" : ", '") + n + "'";
    throw Error("object detector: the database holds no reference of '" + object.name + "' (it holds " + list + ")");
  }
  rois_.setObject(object);
  std::vector<std::string> other_names;
  for (const std::string& n : names)
    if (n != object.name) other_names.push_back(n);
  others_.resize(other_names.size());
  for (int i = 0; i < int(db_.references.size()); ++i) {
    const Reference& r = db_.references[i];
    refs_.emplace_back(r.features, p_.matching);
    const std::string& n = db_.objectOf(r);
    if (n == object.name)
      target_.push_back(i);
    else
      others_[std::size_t(std::find(other_names.begin(), other_names.end(), n) - other_names.begin())].push_back(i);
  }
}

int ObjectDetector::dropOtherObjects(const std::vector<FeatureSet>& roi_features, std::vector<ObjectDetection>& d,
                                     std::vector<int>& roi_of, std::vector<int>& ref_of) {
  std::vector<int> drawn;  // one reference of each other object, this frame
  for (const std::vector<int>& refs : others_) {
    std::uniform_int_distribution<std::size_t> u(0, refs.size() - 1);
    drawn.push_back(refs[u(rng_)]);
  }
  std::map<int, double> best_q;  // per ROI with a detection: its best target match
  for (std::size_t i = 0; i < d.size(); ++i) best_q[roi_of[i]] = std::max(best_q[roi_of[i]], d[i].q);
  std::set<int> other;
  for (const auto& [roi, q] : best_q)
    for (int ref : drawn) {
      const HomographyMatch m = matchFeatures(roi_features[roi], refs_[ref], p_.matching);
      if (m.valid(p_.matching) && m.inlier_count >= q) {
        other.insert(roi);
        break;
      }
    }
  std::size_t kept = 0;
  for (std::size_t i = 0; i < d.size(); ++i)
    if (!other.count(roi_of[i])) d[kept] = d[i], roi_of[kept] = roi_of[i], ref_of[kept] = ref_of[i], ++kept;
  d.resize(kept), roi_of.resize(kept), ref_of.resize(kept);
  return int(other.size());
}

void ObjectDetector::reset() { weights_.reset(); }

FrameDetections ObjectDetector::detect(const RgbdFrame& frame) {
  FrameDetections out;
  const auto t0 = std::chrono::steady_clock::now();
  RoiResult r = rois_.extract(frame);
  out.rois = int(r.rois.size());
  out.roi_ms = msSince(t0);

  const auto t1 = std::chrono::steady_clock::now();
  std::vector<FeatureSet> roi_features;
  for (const Roi& roi : r.rois)
    roi_features.push_back(computeRoiFeatures(*features_, frame.color, roi, p_.roi_margin_px));
  out.features_ms = msSince(t1);

  const auto t2 = std::chrono::steady_clock::now();
  std::vector<int> picked;  // indices into target_ (the weights' order)
  if (p_.database.mode == DatabaseParams::Mode::All) {
    for (int i = 0; i < int(target_.size()); ++i) picked.push_back(i);
  } else {
    picked = weights_.pick(p_.database.subset_size, rng_);
  }
  std::vector<bool> matched(picked.size(), false);
  std::vector<int> roi_of, ref_of;
  const std::optional<Eigen::Vector3f> up = upInCamera(frame);
  for (std::size_t k = 0; k < picked.size(); ++k)
    for (std::size_t i = 0; i < r.rois.size(); ++i) {
      if (roi_features[i].keypoints.size() < 4) continue;
      const HomographyMatch m = matchFeatures(roi_features[i], refs_[target_[picked[k]]], p_.matching);
      if (!m.valid(p_.matching)) continue;
      matched[k] = true;
      ObjectDetection d;
      const Eigen::Vector3d h_cam = cylinderAxisPoint(r.rois[i], object_.diameter_m / 2, up);
      const Eigen::Vector3d a_cam = r.rois[i].axis.cast<double>().normalized();
      d.h = frame.pose_known ? Eigen::Vector3d(frame.T_base_camera * h_cam) : h_cam;
      d.a = frame.pose_known ? Eigen::Vector3d(frame.T_base_camera.linear() * a_cam) : a_cam;
      d.q = m.inlier_count;
      d.t = frame.stamp_s;
      out.detections.push_back(d);
      roi_of.push_back(int(i));
      ref_of.push_back(target_[picked[k]]);
    }
  if (p_.database.compete_other_objects && !others_.empty() && !out.detections.empty()) {
    out.rejected_as_other = dropOtherObjects(roi_features, out.detections, roi_of, ref_of);
    // A reference counts as matched only by an ROI that stayed the target's.
    for (std::size_t k = 0; k < picked.size(); ++k)
      matched[k] = std::find(ref_of.begin(), ref_of.end(), target_[picked[k]]) != ref_of.end();
  }
  if (p_.database.mode == DatabaseParams::Mode::Probabilistic) weights_.update(picked, matched);
  for (std::size_t k = 0; k < picked.size(); ++k)
    if (matched[k]) out.picked.push_back(target_[picked[k]]);
  // Sorted as one record so ROI and reference follow their detection (the
  // same comparisons as sorting the detections alone: the same order).
  struct Found {
    ObjectDetection d;
    int roi, ref;
  };
  std::vector<Found> found;
  for (std::size_t i = 0; i < out.detections.size(); ++i) found.push_back({out.detections[i], roi_of[i], ref_of[i]});
  std::sort(found.begin(), found.end(), [](const Found& a, const Found& b) { return a.d.q > b.d.q; });
  if (p_.database.detections_per_roi == DatabaseParams::PerRoi::BestReference) {  // each ROI's first: its best
    std::vector<char> seen(r.rois.size(), 0);
    found.erase(std::remove_if(found.begin(), found.end(),
                               [&](const Found& f) { return std::exchange(seen[std::size_t(f.roi)], 1) != 0; }),
                found.end());
    out.detections.resize(found.size());
  }
  for (std::size_t i = 0; i < found.size(); ++i) {
    out.detections[i] = found[i].d;
    out.detection_roi.push_back(found[i].roi);
    out.detection_reference.push_back(found[i].ref);
  }
  out.regions = std::move(r.rois);
  out.matching_ms = msSince(t2);
  out.total_ms = msSince(t0);
  return out;
}

std::optional<Reference> makeReference(const RgbdFrame& frame, const ObjectSpec& object, RoiExtractor& rois,
                                       cv::Feature2D& detector, int margin_px, const cv::Mat& label_mask) {
  Roi best;
  bool found = false;
  if (!label_mask.empty()) {
    if (label_mask.type() != CV_8UC1 || label_mask.size() != frame.depth.size())
      throw Error("reference: label mask must be CV_8UC1 of the frame's size");
    const cv::Rect box = cv::boundingRect(label_mask);
    if (box.area() == 0) return std::nullopt;
    best.bbox = box;
    best.mask = label_mask(box).clone();
    best.pixel_count = cv::countNonZero(best.mask);
    found = true;
  } else {
    rois.setObject(object);
    const RoiResult r = rois.extract(frame);
    double best_err = 1e9;
    for (const Roi& roi : r.rois) {
      const double err = std::abs(roi.width_m - object.diameter_m) / object.diameter_m +
                         std::abs(roi.height_m - object.height_m) / object.height_m;
      if (err < best_err) best_err = err, best = roi, found = true;
    }
  }
  if (!found) return std::nullopt;
  Reference ref;
  ref.features = computeRoiFeatures(detector, frame.color, best, margin_px);
  ref.roi_size_px = best.bbox.size();
  ref.width_m = best.width_m;
  ref.height_m = best.height_m;
  ref.stamp_s = frame.stamp_s;
  return ref;
}

}  // namespace vsgrasp
