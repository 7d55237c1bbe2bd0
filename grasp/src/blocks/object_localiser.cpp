#include "vsgrasp/grasp/blocks/object_localiser.h"

#include <algorithm>

namespace vsgrasp {

ObjectLocaliser::ObjectLocaliser(const DetectorParams& d, const PositionFilterParams& f, const ObjectSpec& object,
                                 ReferenceDatabase db, std::uint64_t seed)
    : detector_(d, object, std::move(db), seed), filter_(f) {}

void ObjectLocaliser::reset() {
  detector_.reset();
  filter_.clear();
  object_.reset();
  detect_time_s_ = -1;
}

LocaliserOutput ObjectLocaliser::step(const RgbdFrame& frame, double t_s) {
  const FrameDetections d = detector_.detect(frame);
  LocaliserOutput out = update(d.detections, frame.stamp_s, t_s);
  for (std::size_t i = 0; i < d.regions.size(); ++i) {
    const Roi& r = d.regions[i];
    RoiInBase b;
    b.centroid = frame.T_base_camera * r.centroid.cast<double>();
    b.axis = (frame.T_base_camera.linear() * r.axis.cast<double>()).normalized();
    b.width_m = r.width_m, b.height_m = r.height_m;
    b.matched = std::find(d.detection_roi.begin(), d.detection_roi.end(), int(i)) != d.detection_roi.end();
    out.rois.push_back(b);
  }
  return out;
}

LocaliserOutput ObjectLocaliser::update(const std::vector<ObjectDetection>& detections, double stamp_s, double t_s) {
  for (const auto& x : detections) filter_.add(x);
  LocaliserOutput out;
  out.detections = int(detections.size());
  out.estimate = filter_.estimate(stamp_s);
  if (out.reliable() && !object_) object_ = out.estimate->position, detect_time_s_ = t_s;
  return out;
}

}  // namespace vsgrasp
