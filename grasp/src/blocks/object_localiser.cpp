#include "vsgrasp/grasp/blocks/object_localiser.h"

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
  return update(detector_.detect(frame).detections, frame.stamp_s, t_s);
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
